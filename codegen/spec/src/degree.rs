//! Degree analysis of an expression in the frame velocities.

use crate::system::{BinOp, Expr};

/// How an expression depends on the frame velocities.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Deg {
    /// The literal zero: homogeneous of every degree.
    Zero,
    /// A polynomial in the velocities whose terms have degrees `min..=max`
    /// (`Poly(0, 0)`: no velocity at all).
    Poly(u32, u32),
    /// Not a polynomial in the velocities, and why.
    NonPoly(&'static str),
}

impl Deg {
    pub fn has_velocity(self) -> bool {
        !matches!(self, Deg::Zero | Deg::Poly(0, 0))
    }
}

/// The velocity degree of `e`. `dot(e)` is linear (its argument has no velocities, checked).
/// Cancellation is not detected: `dx - dx` has degree 1.
pub fn degree(e: &Expr) -> Deg {
    degree_in(e, &mut std::collections::HashMap::new())
}

/// [`degree`] with each `let` analysed once (a chain of `let`s is a DAG).
fn degree_in(e: &Expr, lets: &mut std::collections::HashMap<usize, Deg>) -> Deg {
    match e {
        Expr::Num(n) if n.is_zero() => Deg::Zero,
        Expr::Num(_) | Expr::Coord(_) | Expr::Entry { .. } | Expr::Param(_) | Expr::Time => {
            Deg::Poly(0, 0)
        }
        Expr::Vel(_) | Expr::Dot(_) => Deg::Poly(1, 1),
        Expr::Let(k, a) => match lets.get(k) {
            Some(&d) => d,
            None => {
                let d = degree_in(a, lets);
                lets.insert(*k, d);
                d
            }
        },
        Expr::Neg(a) => degree_in(a, lets),
        Expr::Call(_, a) => match degree_in(a, lets) {
            d if d.has_velocity() => Deg::NonPoly("a velocity inside a function"),
            _ => Deg::Poly(0, 0),
        },
        Expr::Binary(op, a, b) => {
            let (da, db) = (degree_in(a, lets), degree_in(b, lets));
            match op {
                BinOp::Add | BinOp::Sub => match (da, db) {
                    (Deg::NonPoly(w), _) | (_, Deg::NonPoly(w)) => Deg::NonPoly(w),
                    (Deg::Zero, d) | (d, Deg::Zero) => d,
                    (Deg::Poly(a0, a1), Deg::Poly(b0, b1)) => Deg::Poly(a0.min(b0), a1.max(b1)),
                },
                BinOp::Mul => match (da, db) {
                    (Deg::NonPoly(w), _) | (_, Deg::NonPoly(w)) => Deg::NonPoly(w),
                    (Deg::Zero, _) | (_, Deg::Zero) => Deg::Zero,
                    (Deg::Poly(a0, a1), Deg::Poly(b0, b1)) => Deg::Poly(a0 + b0, a1 + b1),
                },
                BinOp::Div if db.has_velocity() => Deg::NonPoly("a velocity in a denominator"),
                BinOp::Div => da,
                BinOp::Pow if db.has_velocity() => Deg::NonPoly("a velocity in an exponent"),
                BinOp::Pow => match (da, b.without_lets()) {
                    (Deg::NonPoly(w), _) => Deg::NonPoly(w),
                    (d, _) if !d.has_velocity() => Deg::Poly(0, 0),
                    (Deg::Poly(a0, a1), Expr::Num(k))
                        if k.den == 1 && (0..=64).contains(&k.num) =>
                    {
                        let k = k.num as u32;
                        Deg::Poly(a0 * k, a1 * k)
                    }
                    _ => Deg::NonPoly("a velocity raised to a power that is not a whole number"),
                },
            }
        }
    }
}
