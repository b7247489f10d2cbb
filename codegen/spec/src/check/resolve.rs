//! Name resolution: identifiers to bindings, `let`s inlined, calls checked, and where velocities may appear.

use super::*;

impl Cx {
    pub(super) fn unknown_name(&mut self, id: &Ident, use_span: Span) {
        if self.space_broken {
            return;
        }
        if let Some(&def) = self.all_lets.get(&id.name) {
            self.err(
                Diagnostic::error(
                    codes::USE_BEFORE_DEF,
                    format!("`{}` is used before its definition", id.name),
                    use_span,
                )
                .with_label("used here")
                .with_secondary(def, "defined later here")
                .with_help("move the `let` above its first use"),
            );
            return;
        }
        if vocab::function(&id.name).is_some() {
            self.err(
                Diagnostic::error(
                    codes::UNKNOWN_NAME,
                    format!("`{}` is a function, not a value", id.name),
                    use_span,
                )
                .with_label("used as a value")
                .with_help(&format!("call it: `{}(...)`", id.name)),
            );
            return;
        }
        let funcs = vocab::FUNCTIONS.iter().map(|f| f.name);
        let cands = self.order.iter().map(String::as_str).chain(funcs);
        let mut d = Diagnostic::error(
            codes::UNKNOWN_NAME,
            format!("unknown name `{}`", id.name),
            use_span,
        )
        .with_label("not defined");
        d = match closest(&id.name, cands) {
            Some(s) => d.with_help(&format!("did you mean `{s}`?")),
            None => d.with_help(
                "define it with `param NAME = VALUE;` or `let NAME = EXPR;`, or add it to `space`",
            ),
        };
        self.err(d);
    }

    pub(super) fn no_velocity_here(&mut self, ctx: Ctx, span: Span, what: &str, def: Option<Span>) {
        let mut d = Diagnostic::error(
            codes::VELOCITY_NOT_ALLOWED,
            format!("{what} is not allowed in {}", ctx.what),
            span,
        )
        .with_label(&format!("{what} here"))
        .with_help(&format!(
            "{} may depend only on the configuration and parameters",
            ctx.what
        ));
        if let Some(def) = def {
            d = d.with_secondary(def, "this `let` involves velocities");
        }
        self.err(d);
    }

    /// Resolves an expression; `None` when an error was reported (keeps going to report more).
    pub(super) fn resolve(&mut self, e: &ast::Expr, ctx: Ctx) -> Option<Expr> {
        match &e.kind {
            ExprKind::Num(n) => Some(Expr::Num(*n)),
            ExprKind::Name(id) if id.name == vocab::TIME && self.time_reserved => {
                if ctx.time {
                    return Some(Expr::Time);
                }
                self.err(
                    Diagnostic::error(
                        codes::TIME_OUTSIDE_REFERENCE,
                        format!("the time `t` is not allowed in {}", ctx.what),
                        e.span,
                    )
                    .with_label("time here")
                    .with_help(
                        "only `reference` values depend on time; the rest of a spec is autonomous",
                    ),
                );
                None
            }
            ExprKind::Name(id) => {
                let Some(def) = self.names.get(&id.name) else {
                    self.unknown_name(id, e.span);
                    return None;
                };
                match def.binding {
                    Binding::Coord(k) => Some(Expr::Coord(k)),
                    Binding::Param(p) => {
                        if let Some(entry) = self.params.get_mut(p) {
                            entry.1 = true;
                        }
                        Some(Expr::Param(p))
                    }
                    Binding::Vel(a) => {
                        if !ctx.velocities {
                            self.no_velocity_here(
                                ctx,
                                e.span,
                                &format!("the frame velocity `{}`", id.name),
                                None,
                            );
                            return None;
                        }
                        Some(Expr::Vel(a))
                    }
                    Binding::Matrix { dim, .. } => {
                        self.err(
                            Diagnostic::error(
                                codes::MATRIX_AS_SCALAR,
                                format!("`{}` is a {dim}×{dim} matrix, not a number", id.name),
                                e.span,
                            )
                            .with_label("used as a number")
                            .with_help(&format!("use one of its entries, e.g. `{}[0,0]`", id.name)),
                        );
                        None
                    }
                    Binding::Let(l) => {
                        let info = &mut self.lets[l];
                        info.used = true;
                        let (value, def) = (info.expr.clone(), info.span);
                        if !ctx.velocities && mentions_velocity(&value) {
                            self.no_velocity_here(
                                ctx,
                                e.span,
                                &format!("`{}`, which involves velocities,", id.name),
                                Some(def),
                            );
                            return None;
                        }
                        Some(Expr::Let(l, value))
                    }
                }
            }
            ExprKind::Index { base, i, j } => {
                let binding = self.names.get(&base.name).map(|d| d.binding);
                match binding {
                    None => {
                        self.unknown_name(base, base.span);
                        None
                    }
                    Some(Binding::Matrix { factor, dim, .. }) => {
                        let mut ok = true;
                        for (k, span) in [*i, *j] {
                            if k >= u32::from(dim) {
                                ok = false;
                                self.err(
                                    Diagnostic::error(
                                        codes::INDEX_RANGE,
                                        format!("index {k} is out of range"),
                                        span,
                                    )
                                    .with_label("out of range")
                                    .with_note(&format!(
                                        "`{}` is a {dim}×{dim} matrix: indices run from 0 to {}",
                                        base.name,
                                        dim - 1
                                    )),
                                );
                            }
                        }
                        ok.then_some(Expr::Entry {
                            factor,
                            i: i.0 as u8,
                            j: j.0 as u8,
                        })
                    }
                    Some(_) => {
                        self.err(
                            Diagnostic::error(codes::NOT_A_MATRIX, format!("`{}` is not a matrix", base.name), e.span)
                                .with_label("indexed here")
                                .with_help("only matrix factors such as `Q: SO3(w0, w1, w2)` have entries `Q[i,j]`"),
                        );
                        None
                    }
                }
            }
            ExprKind::Neg(inner) => Some(Expr::Neg(Box::new(self.resolve(inner, ctx)?))),
            ExprKind::Binary(op, a, b) => {
                if *op == BinOp::Div && is_literal_zero(b) {
                    self.err(
                        Diagnostic::error(codes::DIV_BY_ZERO, "division by zero", b.span)
                            .with_label("this is zero")
                            .with_secondary(e.span, "in this division"),
                    );
                }
                let ra = self.resolve(a, ctx);
                let rb = self.resolve(b, ctx);
                if *op == BinOp::Div && is_literal_zero(b) {
                    return None;
                }
                Some(Expr::Binary(*op, Box::new(ra?), Box::new(rb?)))
            }
            ExprKind::Call(f, args) => self.call(e, f, args, ctx),
        }
    }

