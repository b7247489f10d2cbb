//! Semantic checks: resolve names, inline `let`s, verify the structure (sizes, symmetry, velocity
//! degrees, constant initial values, admissibility), and build the [`System`].

use crate::ast::{self, ExprKind, Ident, Item, ItemKind, MetricExpr, SpecFile};
use crate::codes;
use crate::degree::{Deg, degree};
use crate::diagnostic::Diagnostic;
use crate::eval::{EvalEnv, rotvec};
use crate::factors::{self, SymbolKind, VelocityNames};
use crate::span::Span;
use crate::suggest::closest;
use crate::system::*;
use crate::vocab::{self, FuncKind, GAIN_NAMES};
use std::collections::HashMap;

/// A spec that passed every check: the [`System`] and any warnings.
#[derive(Clone, Debug, PartialEq)]
pub struct Checked {
    pub system: System,
    pub warnings: Vec<Diagnostic>,
}

/// Checks a parsed spec. On failure returns every error found (warnings are dropped then).
///
/// ```
/// let f = nhpid_spec::parse("system S { space x: R; metric diag(1); morse x^2; gains kp = 1, kd = 1, ki = 0; }").unwrap();
/// let c = nhpid_spec::check(&f).unwrap();
/// assert_eq!(c.system.frame_names(), ["dx"]);
/// ```
pub fn check(file: &SpecFile) -> Result<Checked, Vec<Diagnostic>> {
    let mut cx = Cx::default();
    let system = cx.run(file);
    let (errors, warnings): (Vec<_>, Vec<_>) = cx.diags.into_iter().partition(Diagnostic::is_error);
    match system {
        Some(system) if errors.is_empty() => Ok(Checked { system, warnings }),
        _ if errors.is_empty() => Err(vec![Diagnostic::error(
            codes::MISSING_ITEM,
            "the spec is incomplete",
            file.name.span,
        )]),
        _ => Err(errors),
    }
}

#[derive(Clone, Copy, Debug)]
enum Binding {
    Coord(usize),
    Rot { factor: usize, dim: u8 },
    Vel(usize),
    Param(usize),
    Let(usize),
}

struct Def {
    binding: Binding,
    span: Span,
}

struct LetInfo {
    expr: Expr,
    span: Span,
    used: bool,
}

/// Where an expression sits, which decides what it may mention.
#[derive(Clone, Copy)]
struct Ctx {
    velocities: bool,
    dot: bool,
    /// For messages: "the metric", "the Morse function", ...
    what: &'static str,
}

const CONFIG_ONLY: fn(&'static str) -> Ctx = |what| Ctx {
    velocities: false,
    dot: false,
    what,
};
const WITH_VELOCITIES: fn(&'static str) -> Ctx = |what| Ctx {
    velocities: true,
    dot: true,
    what,
};

#[derive(Default)]
struct Cx {
    diags: Vec<Diagnostic>,
    names: HashMap<String, Def>,
    /// Names in definition order, for deterministic suggestions.
    order: Vec<String>,
    factors: Vec<Factor>,
    params: Vec<(Param, bool)>,
    lets: Vec<LetInfo>,
    /// Every `let` in the file, for "used before its definition".
    all_lets: HashMap<String, Span>,
    /// Set when `space` is missing or has an error: then unknown names and the metric size are
    /// not reported, since they would only echo the broken declaration.
    space_broken: bool,
}

impl Cx {
    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn define(&mut self, id: &Ident, binding: Binding, label: &str) {
        if let Some(why) = vocab::reserved(&id.name) {
            self.err(
                Diagnostic::error(
                    codes::RESERVED_NAME,
                    format!("`{}` is reserved: it is {why}", id.name),
                    id.span,
                )
                .with_label("cannot be used as a name")
                .with_help(&format!("choose another name, e.g. `{}_`", id.name)),
            );
            return;
        }
        if let Some(old) = self.names.get(&id.name) {
            let d = Diagnostic::error(
                codes::DUPLICATE_NAME,
                format!("the name `{}` is defined twice", id.name),
                id.span,
            )
            .with_label(if label.is_empty() {
                "redefined here"
            } else {
                label
            })
            .with_secondary(old.span, "first defined here")
            .with_help("every coordinate, velocity, parameter and `let` needs its own name");
            self.err(d);
            return;
        }
        self.names.insert(
            id.name.clone(),
            Def {
                binding,
                span: id.span,
            },
        );
        self.order.push(id.name.clone());
    }

