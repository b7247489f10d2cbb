//! Initial values (constant expressions, per-kind forms such as `rotvec`), the disturbance, and the admissibility of the initial velocity.

use super::*;

impl Cx {
    pub(super) fn default_initial(&self) -> Initial {
        let config = self
            .factors
            .iter()
            .map(|f| match f.kind.desc().symbol() {
                SymbolKind::Matrix { .. } => InitialValue::Group(f.kind.desc().identity()),
                SymbolKind::Scalar => InitialValue::Scalar(0.0),
            })
            .collect();
        Initial {
            config,
            velocity: vec![0.0; self.n()],
        }
    }

    /// Resolves and evaluates a constant expression (numbers, parameters, functions).
    pub(super) fn constant(&mut self, e: &ast::Expr) -> Option<f64> {
        self.constant_expr(e, "an initial value", "initial values")
            .map(|(_, v)| v)
    }

    /// A constant expression resolved (`what` names it in messages: "an initial value" and,
    /// in the plural, "initial values") and its value with the parameter defaults.
    pub(super) fn constant_expr(
        &mut self,
        e: &ast::Expr,
        what: &'static str,
        plural: &str,
    ) -> Option<(Expr, f64)> {
        let value = self.resolve(
            e,
            Ctx {
                velocities: false,
                dot: false,
                time: false,
                what,
            },
        )?;
        if mentions_configuration(&value) {
            self.err(
                Diagnostic::error(
                    codes::NOT_CONSTANT,
                    format!("{plural} must be constant"),
                    e.span,
                )
                .with_label("this depends on the configuration")
                .with_help("use numbers, parameters and functions of them"),
            );
            return None;
        }
        let v = value.eval(&self.constant_env());
        if !v.is_finite() {
            self.err(
                Diagnostic::error(
                    codes::NOT_FINITE,
                    format!("{what} is not a finite number").replacen("an ", "the ", 1),
                    e.span,
                )
                .with_label(&format!("evaluates to {v}"))
                .with_note("evaluated with the parameter defaults"),
            );
            return None;
        }
        Some((value, v))
    }

    /// Where constant expressions are evaluated: the parameter defaults, nothing else.
    fn constant_env(&self) -> EvalEnv {
        EvalEnv {
            config: Vec::new(),
            velocity: Vec::new(),
            params: self
                .params
                .iter()
                .map(|(p, _)| p.default.to_f64())
                .collect(),
            offsets: Vec::new(),
            kinds: Vec::new(),
            time: 0.0,
        }
    }

    /// The slots of a group factor's initial value, written as the kind's form
    /// (`rotvec(a, b, c)`, `se2(x, y, theta)`, …) with constant arguments.
    pub(super) fn group_value(
        &mut self,
        kind: FactorKind,
        name: &str,
        value: &ast::Expr,
    ) -> Option<Vec<f64>> {
        let w = self.form_args(kind, name, value, "the initial value", "", Self::constant)?;
        Some(kind.desc().form_slots(&w))
    }

    /// The arguments of a group factor's value written as its kind's form, each read by `arg`
    /// (every argument is read, so each reports its own errors); `what` names the value and
    /// `hint` is added to the help when the form is missing.
    pub(super) fn form_args<T>(
        &mut self,
        kind: FactorKind,
        name: &str,
        value: &ast::Expr,
        what: &str,
        hint: &str,
        mut arg: impl FnMut(&mut Self, &ast::Expr) -> Option<T>,
    ) -> Option<Vec<T>> {
        let form = kind.desc().form()?;
        match &value.kind {
            ExprKind::Call(f, args) if f.name == form.name && args.len() == form.args.len() => {
                let w: Vec<Option<T>> = args.iter().map(|x| arg(self, x)).collect();
                w.into_iter().collect()
            }
            _ => {
                self.err(
                    Diagnostic::error(
                        codes::MISPLACED_FORM,
                        format!(
                            "{what} of the {} `{name}` must be `{}({})`",
                            form.noun,
                            form.name,
                            form.args.join(", ")
                        ),
                        value.span,
                    )
                    .with_label(&format!("not a {}", form.noun))
                    .with_help(&format!(
                        "write e.g. `{name} = {}`{hint} ({})",
                        form.example, form.meaning
                    )),
                );
                None
            }
        }
    }

