//! The `reference` item: the reference configuration `g_r(t)` per factor, as expressions of the
//! time `t` and the parameters (per-kind forms such as `rotvec` for group factors).

use super::*;

const REFERENCE: Ctx = Ctx {
    velocities: false,
    dot: false,
    time: true,
    what: "a reference value",
};

impl Cx {
    /// Every factor at the identity: `0` for scalars, the form's arguments all `0` for groups.
    fn identity_reference(&self) -> Vec<ReferenceValue> {
        self.factors
            .iter()
            .map(|f| match f.kind.desc().form() {
                Some(form) if matches!(f.kind.desc().symbol(), SymbolKind::Matrix { .. }) => {
                    ReferenceValue::Form(vec![Expr::Num(Number::ZERO); form.args.len()])
                }
                _ => ReferenceValue::Scalar(Expr::Num(Number::ZERO)),
            })
            .collect()
    }

    /// Resolves a reference value: time, parameters and functions, never the configuration.
    fn of_time(&mut self, e: &ast::Expr) -> Option<Expr> {
        let value = self.resolve(e, REFERENCE)?;
        if mentions_configuration(&value) {
            self.err(
                Diagnostic::error(
                    codes::REFERENCE_NOT_OF_TIME,
                    "a reference value must not depend on the configuration",
                    e.span,
                )
                .with_label("this depends on the configuration")
                .with_help("use the time `t`, numbers, parameters and functions of them"),
            );
            return None;
        }
        Some(value)
    }

    /// The arguments of a group factor's form, `rotvec(a, b, c)` and the like.
    fn reference_form(
        &mut self,
        kind: FactorKind,
        name: &str,
        value: &ast::Expr,
    ) -> Option<Vec<Expr>> {
        let hint = " with arguments in `t`";
        self.form_args(kind, name, value, "the reference", hint, Self::of_time)
    }

    pub(super) fn reference(&mut self, assigns: &[ast::Assign], span: Span) -> Option<Reference> {
        let mut config = self.identity_reference();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        let mut ok = true;
        for a in assigns {
            if !self.first_time(&mut seen, &a.name, |n| {
                format!("`{n}` is given a reference twice")
            }) {
                ok = false;
                continue;
            }
            match self.names.get(&a.name.name).map(|d| d.binding) {
                Some(Binding::Coord(k)) => match self.of_time(&a.value) {
                    Some(v) if k < config.len() => config[k] = ReferenceValue::Scalar(v),
                    _ => ok = false,
                },
                Some(Binding::Matrix { factor, kind, .. }) => {
                    match self.reference_form(kind, &a.name.name, &a.value) {
                        Some(args) if factor < config.len() => {
                            config[factor] = ReferenceValue::Form(args)
                        }
                        _ => ok = false,
                    }
                }
                None if self.space_broken => ok = false,
                other => {
                    ok = false;
                    let what = match other {
                        Some(Binding::Vel(_)) => format!("`{}` is a frame velocity", a.name.name),
                        Some(Binding::Param(_)) => format!("`{}` is a parameter", a.name.name),
                        Some(Binding::Let(_)) => format!("`{}` is a `let`", a.name.name),
                        _ => format!("unknown name `{}`", a.name.name),
                    };
                    let cands: Vec<&str> = self.factors.iter().map(|f| f.name.as_str()).collect();
                    let mut d = Diagnostic::error(
                        codes::BAD_TARGET,
                        format!("{what}: `reference` sets coordinates and rotations"),
                        a.name.span,
                    )
                    .with_label("not a coordinate or rotation");
                    if matches!(other, Some(Binding::Vel(_))) {
                        d = d.with_note(
                            "the reference velocity is the time derivative of the reference \
                             configuration",
                        );
                    } else if other.is_none()
                        && let Some(s) = closest(&a.name.name, cands.iter().copied())
                    {
                        d = d.with_help(&format!("did you mean `{s}`?"));
                    }
                    self.err(d);
                }
            }
        }
        ok.then_some(Reference { config, span })
    }
}