    fn n(&self) -> usize {
        self.factors.iter().map(|f| f.velocities.len()).sum()
    }

    fn frame_list(&self) -> String {
        let v: Vec<String> = self
            .factors
            .iter()
            .flat_map(|f| f.velocities.iter().map(|v| format!("`{v}`")))
            .collect();
        v.join(", ")
    }

    fn run(&mut self, file: &SpecFile) -> Option<System> {
        let sys_name = &file.name;
        if vocab::reserved(&sys_name.name).is_some() {
            self.define(sys_name, Binding::Param(usize::MAX), "");
        }
        // ---- space ----
        let spaces: Vec<&Item> = file
            .items
            .iter()
            .filter(|i| matches!(i.kind, ItemKind::Space(_)))
            .collect();
        match spaces.first() {
            None => self.err(
                Diagnostic::error(codes::MISSING_ITEM, "missing `space` item", sys_name.span)
                    .with_label("this system has no configuration space")
                    .with_help("declare the configuration space first, e.g. `space x: R, y: R, theta: S1;`"),
            ),
            Some(first) => {
                if !std::ptr::eq(*first, &file.items[0]) {
                    self.err(
                        Diagnostic::error(codes::SPACE_NOT_FIRST, "`space` must be the first item", first.keyword)
                            .with_label("declared here")
                            .with_secondary(file.items[0].span, "this item comes before it")
                            .with_help("move the `space` item to the top of the system"),
                    );
                }
                for extra in &spaces[1..] {
                    self.duplicate_item(extra, first);
                }
                if let ItemKind::Space(decls) = &first.kind {
                    let before = self.diags.len();
                    self.space(decls);
                    self.space_broken |= self.diags.len() > before;
                }
            }
        }
        if spaces.is_empty() {
            self.space_broken = true;
        }
        // ---- params (visible everywhere) ----
        for item in &file.items {
            if let ItemKind::Param(ps) = &item.kind {
                for p in ps {
                    let idx = self.params.len();
                    self.define(&p.name, Binding::Param(idx), "");
                    self.params.push((
                        Param {
                            name: p.name.name.clone(),
                            default: p.value,
                            span: p.span,
                        },
                        false,
                    ));
                }
            }
        }
        for item in &file.items {
            if let ItemKind::Let(name, _) = &item.kind {
                self.all_lets.entry(name.name.clone()).or_insert(name.span);
            }
        }
        // ---- everything else, in order ----
        let mut metric: Option<(Metric, &Item)> = None;
        let mut constraints = Vec::new();
        let mut inputs: Vec<Input> = Vec::new();
        let mut morse: Option<(Spanned<Expr>, &Item)> = None;
        let mut potential: Option<(Spanned<Expr>, &Item)> = None;
        let mut gains: Option<&Item> = None;
        let mut initial: Option<&Item> = None;
        let mut disturbance: Option<&Item> = None;
        let mut options = Options::default();
        let mut option_spans: HashMap<String, Span> = HashMap::new();
        for item in &file.items {
            match &item.kind {
                ItemKind::Space(_) | ItemKind::Param(_) => {}
                ItemKind::Let(name, e) => {
                    let value = self.resolve(e, WITH_VELOCITIES("a `let`"));
                    let idx = self.lets.len();
                    self.lets.push(LetInfo {
                        expr: value.unwrap_or(Expr::Num(Number::ZERO)),
                        span: name.span,
                        used: false,
                    });
                    self.define(name, Binding::Let(idx), "");
                }
                ItemKind::Metric(m) => {
                    let value = self.metric(m);
                    self.once_metric(&mut metric, value, item);
                }
                ItemKind::Kinetic(e) => {
                    let value = self.kinetic(e);
                    self.once_metric(&mut metric, value, item);
                }
                ItemKind::Constraint(e) => {
                    if let Some(c) = self.constraint(e) {
                        constraints.push(Spanned {
                            value: c,
                            span: e.span,
                        });
                    }
                }
                ItemKind::Input(name, e) => {
                    if let Some(input) = self.input(name, e, &inputs) {
                        inputs.push(input);
                    }
                }
                ItemKind::Morse(e) | ItemKind::Potential(e) => {
                    let is_morse = matches!(item.kind, ItemKind::Morse(_));
                    let what = if is_morse {
                        "the Morse function"
                    } else {
                        "the potential"
                    };
                    let value = self.resolve(e, CONFIG_ONLY(what)).map(|value| Spanned {
                        value,
                        span: e.span,
                    });
                    let slot = if is_morse { &mut morse } else { &mut potential };
                    match slot {
                        Some((_, first)) => {
                            let first = *first;
                            self.duplicate_item(item, first);
                        }
                        None => *slot = value.map(|v| (v, item)),
                    }
                }
                ItemKind::Gains(_) | ItemKind::Initial(_) | ItemKind::Disturbance(_) => {
                    let slot = match item.kind {
                        ItemKind::Gains(_) => &mut gains,
                        ItemKind::Initial(_) => &mut initial,
                        _ => &mut disturbance,
                    };
                    match slot {
                        Some(first) => {
                            let first = *first;
                            self.duplicate_item(item, first);
                        }
                        None => *slot = Some(item),
                    }
                }
                ItemKind::Option(name, value) => {
                    self.option(name, value, &mut options, &mut option_spans)
                }
            }
        }
        if options.parameters == Parameters::Fixed && self.params.is_empty() {
            if let Some(&span) = option_spans.get("parameters") {
                self.diags.push(
                    Diagnostic::warning(
                        codes::NOTHING_TO_FIX,
                        "`option parameters = fixed;` but the spec has no `param`",
                        span,
                    )
                    .with_label("nothing to fix")
                    .with_note("gains stay overridable either way"),
                );
            }
        }
        // ---- required items ----
        let missing = |what: &str, example: &str| {
            Diagnostic::error(
                codes::MISSING_ITEM,
                format!("missing `{what}` item"),
                sys_name.span,
            )
            .with_label(&format!("this system has no `{what}`"))
            .with_help(&format!("add e.g. `{example}`"))
        };
        if metric.is_none()
            && !file
                .items
                .iter()
                .any(|i| matches!(i.kind, ItemKind::Metric(_) | ItemKind::Kinetic(_)))
        {
            self.err(missing(
                "metric",
                "metric diag(m, m, J);` or `kinetic 0.5 * m * dx^2;",
            ));
        }
        if !file
            .items
            .iter()
            .any(|i| matches!(i.kind, ItemKind::Morse(_)))
        {
            self.err(missing("morse", "morse 0.5 * x^2;"));
        }
        let gains = match gains {
            Some(item) => self.gains(item),
            None => {
                self.err(missing("gains", "gains kp = 10, kd = 3, ki = 0.5;"));
                None
            }
        };
        let (init, init_item) = match initial {
            Some(
                item @ Item {
                    kind: ItemKind::Initial(assigns),
                    ..
                },
            ) => (self.initial(assigns), Some(item)),
            _ => (Some(self.default_initial()), None),
        };
        let dist = match disturbance {
            Some(Item {
                kind: ItemKind::Disturbance(v),
                ..
            }) => self.disturbance(v),
            _ => vec![0.0; self.n()],
        };
        self.warn_unused();
        if self.diags.iter().any(Diagnostic::is_error) {
            return None;
        }
        let system = System {
            name: sys_name.name.clone(),
            name_span: sys_name.span,
            factors: self.factors.clone(),
            params: self.params.iter().map(|(p, _)| p.clone()).collect(),
            metric: metric?.0,
            constraints,
            inputs,
            morse: morse?.0,
            potential: potential.map(|p| p.0),
            gains: gains?,
            initial: init?,
            disturbance: dist,
            options,
        };
        if let Some(item) = init_item {
            self.admissible(&system, item);
        }
        Some(system)
    }