    pub(super) fn initial(&mut self, assigns: &[ast::Assign]) -> Option<Initial> {
        let mut init = self.default_initial();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        let mut ok = true;
        for a in assigns {
            if !self.first_time(&mut seen, &a.name, |n| {
                format!("`{n}` is given an initial value twice")
            }) {
                ok = false;
                continue;
            }
            let binding = self.names.get(&a.name.name).map(|d| d.binding);
            match binding {
                Some(Binding::Coord(k)) => match self.constant(&a.value) {
                    Some(v) if k < init.config.len() => init.config[k] = InitialValue::Scalar(v),
                    _ => ok = false,
                },
                Some(Binding::Vel(k)) => match self.constant(&a.value) {
                    Some(v) if k < init.velocity.len() => init.velocity[k] = v,
                    _ => ok = false,
                },
                Some(Binding::Matrix { factor, kind, .. }) => {
                    match self.group_value(kind, &a.name.name, &a.value) {
                        Some(slots) if factor < init.config.len() => {
                            init.config[factor] = InitialValue::Group(slots)
                        }
                        _ => ok = false,
                    }
                }
                None if self.space_broken => ok = false,
                other => {
                    ok = false;
                    let what = match other {
                        Some(Binding::Param(_)) => format!("`{}` is a parameter", a.name.name),
                        Some(Binding::Let(_)) => format!("`{}` is a `let`", a.name.name),
                        _ => format!("unknown name `{}`", a.name.name),
                    };
                    let cands: Vec<String> = self
                        .factors
                        .iter()
                        .flat_map(|f| {
                            std::iter::once(f.name.clone()).chain(f.velocities.iter().cloned())
                        })
                        .collect();
                    let mut d = Diagnostic::error(
                        codes::BAD_TARGET,
                        format!("{what}: `initial` sets coordinates and velocities"),
                        a.name.span,
                    )
                    .with_label("not a coordinate, rotation or velocity");
                    if other.is_none()
                        && let Some(s) = closest(&a.name.name, cands.iter().map(String::as_str))
                    {
                        d = d.with_help(&format!("did you mean `{s}`?"));
                    } else if matches!(other, Some(Binding::Param(_))) {
                        d = d.with_help(
                            "parameters keep their defaults here and are overridden at run time",
                        );
                    }
                    self.err(d);
                }
            }
        }
        ok.then_some(init)
    }

    pub(super) fn disturbance(&mut self, assigns: &[ast::NumAssign]) -> Vec<f64> {
        let mut out = vec![0.0; self.n()];
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for a in assigns {
            if !self.first_time(&mut seen, &a.name, |n| {
                format!("the disturbance on `{n}` is set twice")
            }) {
                continue;
            }
            match self.names.get(&a.name.name).map(|d| d.binding) {
                Some(Binding::Vel(k)) if k < out.len() => out[k] = a.value.to_f64(),
                None if self.space_broken => {}
                _ => {
                    let vels: Vec<String> = self
                        .factors
                        .iter()
                        .flat_map(|f| f.velocities.iter().cloned())
                        .collect();
                    let mut d = Diagnostic::error(
                        codes::BAD_TARGET,
                        format!("`{}` is not a frame velocity: a disturbance is given per frame velocity", a.name.name),
                        a.name.span,
                    )
                    .with_label("not a frame velocity")
                    .with_note(&format!("the frame velocities are {}", self.frame_list()));
                    if let Some(s) = closest(&a.name.name, vels.iter().map(String::as_str)) {
                        d = d.with_help(&format!("did you mean `{s}`?"));
                    }
                    self.err(d);
                }
            }
        }
        out
    }

    /// Evaluates every constraint at the initial state (parameter defaults); each must vanish
    /// to a relative 1e-9.
    pub(super) fn admissible(&mut self, system: &System, item: &Item) {
        let env = EvalEnv::initial(system);
        if env.velocity.iter().all(|v| *v == 0.0) {
            return;
        }
        for c in &system.constraints {
            let value = c.value.eval(&env);
            // the size of the individual terms ω_a v_a, for a relative tolerance
            let scale: f64 = (0..env.velocity.len())
                .map(|a| {
                    let mut unit = env.clone();
                    unit.velocity = (0..env.velocity.len())
                        .map(|b| if a == b { 1.0 } else { 0.0 })
                        .collect();
                    (c.value.eval(&unit) * env.velocity[a]).abs()
                })
                .sum();
            if value.is_finite() && value.abs() > 1e-9 * scale.max(f64::MIN_POSITIVE) {
                self.err(
                    Diagnostic::error(
                        codes::INADMISSIBLE_INITIAL,
                        "the initial velocity violates a constraint",
                        item.span,
                    )
                    .with_label("initial state set here")
                    .with_secondary(
                        c.span,
                        &format!("this is {value:.6} at the initial state, not 0"),
                    )
                    .with_note("evaluated with the parameter defaults")
                    .with_help(
                        "choose initial velocities that satisfy every constraint (or leave them 0)",
                    ),
                );
            }
        }
    }
}
