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
    /// The validated system.
    pub system: System,
    /// What the checks found questionable but allowed (unused names, options without effect).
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

/// What [`Cx::items`] gathers for [`Cx::assemble`]: the resolved items, and the items that are
/// checked once every declaration is known.
#[derive(Default)]
struct Items<'a> {
    metric: Option<(Metric, &'a Item)>,
    constraints: Vec<Spanned<Expr>>,
    inputs: Vec<Input>,
    morse: Option<(Spanned<Expr>, &'a Item)>,
    potential: Option<(Spanned<Expr>, &'a Item)>,
    gains: Option<&'a Item>,
    initial: Option<&'a Item>,
    disturbance: Option<&'a Item>,
    reference: Option<&'a Item>,
    limits: Vec<&'a Item>,
    options: Options,
    /// Where each option was set, for duplicates and for [`Cx::warn_nothing_to_fix`].
    option_spans: HashMap<String, Span>,
}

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

    /// The whole check, in phases: the `space` (everything else names its coordinates), the
    /// `param`s (visible everywhere), the other items in order, then the required items and the
    /// assembled [`System`].
    fn run(&mut self, file: &SpecFile) -> Option<System> {
        let sys_name = &file.name;
        if vocab::reserved(&sys_name.name).is_some() {
            self.define(sys_name, Binding::Param(usize::MAX), "");
        }
        self.space_item(file);
        self.declare_params(file);
        let mut items = self.items(file);
        // Inputs may follow the `limit` item that names them.
        self.limits(&items.limits, &mut items.inputs);
        self.warn_nothing_to_fix(&items);
        self.assemble(file, items)
    }

    /// The `space` item: first, once, and with a well-formed declaration (else the names it
    /// would define are unknown, and [`Cx::space_broken`] quiets the echoes).
    fn space_item(&mut self, file: &SpecFile) {
        let sys_name = &file.name;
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
    }

    /// Defines every `param` (a parameter may be used above its item) and remembers every
    /// `let`, for "used before its definition".
    fn declare_params(&mut self, file: &SpecFile) {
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
    }

    /// Every item but `space` and `param`, in order: `let`s are resolved where they stand, the
    /// expression items are resolved once, and the items checked against the finished
    /// declarations (gains, initial values, disturbance, reference) are only collected.
    fn items<'a>(&mut self, file: &'a SpecFile) -> Items<'a> {
        let mut items = Items::default();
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
                    self.once_metric(&mut items.metric, value, item);
                }
                ItemKind::Kinetic(e) => {
                    let value = self.kinetic(e);
                    self.once_metric(&mut items.metric, value, item);
                }
                ItemKind::Constraint(e) => {
                    if let Some(c) = self.constraint(e) {
                        items.constraints.push(Spanned {
                            value: c,
                            span: e.span,
                        });
                    }
                }
                ItemKind::Input(name, e) => {
                    if let Some(input) = self.input(name, e, &items.inputs) {
                        items.inputs.push(input);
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
                    let slot = if is_morse {
                        &mut items.morse
                    } else {
                        &mut items.potential
                    };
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
                        ItemKind::Gains(_) => &mut items.gains,
                        ItemKind::Initial(_) => &mut items.initial,
                        ItemKind::Reference(_) => &mut items.reference,
                        _ => &mut items.disturbance,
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
                    self.option(name, value, &mut items.options, &mut items.option_spans)
                }
                ItemKind::Limit(_) => items.limits.push(item),
            }
        }
        items
    }

    /// `option parameters = fixed;` in a spec without a `param` fixes nothing: a warning.
    fn warn_nothing_to_fix(&mut self, items: &Items) {
        if items.options.parameters == Parameters::Fixed
            && self.params.is_empty()
            && let Some(&span) = items.option_spans.get("parameters")
        {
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

    /// The required items (reported missing at the system's name), the items checked against
    /// the finished declarations, the unused-name warnings, and the [`System`] when no error
    /// was found (checked for an admissible initial state last: that needs the whole system).
    fn assemble(&mut self, file: &SpecFile, items: Items) -> Option<System> {
        let sys_name = &file.name;
        let missing = |what: &str, example: &str| {
            Diagnostic::error(
                codes::MISSING_ITEM,
                format!("missing `{what}` item"),
                sys_name.span,
            )
            .with_label(&format!("this system has no `{what}`"))
            .with_help(&format!("add e.g. `{example}`"))
        };
        if items.metric.is_none()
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
        let gains = match items.gains {
            Some(item) => self.gains(item),
            None => {
                self.err(missing("gains", "gains kp = 10, kd = 3, ki = 0.5;"));
                None
            }
        };
        let (init, init_item) = match items.initial {
            Some(
                item @ Item {
                    kind: ItemKind::Initial(assigns),
                    ..
                },
            ) => (self.initial(assigns), Some(item)),
            _ => (Some(self.default_initial()), None),
        };
        let dist = match items.disturbance {
            Some(Item {
                kind: ItemKind::Disturbance(v),
                ..
            }) => self.disturbance(v),
            _ => vec![0.0; self.n()],
        };
        let reference = match items.reference {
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
            metric: items.metric?.0,
            constraints: items.constraints,
            inputs: items.inputs,
            morse: items.morse?.0,
            potential: items.potential.map(|p| p.0),
            gains: gains?,
            initial: init?,
            disturbance: dist,
            reference: reference?,
            options: items.options,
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