    fn duplicate_item(&mut self, item: &Item, first: &Item) {
        let kw = item.kind.keyword();
        self.err(
            Diagnostic::error(
                codes::DUPLICATE_ITEM,
                format!("`{kw}` appears twice"),
                item.keyword,
            )
            .with_label("second occurrence")
            .with_secondary(first.keyword, "first occurrence")
            .with_help(&format!(
                "a system has one `{kw}` item; merge or remove one"
            )),
        );
    }

    fn once_metric<'a>(
        &mut self,
        slot: &mut Option<(Metric, &'a Item)>,
        value: Option<Metric>,
        item: &'a Item,
    ) {
        match slot {
            Some((_, first)) => {
                let first = *first;
                if first.kind.keyword() == item.kind.keyword() {
                    self.duplicate_item(item, first);
                } else {
                    self.err(
                        Diagnostic::error(codes::DUPLICATE_ITEM, "both `metric` and `kinetic` are given", item.keyword)
                            .with_label(&format!("`{}` here", item.kind.keyword()))
                            .with_secondary(first.keyword, &format!("`{}` here", first.kind.keyword()))
                            .with_help("give the metric either as a matrix (`metric`) or as a kinetic energy (`kinetic`), not both"),
                    );
                }
            }
            None => {
                if let Some(v) = value {
                    *slot = Some((v, item));
                }
            }
        }
    }

