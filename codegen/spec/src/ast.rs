//! The parser's output: surface syntax with spans, before any name resolution.
//!
//! Equality (`PartialEq`) compares spans too; use [`SpecFile::without_spans`] to compare two
//! trees modulo spans (what the printer round-trip promises).

use crate::span::Span;
use crate::system::Number;

/// A name as written, with where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Ident {
    /// The name as written.
    pub name: String,
    /// Where it is written.
    pub span: Span,
}

/// One `.nhpid` file: `system NAME { ITEM* }`.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecFile {
    /// `//` comment lines before `system`, without the `//` and one following space.
    pub comments: Vec<String>,
    /// The system's name (`system NAME`).
    pub name: Ident,
    /// The items, in file order (the checker's errors follow this order).
    pub items: Vec<Item>,
    /// From `system` to the closing brace.
    pub span: Span,
}

/// One item, `KEYWORD ... ;`.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// What the item says.
    pub kind: ItemKind,
    /// The leading keyword.
    pub keyword: Span,
    /// From the keyword to the `;`.
    pub span: Span,
}

/// The items of the language, one variant per keyword.
#[derive(Clone, Debug, PartialEq)]
pub enum ItemKind {
    /// `space x: R, Q: SO3(a, b, c);`
    Space(Vec<FactorDecl>),
    /// `param m = 1, J = -0.5;`
    Param(Vec<NumAssign>),
    /// `let NAME = EXPR;`
    Let(Ident, Expr),
    /// `metric diag(...);` or `metric [[...], ...];`
    Metric(MetricExpr),
    /// `kinetic EXPR;`
    Kinetic(Expr),
    /// `constraint EXPR;`
    Constraint(Expr),
    /// `input NAME = EXPR;`: an actuator's force covector, linear in the velocities like a
    /// constraint.
    Input(Ident, Expr),
    /// `morse EXPR;`
    Morse(Expr),
    /// `potential EXPR;`
    Potential(Expr),
    /// `gains kp = 1, kd = 2, ki = 0.5;`
    Gains(Vec<NumAssign>),
    /// `initial x = 1, Q = rotvec(0, 0, 1);`
    Initial(Vec<Assign>),
    /// `disturbance dx = 0.1;`
    Disturbance(Vec<NumAssign>),
    /// `reference x = cos(0.2*t), Q = rotvec(0, 0, 0.3*t);`: the reference configuration as
    /// functions of the time `t`.
    Reference(Vec<Assign>),
    /// `limit tau_r = 3, tau_l = 3;`: actuator limits `|u_NAME| ≤ EXPR` (constant expressions
    /// that may use parameters).
    Limit(Vec<Assign>),
    /// `option projection = kkt;`
    Option(Ident, Ident),
}

impl ItemKind {
    /// The item's keyword.
    pub fn keyword(&self) -> &'static str {
        match self {
            ItemKind::Space(_) => "space",
            ItemKind::Param(_) => "param",
            ItemKind::Let(..) => "let",
            ItemKind::Metric(_) => "metric",
            ItemKind::Kinetic(_) => "kinetic",
            ItemKind::Constraint(_) => "constraint",
            ItemKind::Input(..) => "input",
            ItemKind::Morse(_) => "morse",
            ItemKind::Potential(_) => "potential",
            ItemKind::Gains(_) => "gains",
            ItemKind::Initial(_) => "initial",
            ItemKind::Disturbance(_) => "disturbance",
            ItemKind::Reference(_) => "reference",
            ItemKind::Limit(_) => "limit",
            ItemKind::Option(..) => "option",
        }
    }
}

/// `NAME: KIND` or `NAME: KIND(v0, v1, ...)`. The kind is looked up among
/// [`crate::factors::KINDS`] by the checker, not the parser.
#[derive(Clone, Debug, PartialEq)]
pub struct FactorDecl {
    /// The factor's name (a coordinate or a group element).
    pub name: Ident,
    /// The kind keyword as written (`R`, `S1`, `SO3`, …).
    pub kind: Ident,
    /// Velocity names in parentheses (`None` when there are no parentheses).
    pub args: Option<Vec<Ident>>,
    /// The whole declaration.
    pub span: Span,
}

/// `NAME = NUMBER` with an optional leading minus.
#[derive(Clone, Debug, PartialEq)]
pub struct NumAssign {
    /// The name assigned.
    pub name: Ident,
    /// The number, exact, with its sign.
    pub value: Number,
    /// Where the number (with its minus) is written, for range errors.
    pub value_span: Span,
    /// The whole `NAME = NUMBER`.
    pub span: Span,
}

/// `NAME = EXPR`.
#[derive(Clone, Debug, PartialEq)]
pub struct Assign {
    /// The name assigned.
    pub name: Ident,
    /// The value as written, resolved by the checker.
    pub value: Expr,
    /// The whole `NAME = EXPR`.
    pub span: Span,
}

/// The metric as written.
#[derive(Clone, Debug, PartialEq)]
pub enum MetricExpr {
    /// `diag(e0, e1, ...)`
    Diag(Vec<Expr>, Span),
    /// `[[e, e], [e, e]]`, row-major; each row with its span.
    Matrix(Vec<(Vec<Expr>, Span)>, Span),
}

impl MetricExpr {
    /// The whole metric as written.
    pub fn span(&self) -> Span {
        match self {
            MetricExpr::Diag(_, s) | MetricExpr::Matrix(_, s) => *s,
        }
    }
}

/// An expression as written, before names are resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What it is.
    pub kind: ExprKind,
    /// Where it is written.
    pub span: Span,
}

