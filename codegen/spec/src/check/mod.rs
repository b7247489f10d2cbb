//! Semantic checks: resolve names, inline `let`s, verify the structure (sizes, symmetry, velocity
//! degrees, constant initial values, admissibility), and build the [`System`]. This module is the
//! driver (items in order, required items, unused names); each job has its own submodule:
//! [`space`] (factor declarations), [`resolve`] (names and calls), [`metric`] (metric, kinetic
//! energy, one-forms), [`settings`] (gains, options), [`initial`] (initial values, disturbance,
//! admissibility).

use crate::ast::{self, ExprKind, Ident, Item, ItemKind, MetricExpr, SpecFile};
use crate::codes;
use crate::degree::{Deg, degree};
use crate::diagnostic::Diagnostic;
use crate::eval::EvalEnv;
use crate::factors::{self, SymbolKind, VelocityNames};
use crate::span::Span;
use crate::suggest::closest;
use crate::system::*;
use crate::vocab::{self, FuncKind, GAIN_NAMES};
use std::collections::HashMap;

mod initial;
mod limits;
mod metric;
mod reference;
mod resolve;
mod settings;
mod space;

use resolve::mentions_configuration;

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
    let mut cx = Cx {
        // `t` is the reference's time only in a spec that has a `reference`; elsewhere it is
        // an ordinary name (an older spec may call a coordinate `t`)
        time_reserved: file
            .items
            .iter()
            .any(|i| matches!(i.kind, ItemKind::Reference(_))),
        ..Cx::default()
    };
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
    /// A matrix factor, used through its entries.
    Matrix {
        factor: usize,
        dim: u8,
        kind: FactorKind,
    },
    Vel(usize),
    Param(usize),
    Let(usize),
}

struct Def {
    binding: Binding,
    span: Span,
}

struct LetInfo {
    name: String,
    /// Shared by every use (an [`Expr::Let`] holds this body, not a copy).
    expr: std::sync::Arc<Expr>,
    span: Span,
    used: bool,
}

/// Where an expression sits, which decides what it may mention.
#[derive(Clone, Copy)]
struct Ctx {
    velocities: bool,
    dot: bool,
    /// Whether the time `t` may appear (only in `reference`).
    time: bool,
    /// For messages: "the metric", "the Morse function", ...
    what: &'static str,
}

const CONFIG_ONLY: fn(&'static str) -> Ctx = |what| Ctx {
    velocities: false,
    dot: false,
    time: false,
    what,
};
const WITH_VELOCITIES: fn(&'static str) -> Ctx = |what| Ctx {
    velocities: true,
    dot: true,
    time: false,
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
    /// Whether `t` is the time (the spec has a `reference` item).
    time_reserved: bool,
}

impl Cx {
    /// Whether `name` is given for the first time in one item (`seen` remembers the names so
    /// far); a repeat is DUPLICATE_VALUE at the repeat, with the first as a secondary label.
    fn first_time<'a>(
        &mut self,
        seen: &mut HashMap<&'a str, Span>,
        name: &'a ast::Ident,
        message: impl FnOnce(&str) -> String,
    ) -> bool {
        if let Some(&first) = seen.get(name.name.as_str()) {
            self.err(
                Diagnostic::error(codes::DUPLICATE_VALUE, message(&name.name), name.span)
                    .with_label("set again here")
                    .with_secondary(first, "first set here"),
            );
            return false;
        }
        seen.insert(&name.name, name.span);
        true
    }

    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// Whether a name is reserved, and why: [`vocab::reserved`], except the time `t` in a spec
    /// without a `reference`.
    fn reserved(&self, name: &str) -> Option<&'static str> {
        if name == vocab::TIME && !self.time_reserved {
            return None;
        }
        vocab::reserved(name)
    }

    fn define(&mut self, id: &Ident, binding: Binding, label: &str) {
        if let Some(why) = self.reserved(&id.name) {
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
        let mut reference: Option<&Item> = None;
        let mut limit_items: Vec<&Item> = Vec::new();
        let mut options = Options::default();
        let mut option_spans: HashMap<String, Span> = HashMap::new();
        for item in &file.items {
            match &item.kind {
                ItemKind::Space(_) | ItemKind::Param(_) => {}
                ItemKind::Let(name, e) => {
                    let value = self.resolve(e, WITH_VELOCITIES("a `let`"));
                    let idx = self.lets.len();
                    self.lets.push(LetInfo {
                        name: name.name.clone(),
                        expr: std::sync::Arc::new(value.unwrap_or(Expr::Num(Number::ZERO))),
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
                ItemKind::Gains(_)
                | ItemKind::Initial(_)
                | ItemKind::Disturbance(_)
                | ItemKind::Reference(_) => {
                    let slot = match item.kind {
                        ItemKind::Gains(_) => &mut gains,
                        ItemKind::Initial(_) => &mut initial,
                        ItemKind::Reference(_) => &mut reference,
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
                ItemKind::Limit(_) => limit_items.push(item),
            }
        }
        // Inputs may follow the `limit` item that names them.
        self.limits(&limit_items, &mut inputs);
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
        let reference = match reference {
            Some(
                item @ Item {
                    kind: ItemKind::Reference(assigns),
                    ..
                },
            ) => self.reference(assigns, item.span).map(Some),
            _ => Some(None),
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
            reference: reference?,
            options,
            lets: self
                .lets
                .iter()
                .map(|l| crate::system::Let {
                    name: l.name.clone(),
                    span: l.span,
                })
                .collect(),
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