    fn space(&mut self, decls: &[ast::FactorDecl]) {
        let mut offset = 0;
        for d in decls {
            let index = self.factors.len();
            let Some(info) = factors::lookup(&d.kind.name) else {
                let keywords: Vec<&str> = factors::FACTOR_TABLE.iter().map(|f| f.keyword).collect();
                let mut diag = Diagnostic::error(
                    codes::UNKNOWN_FACTOR,
                    format!("unknown factor kind `{}`", d.kind.name),
                    d.kind.span,
                )
                .with_label("not a factor kind")
                .with_note(&format!("the factor kinds are {}", keywords.join(", ")));
                if let Some(k) = closest(&d.kind.name, keywords.iter().copied()) {
                    diag = diag.with_help(&format!("did you mean `{k}`?"));
                }
                self.err(diag);
                // keep the name bound so later uses do not cascade into "unknown name"
                self.define(&d.name, Binding::Coord(index), "");
                continue;
            };
            let velocities: Vec<Ident> = match (info.velocities, &d.args) {
                (VelocityNames::Prefixed, None) => {
                    vec![Ident {
                        name: format!("d{}", d.name.name),
                        span: d.name.span,
                    }]
                }
                (VelocityNames::Listed(k), Some(args)) if args.len() == k => args.clone(),
                (VelocityNames::Prefixed, Some(_)) => {
                    self.err(
                        Diagnostic::error(
                            codes::FACTOR_ARITY,
                            format!("`{}` takes no velocity names", info.keyword),
                            d.span,
                        )
                        .with_label(&format!(
                            "its velocity is named `d{}` automatically",
                            d.name.name
                        ))
                        .with_help(&format!("write `{}`", info.example(&d.name.name))),
                    );
                    continue;
                }
                (VelocityNames::Listed(k), args) => {
                    let given = args.as_ref().map_or(0, Vec::len);
                    self.err(
                        Diagnostic::error(
                            codes::FACTOR_ARITY,
                            format!("`{}` needs {k} velocity names, {given} given", info.keyword),
                            d.span,
                        )
                        .with_label(&format!("expected {k} names in parentheses"))
                        .with_help(&format!("write e.g. `{}`", info.example(&d.name.name))),
                    );
                    continue;
                }
            };
            let binding = match info.symbol {
                SymbolKind::Scalar => Binding::Coord(index),
                SymbolKind::Matrix { dim } => Binding::Rot { factor: index, dim },
            };
            self.define(&d.name, binding, "");
            for (k, v) in velocities.iter().enumerate() {
                let label = if info.velocities == VelocityNames::Prefixed {
                    format!(
                        "the velocity `{}` of `{}` is defined here",
                        v.name, d.name.name
                    )
                } else {
                    String::new()
                };
                self.define(v, Binding::Vel(offset + k), &label);
            }
            self.factors.push(Factor {
                name: d.name.name.clone(),
                kind: info.kind,
                velocities: velocities.iter().map(|v| v.name.clone()).collect(),
                frame_offset: offset,
                span: d.span,
            });
            offset += velocities.len();
        }
    }

