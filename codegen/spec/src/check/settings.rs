//! The `gains` and `option` items.

use super::*;

impl Cx {
    pub(super) fn gains(&mut self, item: &Item) -> Option<Gains> {
        let ItemKind::Gains(assigns) = &item.kind else {
            return None;
        };
        let mut values: [Option<(Number, Span)>; 3] = [None; 3];
        let mut ok = true;
        for a in assigns {
            let Some(k) = GAIN_NAMES.iter().position(|g| *g == a.name.name) else {
                ok = false;
                let mut d = Diagnostic::error(
                    codes::BAD_GAINS,
                    format!("unknown gain `{}`", a.name.name),
                    a.name.span,
                )
                .with_label("not a gain")
                .with_note("the gains are kp (proportional), kd (derivative) and ki (integral)");
                if let Some(s) = closest(&a.name.name, GAIN_NAMES.iter().copied()) {
                    d = d.with_help(&format!("did you mean `{s}`?"));
                }
                self.err(d);
                continue;
            };
            if let Some((_, first)) = values[k] {
                ok = false;
                self.err(
                    Diagnostic::error(
                        codes::DUPLICATE_VALUE,
                        format!("the gain `{}` is set twice", a.name.name),
                        a.name.span,
                    )
                    .with_label("set again here")
                    .with_secondary(first, "first set here"),
                );
                continue;
            }
            let bound =
                crate::rules::gain_bound(&a.name.name).unwrap_or(crate::rules::GainBound::Positive);
            if !bound.admits_sign(a.value.num.signum() as i32) {
                ok = false;
                let need = bound.word();
                self.err(
                    Diagnostic::error(
                        codes::BAD_GAINS,
                        format!("the gain `{}` must be {need}", a.name.name),
                        a.value_span,
                    )
                    .with_label(&format!("{} is not {need}", a.value))
                    .with_note(crate::rules::GAIN_NOTE),
                );
            }
            values[k] = Some((a.value, a.name.span));
        }
        for (k, v) in values.iter().enumerate() {
            if v.is_none() && ok {
                ok = false;
                self.err(
                    Diagnostic::error(
                        codes::BAD_GAINS,
                        format!("missing gain `{}`", GAIN_NAMES[k]),
                        item.span,
                    )
                    .with_label(&format!("`{}` is not set", GAIN_NAMES[k]))
                    .with_help("set all three: `gains kp = 10, kd = 3, ki = 0.5;`"),
                );
            }
        }
        if !ok {
            return None;
        }
        let g = |k: usize| values[k].map(|v| v.0).unwrap_or(Number::ZERO);
        Some(Gains {
            kp: g(0),
            kd: g(1),
            ki: g(2),
            span: item.span,
        })
    }

    pub(super) fn option(
        &mut self,
        name: &Ident,
        value: &Ident,
        options: &mut Options,
        seen: &mut HashMap<String, Span>,
    ) {
        let Some(info) = vocab::option(&name.name) else {
            let mut d = Diagnostic::error(
                codes::UNKNOWN_OPTION,
                format!("unknown option `{}`", name.name),
                name.span,
            )
            .with_label("not an option");
            let names: Vec<&str> = vocab::OPTIONS.iter().map(|o| o.name).collect();
            d = match closest(&name.name, names.iter().copied()) {
                Some(s) => d.with_help(&format!("did you mean `{s}`?")),
                None => d.with_note(&format!("the options are {}", names.join(", "))),
            };
            self.err(d);
            return;
        };
        if let Some(&first) = seen.get(&name.name) {
            self.err(
                Diagnostic::error(
                    codes::DUPLICATE_VALUE,
                    format!("the option `{}` is set twice", name.name),
                    name.span,
                )
                .with_label("set again here")
                .with_secondary(first, "first set here"),
            );
            return;
        }
        seen.insert(name.name.clone(), name.span);
        if !info.values.contains(&value.name.as_str()) && info.open.is_none() {
            let allowed: Vec<String> = info.values.iter().map(|v| format!("`{v}`")).collect();
            let mut d = Diagnostic::error(
                codes::BAD_OPTION_VALUE,
                format!(
                    "`{}` is not a value of the option `{}`",
                    value.name, name.name
                ),
                value.span,
            )
            .with_label("not allowed here")
            .with_note(&format!("`{}` is one of {}", name.name, allowed.join(", ")));
            if let Some(s) = closest(&value.name, info.values.iter().copied()) {
                d = d.with_help(&format!("did you mean `{s}`?"));
            }
            self.err(d);
            return;
        }
        match info.name {
            "projection" => options.projection = vocab::projection_route(&value.name, value.span),
            "compensate_potential" => options.compensate_potential = value.name == "true",
            "reference" => options.infeasible_reference_ok = value.name == "infeasible_ok",
            "parameters" => {
                options.parameters = if value.name == "fixed" {
                    Parameters::Fixed
                } else {
                    Parameters::Overridable
                }
            }
            "actuation" => {
                options.actuation = if value.name == "partial" {
                    Actuation::Partial
                } else {
                    Actuation::Full
                }
            }
            _ => {}
        }
    }
}
