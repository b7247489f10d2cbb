//! The `limit` item: actuator limits `|u_NAME| ≤ L` on the spec's inputs.

use super::*;

impl Cx {
    /// Attaches each assignment of the `limit` items to its input: the name must be an input
    /// (limited once), the value a constant expression (parameters allowed) that is positive
    /// and finite with the parameter defaults.
    pub(super) fn limits(&mut self, items: &[&Item], inputs: &mut [Input]) {
        let mut seen: HashMap<String, Span> = HashMap::new();
        for item in items {
            let ItemKind::Limit(assigns) = &item.kind else {
                continue;
            };
            for a in assigns {
                let Some(index) = inputs.iter().position(|i| i.name == a.name.name) else {
                    self.unknown_limited(&a.name, inputs, item.span);
                    continue;
                };
                if let Some(&first) = seen.get(&a.name.name) {
                    self.err(
                        Diagnostic::error(
                            codes::DUPLICATE_VALUE,
                            format!("the input `{}` is limited twice", a.name.name),
                            a.name.span,
                        )
                        .with_label("limited again here")
                        .with_secondary(first, "first limited here"),
                    );
                    continue;
                }
                seen.insert(a.name.name.clone(), a.name.span);
                let Some((expr, value)) = self.constant_expr(&a.value, "a limit", "limits") else {
                    continue;
                };
                if value <= 0.0 {
                    self.err(
                        Diagnostic::error(
                            codes::BAD_LIMIT,
                            format!(
                                "the limit of `{}` must be positive, got {value}",
                                a.name.name
                            ),
                            a.value.span,
                        )
                        .with_label("not positive")
                        .with_note(
                            "a limit L means |u| ≤ L; leave an input out of `limit` for no limit",
                        ),
                    );
                    continue;
                }
                inputs[index].limit = Some(Limit {
                    expr: Spanned {
                        value: expr,
                        span: a.value.span,
                    },
                    value,
                });
            }
        }
    }

    fn unknown_limited(&mut self, name: &Ident, inputs: &[Input], item: Span) {
        let mut d = Diagnostic::error(
            codes::BAD_TARGET,
            format!("`{}` is not an input", name.name),
            name.span,
        )
        .with_label("not an `input` of this system");
        d = if inputs.is_empty() {
            d.with_secondary(item, "this `limit` item")
                .with_note("limits bound actuator inputs; this spec has no `input` item")
        } else {
            match closest(&name.name, inputs.iter().map(|i| i.name.as_str())) {
                Some(s) => d.with_help(&format!("did you mean `{s}`?")),
                None => d.with_note(&format!(
                    "the inputs are: {}",
                    inputs
                        .iter()
                        .map(|i| i.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            }
        };
        self.err(d);
    }
}