    // ---- expressions ----

    fn unknown_name(&mut self, id: &Ident, use_span: Span) {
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

    fn no_velocity_here(&mut self, ctx: Ctx, span: Span, what: &str, def: Option<Span>) {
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
    fn resolve(&mut self, e: &ast::Expr, ctx: Ctx) -> Option<Expr> {
        match &e.kind {
            ExprKind::Num(n) => Some(Expr::Num(*n)),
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
                    Binding::Rot { dim, .. } => {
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
                        Some(value)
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
                    Some(Binding::Rot { factor, dim }) => {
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
                        ok.then_some(Expr::RotEntry {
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

    fn call(&mut self, e: &ast::Expr, f: &Ident, args: &[ast::Expr], ctx: Ctx) -> Option<Expr> {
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
            FuncKind::Rotvec => {
                self.err(
                    Diagnostic::error(codes::MISPLACED_FORM, format!("`rotvec` is not allowed in {}", ctx.what), e.span)
                        .with_label("rotation here")
                        .with_help("`rotvec(a, b, c)` is only the initial value of a rotation factor: `initial Q = rotvec(...)`"),
                );
                None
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

    // ---- metric, kinetic, constraints ----

    fn metric(&mut self, m: &MetricExpr) -> Option<Metric> {
        let n = self.n();
        let frame = self.frame_list();
        let size_note = format!("the frame has n = {n} velocities: {frame}");
        let ctx = CONFIG_ONLY("the metric");
        match m {
            MetricExpr::Diag(es, span) => {
                let entries: Vec<Option<Expr>> = es.iter().map(|e| self.resolve(e, ctx)).collect();
                if self.space_broken {
                    return None;
                }
                if es.len() != n {
                    self.err(
                        Diagnostic::error(
                            codes::METRIC_SIZE,
                            format!("the metric needs {n} diagonal entries, found {}", es.len()),
                            *span,
                        )
                        .with_label(&plural(es.len(), "entry", "entries"))
                        .with_note(&size_note),
                    );
                    return None;
                }
                let entries: Vec<Expr> = entries.into_iter().collect::<Option<_>>()?;
                let rows = (0..n)
                    .map(|i| {
                        (0..n)
                            .map(|j| {
                                if i == j {
                                    entries[i].clone()
                                } else {
                                    Expr::Num(Number::ZERO)
                                }
                            })
                            .collect()
                    })
                    .collect();
                Some(Metric::Matrix {
                    entries: rows,
                    span: *span,
                })
            }
            MetricExpr::Matrix(rows, span) => {
                let resolved: Vec<Vec<Option<Expr>>> = rows
                    .iter()
                    .map(|(r, _)| r.iter().map(|e| self.resolve(e, ctx)).collect())
                    .collect();
                if self.space_broken {
                    return None;
                }
                let mut ok = true;
                if rows.len() != n {
                    ok = false;
                    self.err(
                        Diagnostic::error(
                            codes::METRIC_SIZE,
                            format!("the metric needs {n} rows, found {}", rows.len()),
                            *span,
                        )
                        .with_label(&format!("{} rows", rows.len()))
                        .with_note(&size_note),
                    );
                }
                for (r, rspan) in rows {
                    if r.len() != n {
                        ok = false;
                        self.err(
                            Diagnostic::error(
                                codes::METRIC_SIZE,
                                format!("a metric row needs {n} entries, found {}", r.len()),
                                *rspan,
                            )
                            .with_label(&plural(r.len(), "entry", "entries"))
                            .with_note(&size_note),
                        );
                    }
                }
                if !ok {
                    return None;
                }
                let entries: Vec<Vec<Expr>> = resolved
                    .into_iter()
                    .map(|r| r.into_iter().collect::<Option<Vec<_>>>())
                    .collect::<Option<_>>()?;
                for i in 0..n {
                    for j in i + 1..n {
                        if entries[i][j] != entries[j][i] {
                            self.err(
                                Diagnostic::error(codes::METRIC_ASYMMETRIC, "the metric is not symmetric", rows[i].0[j].span)
                                    .with_label(&format!("entry [{i}][{j}]"))
                                    .with_secondary(rows[j].0[i].span, &format!("differs from entry [{j}][{i}]"))
                                    .with_help("a metric is symmetric: write the same expression in both places"),
                            );
                            return None;
                        }
                    }
                }
                Some(Metric::Matrix {
                    entries,
                    span: *span,
                })
            }
        }
    }

    fn kinetic(&mut self, e: &ast::Expr) -> Option<Metric> {
        let value = self.resolve(e, WITH_VELOCITIES("the kinetic energy"))?;
        if !matches!(degree(&value), Deg::Poly(2, 2)) {
            let (span, label) = offending_term(e, &value, 2);
            self.err(
                Diagnostic::error(
                    codes::NOT_QUADRATIC,
                    "the kinetic energy is not quadratic in the frame velocities",
                    span,
                )
                .with_label(&label)
                .with_help(&format!(
                    "every term must be a product of exactly two of {}",
                    self.frame_list()
                )),
            );
            return None;
        }
        Some(Metric::Kinetic(Spanned {
            value,
            span: e.span,
        }))
    }

    fn constraint(&mut self, e: &ast::Expr) -> Option<Expr> {
        self.one_form(
            e,
            "constraint",
            WITH_VELOCITIES("a constraint"),
            "a constraint is a one-form ω(v) = 0, linear in the velocities",
        )
    }

    /// `input NAME = EXPR;`: the same linear-in-velocities form as a constraint (the covector
    /// `b_i` is read off the coefficients), with a name unique among the inputs.
    fn input(&mut self, name: &Ident, e: &ast::Expr, seen: &[Input]) -> Option<Input> {
        if let Some(why) = vocab::reserved(&name.name) {
            self.err(
                Diagnostic::error(
                    codes::RESERVED_NAME,
                    format!("`{}` is reserved: it is {why}", name.name),
                    name.span,
                )
                .with_label("cannot be used as an input name")
                .with_help(&format!("choose another name, e.g. `{}_`", name.name)),
            );
            return None;
        }
        if let Some(first) = seen.iter().find(|i| i.name == name.name) {
            self.err(
                Diagnostic::error(
                    codes::DUPLICATE_NAME,
                    format!("the input `{}` is defined twice", name.name),
                    name.span,
                )
                .with_label("redefined here")
                .with_secondary(first.name_span, "first defined here")
                .with_help("every input needs its own name"),
            );
            return None;
        }
        let value = self.one_form(
            e,
            "input",
            WITH_VELOCITIES("an input"),
            "an input is a force covector written as a one-form b(v), linear in the velocities",
        )?;
        Some(Input {
            name: name.name.clone(),
            name_span: name.span,
            form: Spanned {
                value,
                span: e.span,
            },
        })
    }

    /// A one-form: linear (homogeneous of degree 1) in the frame velocities.
    fn one_form(&mut self, e: &ast::Expr, noun: &str, ctx: Ctx, shape: &str) -> Option<Expr> {
        let value = self.resolve(e, ctx)?;
        match degree(&value) {
            Deg::Poly(1, 1) => Some(value),
            Deg::Zero | Deg::Poly(0, 0) => {
                self.err(
                    Diagnostic::error(
                        codes::NO_VELOCITY,
                        format!("the {noun} names no velocity"),
                        e.span,
                    )
                    .with_label("no frame velocity in here")
                    .with_help(&format!("{shape} {}", self.frame_list())),
                );
                None
            }
            _ => {
                let (span, label) = offending_term(e, &value, 1);
                self.err(
                    Diagnostic::error(
                        codes::NOT_LINEAR,
                        format!("the {noun} is not linear in the frame velocities"),
                        span,
                    )
                    .with_label(&label)
                    .with_help(
                        "every term must be one velocity times a function of the configuration",
                    ),
                );
                None
            }
        }
    }

    // ---- gains, options, initial, disturbance ----

    fn gains(&mut self, item: &Item) -> Option<Gains> {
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

    fn option(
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
        if !info.values.contains(&value.name.as_str()) {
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
            "projection" => {
                options.projection = vocab::projection_route(&value.name).unwrap_or_default()
            }
            "compensate_potential" => options.compensate_potential = value.name == "true",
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

    fn default_initial(&self) -> Initial {
        let config = self
            .factors
            .iter()
            .map(|f| match factors::info(f.kind).symbol {
                SymbolKind::Matrix { .. } => InitialValue::Rotation(rotvec([0.0; 3])),
                SymbolKind::Scalar => InitialValue::Scalar(0.0),
            })
            .collect();
        Initial {
            config,
            velocity: vec![0.0; self.n()],
        }
    }

    /// Resolves and evaluates a constant expression (numbers, parameters, functions).
    fn constant(&mut self, e: &ast::Expr) -> Option<f64> {
        let value = self.resolve(
            e,
            Ctx {
                velocities: false,
                dot: false,
                what: "an initial value",
            },
        )?;
        if mentions_configuration(&value) {
            self.err(
                Diagnostic::error(
                    codes::NOT_CONSTANT,
                    "initial values must be constant",
                    e.span,
                )
                .with_label("this depends on the configuration")
                .with_help("use numbers, parameters and functions of them"),
            );
            return None;
        }
        let params: Vec<f64> = self
            .params
            .iter()
            .map(|(p, _)| p.default.to_f64())
            .collect();
        let env = EvalEnv {
            config: Vec::new(),
            velocity: Vec::new(),
            params,
            offsets: Vec::new(),
        };
        let v = value.eval(&env);
        if !v.is_finite() {
            self.err(
                Diagnostic::error(
                    codes::NOT_FINITE,
                    "the initial value is not a finite number",
                    e.span,
                )
                .with_label(&format!("evaluates to {v}"))
                .with_note("evaluated with the parameter defaults"),
            );
            return None;
        }
        Some(v)
    }

    fn initial(&mut self, assigns: &[ast::Assign]) -> Option<Initial> {
        let mut init = self.default_initial();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        let mut ok = true;
        for a in assigns {
            if let Some(&first) = seen.get(a.name.name.as_str()) {
                ok = false;
                self.err(
                    Diagnostic::error(
                        codes::DUPLICATE_VALUE,
                        format!("`{}` is given an initial value twice", a.name.name),
                        a.name.span,
                    )
                    .with_label("set again here")
                    .with_secondary(first, "first set here"),
                );
                continue;
            }
            seen.insert(&a.name.name, a.name.span);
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
                Some(Binding::Rot { factor, .. }) => match &a.value.kind {
                    ExprKind::Call(f, args) if f.name == "rotvec" && args.len() == 3 => {
                        let w: Vec<Option<f64>> = args.iter().map(|x| self.constant(x)).collect();
                        match w.as_slice() {
                            [Some(w0), Some(w1), Some(w2)] if factor < init.config.len() => {
                                init.config[factor] =
                                    InitialValue::Rotation(rotvec([*w0, *w1, *w2]));
                            }
                            _ => ok = false,
                        }
                    }
                    _ => {
                        ok = false;
                        self.err(
                            Diagnostic::error(codes::MISPLACED_FORM, format!("the initial value of the rotation `{}` must be `rotvec(a, b, c)`", a.name.name), a.value.span)
                                .with_label("not a rotation")
                                .with_help(&format!("write e.g. `{} = rotvec(0.4, -0.3, 0.5)` (a rotation vector, exp(hat(a, b, c)))", a.name.name)),
                        );
                    }
                },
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

    fn disturbance(&mut self, assigns: &[ast::NumAssign]) -> Vec<f64> {
        let mut out = vec![0.0; self.n()];
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for a in assigns {
            if let Some(&first) = seen.get(a.name.name.as_str()) {
                self.err(
                    Diagnostic::error(
                        codes::DUPLICATE_VALUE,
                        format!("the disturbance on `{}` is set twice", a.name.name),
                        a.name.span,
                    )
                    .with_label("set again here")
                    .with_secondary(first, "first set here"),
                );
                continue;
            }
            seen.insert(&a.name.name, a.name.span);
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
    fn admissible(&mut self, system: &System, item: &Item) {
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

    fn warn_unused(&mut self) {
        for (p, used) in &self.params {
            if !used {
                let d = Diagnostic::warning(
                    codes::UNUSED_PARAM,
                    format!("the parameter `{}` is never used", p.name),
                    p.span,
                )
                .with_label("declared here");
                self.diags.push(d);
            }
        }
        let unused: Vec<Diagnostic> = self
            .lets
            .iter()
            .zip(
                self.order
                    .iter()
                    .filter(|n| matches!(self.names[*n].binding, Binding::Let(_))),
            )
            .filter(|(l, _)| !l.used)
            .map(|(l, name)| {
                Diagnostic::warning(codes::UNUSED_LET, format!("`{name}` is never used"), l.span)
                    .with_label("defined here")
            })
            .collect();
        self.diags.extend(unused);
    }
}

fn is_literal_zero(e: &ast::Expr) -> bool {
    match &e.kind {
        ExprKind::Num(n) => n.is_zero(),
        ExprKind::Neg(inner) => is_literal_zero(inner),
        _ => false,
    }
}

fn any_leaf(e: &Expr, f: &impl Fn(&Expr) -> bool) -> bool {
    f(e) || match e {
        Expr::Neg(a) | Expr::Call(_, a) | Expr::Dot(a) => any_leaf(a, f),
        Expr::Binary(_, a, b) => any_leaf(a, f) || any_leaf(b, f),
        _ => false,
    }
}

fn mentions_velocity(e: &Expr) -> bool {
    any_leaf(e, &|x| matches!(x, Expr::Vel(_) | Expr::Dot(_)))
}

fn mentions_configuration(e: &Expr) -> bool {
    any_leaf(e, &|x| matches!(x, Expr::Coord(_) | Expr::RotEntry { .. }))
}

/// The first top-level term (of the sum as written) whose velocity degree is not `want`, and a
/// label saying what is wrong with it.
fn offending_term(e: &ast::Expr, value: &Expr, want: u32) -> (Span, String) {
    let mut terms = Vec::new();
    collect_terms(e, value, &mut terms);
    for (ast_term, term) in &terms {
        let label = match degree(term) {
            Deg::Zero => continue,
            Deg::Poly(a, b) if a == want && b == want => continue,
            Deg::Poly(a, b) if a == b => {
                format!("this term has degree {a} in the velocities, not {want}")
            }
            Deg::Poly(a, b) => format!("this term mixes degrees {a} to {b} in the velocities"),
            Deg::NonPoly(why) => format!("{why}: not polynomial in the velocities"),
        };
        return (ast_term.span, label);
    }
    (e.span, format!("not of degree {want} in the velocities"))
}

fn collect_terms<'a>(e: &'a ast::Expr, value: &'a Expr, out: &mut Vec<(&'a ast::Expr, &'a Expr)>) {
    match (&e.kind, value) {
        (ExprKind::Binary(BinOp::Add | BinOp::Sub, a, b), Expr::Binary(_, va, vb)) => {
            collect_terms(a, va, out);
            collect_terms(b, vb, out);
        }
        (ExprKind::Neg(a), Expr::Neg(va)) => collect_terms(a, va, out),
        _ => out.push((e, value)),
    }
}

/// `"1 entry"`, `"3 entries"`.
fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}