    pub(super) fn call(
        &mut self,
        e: &ast::Expr,
        f: &Ident,
        args: &[ast::Expr],
        ctx: Ctx,
    ) -> Option<Expr> {
        if let Some(kind) = FactorKind::from_form(&f.name) {
            let form = kind
                .desc()
                .form()
                .expect("a kind found by its form has one");
            self.err(
                Diagnostic::error(
                    codes::MISPLACED_FORM,
                    format!("`{}` is not allowed in {}", form.name, ctx.what),
                    e.span,
                )
                .with_label(&format!("{} here", form.noun))
                .with_help(&format!(
                    "`{}({})` is only the initial value of {} {} factor: `initial {} = {}(...)`",
                    form.name,
                    form.args.join(", "),
                    if form.noun.starts_with(['a', 'e', 'i', 'o', 'u']) {
                        "an"
                    } else {
                        "a"
                    },
                    form.noun,
                    form.var,
                    form.name
                )),
            );
            return None;
        }
        let Some(info) = vocab::function(&f.name) else {
            let mut d = Diagnostic::error(
                codes::UNKNOWN_FUNCTION,
                format!("unknown function `{}`", f.name),
                f.span,
            )
            .with_label("not a function");
            let callable = vocab::FUNCTIONS
                .iter()
                .filter(|f| matches!(f.kind, FuncKind::Math(_) | FuncKind::Dot));
            if self.names.contains_key(&f.name) {
                d = d.with_help(&format!(
                    "`{}` is a value; to multiply, write `{} * (...)`",
                    f.name, f.name
                ));
            } else if let Some(s) = closest(&f.name, vocab::FUNCTIONS.iter().map(|f| f.name)) {
                d = d.with_help(&format!("did you mean `{s}`?"));
            } else {
                let names: Vec<&str> = callable.map(|f| f.name).collect();
                d = d.with_note(&format!("the functions are {}", names.join(", ")));
            }
            self.err(d);
            return None;
        };
        if let Some(k) = info.arity
            && k != args.len()
        {
            let s = |n: usize| if n == 1 { "" } else { "s" };
            self.err(
                Diagnostic::error(
                    codes::ARITY,
                    format!(
                        "`{}` takes {k} argument{} but {} {} given",
                        f.name,
                        s(k),
                        args.len(),
                        if args.len() == 1 { "was" } else { "were" }
                    ),
                    e.span,
                )
                .with_label(&format!("expected {k} argument{}", s(k))),
            );
            return None;
        }
        match info.kind {
            FuncKind::Math(func) => Some(Expr::Call(func, Box::new(self.resolve(&args[0], ctx)?))),
            FuncKind::Dot => {
                if !ctx.dot {
                    self.err(
                        Diagnostic::error(
                            codes::MISPLACED_FORM,
                            format!("`dot` is not allowed in {}", ctx.what),
                            e.span,
                        )
                        .with_label("time derivative here")
                        .with_help(
                            "`dot(...)` may appear only in `kinetic`, `constraint` and `input` items",
                        ),
                    );
                    return None;
                }
                let inner = self.resolve(&args[0], CONFIG_ONLY("the argument of `dot`"))?;
                Some(Expr::Dot(Box::new(inner)))
            }
            FuncKind::Diag => {
                self.err(
                    Diagnostic::error(
                        codes::MISPLACED_FORM,
                        format!("`diag` is not allowed in {}", ctx.what),
                        e.span,
                    )
                    .with_label("matrix here")
                    .with_help("`diag(...)` is only the whole metric: `metric diag(m, m, J);`"),
                );
                None
            }
        }
    }
}

pub(super) fn is_literal_zero(e: &ast::Expr) -> bool {
    match &e.kind {
        ExprKind::Num(n) => n.is_zero(),
        ExprKind::Neg(inner) => is_literal_zero(inner),
        _ => false,
    }
}

pub(super) fn any_leaf(e: &Expr, f: &impl Fn(&Expr) -> bool) -> bool {
    e.any_node(f)
}

pub(super) fn mentions_velocity(e: &Expr) -> bool {
    any_leaf(e, &|x| matches!(x, Expr::Vel(_) | Expr::Dot(_)))
}

pub(super) fn mentions_configuration(e: &Expr) -> bool {
    any_leaf(e, &|x| matches!(x, Expr::Coord(_) | Expr::Entry { .. }))
}
