//! The language's fixed vocabulary: item keywords, functions, gains and options. The parser, the
//! checker, the reserved-name check and the docs test all read these tables.

use crate::factors::{self, FactorKind};
use crate::span::Span;
use crate::system::{Func, ProjectionRoute, Spanned};

/// Item keywords, in the order the docs describe them.
pub const ITEM_KEYWORDS: &[&str] = &[
    "space",
    "param",
    "let",
    "metric",
    "kinetic",
    "constraint",
    "input",
    "morse",
    "potential",
    "gains",
    "initial",
    "disturbance",
    "reference",
    "limit",
    "option",
];

/// The reserved time symbol of `reference` items.
pub const TIME: &str = "t";

/// What a function-call form means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FuncKind {
    /// An elementary function of one argument, valid anywhere.
    Math(Func),
    /// `dot(e)`: time derivative along the frame; only in `kinetic` and `constraint`.
    Dot,
    /// `diag(...)`: only as the whole `metric`.
    Diag,
}

/// One callable name.
#[derive(Clone, Copy, Debug)]
pub struct FunctionInfo {
    /// The name as written in specs.
    pub name: &'static str,
    /// Number of arguments; `None` for variadic (`diag`).
    pub arity: Option<usize>,
    /// Where the function may be used.
    pub kind: FuncKind,
    /// What it computes, for help texts and the docs.
    pub description: &'static str,
}

/// Every function the language knows: the checker, the completions and the docs' table read it.
pub const FUNCTIONS: &[FunctionInfo] = &[
    FunctionInfo {
        name: "sin",
        arity: Some(1),
        kind: FuncKind::Math(Func::Sin),
        description: "sine",
    },
    FunctionInfo {
        name: "cos",
        arity: Some(1),
        kind: FuncKind::Math(Func::Cos),
        description: "cosine",
    },
    FunctionInfo {
        name: "tan",
        arity: Some(1),
        kind: FuncKind::Math(Func::Tan),
        description: "tangent",
    },
    FunctionInfo {
        name: "atan",
        arity: Some(1),
        kind: FuncKind::Math(Func::Atan),
        description: "arctangent, in (−π/2, π/2)",
    },
    FunctionInfo {
        name: "exp",
        arity: Some(1),
        kind: FuncKind::Math(Func::Exp),
        description: "exponential",
    },
    FunctionInfo {
        name: "ln",
        arity: Some(1),
        kind: FuncKind::Math(Func::Ln),
        description: "natural logarithm",
    },
    FunctionInfo {
        name: "sqrt",
        arity: Some(1),
        kind: FuncKind::Math(Func::Sqrt),
        description: "square root",
    },
    FunctionInfo {
        name: "dot",
        arity: Some(1),
        kind: FuncKind::Dot,
        description: "time derivative along the frame, Σ_a X_a(e)·v_a",
    },
    FunctionInfo {
        name: "diag",
        arity: None,
        kind: FuncKind::Diag,
        description: "a diagonal metric",
    },
];

/// The function named `name`, if the language has one.
pub fn function(name: &str) -> Option<&'static FunctionInfo> {
    FUNCTIONS.iter().find(|f| f.name == name)
}

/// The spelling of an elementary function.
pub fn func_name(f: Func) -> &'static str {
    FUNCTIONS
        .iter()
        .find(|i| i.kind == FuncKind::Math(f))
        .map(|i| i.name)
        .expect("every Func has a FUNCTIONS row")
}

/// The names `gains` must set, each exactly once.
pub const GAIN_NAMES: &[&str] = &["kp", "kd", "ki"];

/// One `option NAME = VALUE;` the language knows.
#[derive(Clone, Copy, Debug)]
pub struct OptionInfo {
    /// The option's name.
    pub name: &'static str,
    /// Allowed values, the default first.
    pub values: &'static [&'static str],
    /// What the value may be besides `values`, checked by a later stage (`None`: nothing
    /// else). `option projection` takes any route name: the geometry layer's route table
    /// knows them, so adding a route changes nothing here.
    pub open: Option<&'static str>,
    /// What it decides, for help texts and the docs.
    pub description: &'static str,
}

/// Every option the language knows, with its values: the checker and the docs read it.
pub const OPTIONS: &[OptionInfo] = &[
    OptionInfo {
        name: "projection",
        values: &["auto"],
        open: Some("a projection route's name"),
        description: "how the geometry computes projections: its own choice (`auto`, the lowest estimated cost), or the projection route of that name (the geometry layer's route table: `nhpid check --help`, docs/model.md)",
    },
    OptionInfo {
        name: "compensate_potential",
        values: &["true", "false"],
        open: None,
        description: "whether the controller cancels the plant potential's force",
    },
    OptionInfo {
        name: "actuation",
        values: &["full", "partial"],
        open: None,
        description: "whether the `input` items must span D* (fully actuated on D), or may leave directions unreached (the law is then applied through a least-squares map, outside the paper's theorem)",
    },
    OptionInfo {
        name: "parameters",
        values: &["overridable", "fixed"],
        open: None,
        description: "whether generated code keeps the `param`s as fields that `with_*` and `--set` change, or compiles their spec values in as constants (firmware, benchmarks; gains stay overridable)",
    },
    OptionInfo {
        name: "reference",
        values: &["feasible", "infeasible_ok"],
        open: None,
        description: "whether a `reference` the constraints forbid (A(g_r) ζ_r ≠ 0 somewhere in the checked window) is an error or only a warning",
    },
];

/// The option named `name`, if the language has one.
pub fn option(name: &str) -> Option<&'static OptionInfo> {
    OPTIONS.iter().find(|o| o.name == name)
}

/// A `projection` option value: `auto`, or a route's name as written, kept with its span (the
/// geometry layer refuses an unknown name there).
pub fn projection_route(value: &str, span: Span) -> ProjectionRoute {
    match value {
        "auto" => ProjectionRoute::Auto,
        _ => ProjectionRoute::Named(Spanned {
            value: value.to_string(),
            span,
        }),
    }
}

/// Whether a name is reserved (cannot be a coordinate, velocity, parameter or `let`), and why.
pub fn reserved(name: &str) -> Option<&'static str> {
    if name == "system" || ITEM_KEYWORDS.contains(&name) {
        Some("a keyword")
    } else if function(name).is_some() || FactorKind::from_form(name).is_some() {
        Some("a function")
    } else if name == TIME {
        Some("the time of `reference` items")
    } else if GAIN_NAMES.contains(&name) {
        Some("a gain name")
    } else if factors::lookup(name).is_some() {
        Some("a factor kind")
    } else {
        None
    }
}