/// The shapes of an expression as written.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A non-negative literal (a minus sign is [`ExprKind::Neg`]).
    Num(Number),
    /// A name: coordinate, velocity, parameter, `let` or (in `reference`) the time.
    Name(Ident),
    /// `Q[i, j]`; the indices as written, with their spans.
    Index {
        /// The matrix factor's name.
        base: Ident,
        /// The row.
        i: (u32, Span),
        /// The column.
        j: (u32, Span),
    },
    /// `-e`.
    Neg(Box<Expr>),
    /// `a OP b`.
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `f(args)`: `sin`, `dot`, `rotvec`, ... (checked against [`crate::vocab::FUNCTIONS`]).
    Call(Ident, Vec<Expr>),
}

pub use crate::system::BinOp;

impl Expr {
    /// An expression of `kind` at `span`.
    pub fn new(kind: ExprKind, span: Span) -> Self {
        Expr { kind, span }
    }

    /// Calls `f` on this node and every sub-expression, parents first.
    pub fn walk<'a>(&'a self, f: &mut impl FnMut(&'a Expr)) {
        f(self);
        match &self.kind {
            ExprKind::Num(_) | ExprKind::Name(_) | ExprKind::Index { .. } => {}
            ExprKind::Neg(e) => e.walk(f),
            ExprKind::Binary(_, a, b) => {
                a.walk(f);
                b.walk(f);
            }
            ExprKind::Call(_, args) => args.iter().for_each(|a| a.walk(f)),
        }
    }
}

// ---- erasing spans, for comparisons modulo spans ----

fn zi(i: &Ident) -> Ident {
    Ident {
        name: i.name.clone(),
        span: Span::default(),
    }
}

impl Expr {
    /// A copy with every span set to the default.
    pub fn without_spans(&self) -> Expr {
        let z = Span::default();
        let kind = match &self.kind {
            ExprKind::Num(n) => ExprKind::Num(*n),
            ExprKind::Name(i) => ExprKind::Name(zi(i)),
            ExprKind::Index { base, i, j } => ExprKind::Index {
                base: zi(base),
                i: (i.0, z),
                j: (j.0, z),
            },
            ExprKind::Neg(e) => ExprKind::Neg(Box::new(e.without_spans())),
            ExprKind::Binary(op, a, b) => ExprKind::Binary(
                *op,
                Box::new(a.without_spans()),
                Box::new(b.without_spans()),
            ),
            ExprKind::Call(f, args) => {
                ExprKind::Call(zi(f), args.iter().map(Expr::without_spans).collect())
            }
        };
        Expr { kind, span: z }
    }
}

impl SpecFile {
    /// A copy with every span set to the default.
    pub fn without_spans(&self) -> SpecFile {
        let z = Span::default();
        let na = |a: &NumAssign| NumAssign {
            name: zi(&a.name),
            value: a.value,
            value_span: z,
            span: z,
        };
        let items = self
            .items
            .iter()
            .map(|it| {
                let kind = match &it.kind {
                    ItemKind::Space(fs) => ItemKind::Space(
                        fs.iter()
                            .map(|f| FactorDecl {
                                name: zi(&f.name),
                                kind: zi(&f.kind),
                                args: f.args.as_ref().map(|a| a.iter().map(zi).collect()),
                                span: z,
                            })
                            .collect(),
                    ),
                    ItemKind::Param(v) => ItemKind::Param(v.iter().map(na).collect()),
                    ItemKind::Let(n, e) => ItemKind::Let(zi(n), e.without_spans()),
                    ItemKind::Metric(MetricExpr::Diag(es, _)) => ItemKind::Metric(
                        MetricExpr::Diag(es.iter().map(Expr::without_spans).collect(), z),
                    ),
                    ItemKind::Metric(MetricExpr::Matrix(rows, _)) => {
                        ItemKind::Metric(MetricExpr::Matrix(
                            rows.iter()
                                .map(|(r, _)| (r.iter().map(Expr::without_spans).collect(), z))
                                .collect(),
                            z,
                        ))
                    }
                    ItemKind::Kinetic(e) => ItemKind::Kinetic(e.without_spans()),
                    ItemKind::Constraint(e) => ItemKind::Constraint(e.without_spans()),
                    ItemKind::Input(n, e) => ItemKind::Input(zi(n), e.without_spans()),
                    ItemKind::Morse(e) => ItemKind::Morse(e.without_spans()),
                    ItemKind::Potential(e) => ItemKind::Potential(e.without_spans()),
                    ItemKind::Gains(v) => ItemKind::Gains(v.iter().map(na).collect()),
                    ItemKind::Initial(v) => ItemKind::Initial(
                        v.iter()
                            .map(|a| Assign {
                                name: zi(&a.name),
                                value: a.value.without_spans(),
                                span: z,
                            })
                            .collect(),
                    ),
                    ItemKind::Reference(v) => ItemKind::Reference(
                        v.iter()
                            .map(|a| Assign {
                                name: zi(&a.name),
                                value: a.value.without_spans(),
                                span: z,
                            })
                            .collect(),
                    ),
                    ItemKind::Limit(v) => ItemKind::Limit(
                        v.iter()
                            .map(|a| Assign {
                                name: zi(&a.name),
                                value: a.value.without_spans(),
                                span: z,
                            })
                            .collect(),
                    ),
                    ItemKind::Disturbance(v) => ItemKind::Disturbance(v.iter().map(na).collect()),
                    ItemKind::Option(a, b) => ItemKind::Option(zi(a), zi(b)),
                };
                Item {
                    kind,
                    keyword: z,
                    span: z,
                }
            })
            .collect();
        SpecFile {
            comments: self.comments.clone(),
            name: zi(&self.name),
            items,
            span: z,
        }
    }
}
