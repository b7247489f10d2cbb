//! Node vocabulary: handles, symbol kinds, functions and the read-only node view.

use crate::Rational;

/// A handle to a node in a [`Ctx`](crate::Ctx). Structurally equal expressions built in the
/// same `Ctx` have the same `Id` (hash-consing), so `==` on ids is structural equality.
///
/// Id numbers reflect insertion history and are never used for ordering or naming.
#[derive(Copy, Clone, PartialEq, Eq, Hash, Debug)]
pub struct Id(pub(crate) u32);

impl Id {
    /// The arena index (for side tables indexed by node; not stable across contexts).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What a symbol stands for. Only [`SymbolKind::Angle`] changes algebra: `sin θ` and `cos θ`
/// of an angle are the atoms of the trigonometric normal form.
#[derive(Copy, Clone, PartialEq, Eq, Hash, Debug, PartialOrd, Ord)]
pub enum SymbolKind {
    /// A position-like coordinate in ℝ.
    Coordinate,
    /// An S¹ coordinate.
    Angle,
    /// An entry `Q[i,j]` of a rotation matrix.
    RotationEntry,
    /// A velocity (or other fibre) coordinate.
    Velocity,
    /// A constant physical parameter (mass, length, gain).
    Parameter,
    /// Anything else (generated intermediates).
    Auxiliary,
}

/// The elementary functions.
#[derive(Copy, Clone, PartialEq, Eq, Hash, Debug, PartialOrd, Ord)]
pub enum Func {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Natural exponential.
    Exp,
    /// Natural logarithm.
    Ln,
    /// Arctangent, in `(−π/2, π/2)` (smooth everywhere: `atan' = 1/(1 + x²)`).
    Atan,
    /// Square root. [`Ctx::func`](crate::Ctx::func) stores it as `x^(1/2)`, so it never
    /// appears in a [`Node`].
    Sqrt,
    /// The Stumpff function `c_k(s) = Σ_j (−s)^j/(2j + k)!` of order `k ≤`
    /// [`STUMPFF_MAX_ORDER`](crate::STUMPFF_MAX_ORDER) ([`stumpff`](crate::stumpff)): entire in
    /// `s`, so `exp(hat w)` of a rotation vector is `c_0 I + c_1 W + c_2 w wᵀ` at `s = w·w`
    /// with no square root and no `0/0` at `w = 0`.
    Stumpff(u8),
}

impl Func {
    /// The lower-case name used by `display` and by emitters (`sin`, `cos`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Sqrt => "sqrt",
            Func::Stumpff(_) => "stumpff",
            Func::Atan => "atan",
        }
    }

    /// A byte identifying the function in content hashes: the declaration index (the hashes of
    /// the first six, and so every temp name they give, are what they were before `Stumpff`).
    /// `Stumpff(k)` hashes this tag and then `k`.
    pub(crate) fn tag(self) -> u8 {
        match self {
            Func::Sin => 0,
            Func::Cos => 1,
            Func::Tan => 2,
            Func::Exp => 3,
            Func::Ln => 4,
            Func::Sqrt => 5,
            Func::Stumpff(_) => 6,
            Func::Atan => 7,
        }
    }

    /// Numeric application.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Sqrt => x.sqrt(),
            Func::Stumpff(k) => crate::stumpff(u32::from(k), x),
            Func::Atan => x.atan(),
        }
    }
}

/// Read-only view of a node, for emitters and tapes.
///
/// Invariants (established by the constructors on [`Ctx`](crate::Ctx)):
/// `Add` has at least two terms, `Mul` at least two factors; both are flattened (no `Add`
/// inside `Add`, no `Mul` inside `Mul`), sorted canonically, with at most one `Num`, which comes
/// first and is not the identity (0 for sums, 1 for products). A `Mul`'s non-numeric factors
/// have distinct bases. `Pow` exponents are neither 0 nor 1, and a numeric base never has an
/// integer exponent (it would have been folded).
#[derive(Copy, Clone, PartialEq, Debug)]
pub enum Node<'a> {
    /// An exact constant.
    Num(Rational),
    /// A symbol.
    Sym {
        /// Its name (unique in the context).
        name: &'a str,
        /// Its kind.
        kind: SymbolKind,
    },
    /// An n-ary sum.
    Add(&'a [Id]),
    /// An n-ary product.
    Mul(&'a [Id]),
    /// `base^exponent`.
    Pow(Id, Rational),
    /// A function application.
    Func(Func, Id),
}

/// Owned node storage, the hash-consing key.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub(crate) enum NodeData {
    Num(Rational),
    Sym(Box<str>, SymbolKind),
    Add(Box<[Id]>),
    Mul(Box<[Id]>),
    Pow(Id, Rational),
    Func(Func, Id),
}

impl NodeData {
    pub(crate) fn view(&self) -> Node<'_> {
        match self {
            NodeData::Num(r) => Node::Num(*r),
            NodeData::Sym(n, k) => Node::Sym { name: n, kind: *k },
            NodeData::Add(t) => Node::Add(t),
            NodeData::Mul(f) => Node::Mul(f),
            NodeData::Pow(b, e) => Node::Pow(*b, *e),
            NodeData::Func(f, a) => Node::Func(*f, *a),
        }
    }
}
