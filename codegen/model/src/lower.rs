//! Lowering checked spec expressions into the symbolic core.

use crate::error::ModelError;
use crate::frame::Frame;
use crate::symbols::StateSymbols;
use nhpid_spec::{BinOp, Expr, Func, Span};
use nhpid_sym::{Ctx, Func as SymFunc, Id, Rational};

/// Lowers [`Expr`]s with the model's symbols; `what`/`span` locate errors.
pub struct Lowerer<'a> {
    pub syms: &'a StateSymbols,
    pub frame: &'a Frame,
    pub what: &'a str,
    pub span: Span,
}

impl Lowerer<'_> {
    pub fn lower(&self, ctx: &mut Ctx, e: &Expr) -> Result<Id, ModelError> {
        Ok(match e {
            Expr::Num(n) => {
                let r = Rational::new(n.num, n.den).map_err(|err| self.sym_err(err))?;
                ctx.num(r)
            }
            // The checker binds `Coord` to scalar factors and `Entry` to matrix factors only.
            Expr::Coord(f) => self.syms.factors[*f].scalar(),
            Expr::Entry { factor, i, j } => {
                self.syms.factors[*factor].entry(ctx, *i as usize, *j as usize)
            }
            Expr::Vel(a) => self.syms.velocity[*a],
            Expr::Param(p) => self.syms.params[*p],
            Expr::Time => self.syms.time[0],
            Expr::Let(_, body) => return self.lower(ctx, body),
            Expr::Neg(a) => {
                let a = self.lower(ctx, a)?;
                ctx.neg(a)
            }
            Expr::Binary(BinOp::Mul, a, b) => {
                // A product with an exact zero factor is zero even when the other factor's
                // exact value overflows (`0*1e38^5`): the overflow is no error of the product.
                match (self.lower(ctx, a), self.lower(ctx, b)) {
                    (Ok(a), Ok(b)) => ctx.mul2(a, b),
                    (Ok(z), Err(ModelError::Symbolic { .. }))
                    | (Err(ModelError::Symbolic { .. }), Ok(z))
                        if ctx.as_rational(z).is_some_and(|r| r.is_zero()) =>
                    {
                        z
                    }
                    (Err(e), _) | (_, Err(e)) => return Err(e),
                }
            }
            Expr::Binary(op, a, b) => {
                let a = self.lower(ctx, a)?;
                let b = self.lower(ctx, b)?;
                self.binary(ctx, *op, a, b)?
            }
            Expr::Call(f, a) => {
                let a = self.lower(ctx, a)?;
                let f = match f {
                    Func::Sin => SymFunc::Sin,
                    Func::Cos => SymFunc::Cos,
                    Func::Tan => SymFunc::Tan,
                    Func::Atan => SymFunc::Atan,
                    Func::Exp => SymFunc::Exp,
                    Func::Ln => SymFunc::Ln,
                    Func::Sqrt => SymFunc::Sqrt,
                };
                ctx.func(f, a)
            }
            Expr::Dot(a) => {
                let a = self.lower(ctx, a)?;
                self.frame.along(ctx, a, &self.syms.velocity)
            }
        })
        .and_then(|id| match ctx.take_error() {
            Some(err) => Err(self.sym_err(err)),
            None => Ok(id),
        })
    }

    /// `a op b` of lowered operands.
    pub fn binary(&self, ctx: &mut Ctx, op: BinOp, a: Id, b: Id) -> Result<Id, ModelError> {
        Ok(match op {
            BinOp::Add => ctx.add2(a, b),
            BinOp::Sub => ctx.sub(a, b),
            BinOp::Mul => ctx.mul2(a, b),
            BinOp::Div => ctx.div(a, b),
            BinOp::Pow => ctx
                .pow_expr(a, b)
                .map_err(|_| ModelError::NonConstantExponent {
                    what: self.what.to_string(),
                    span: self.span,
                })?,
        })
    }

    fn sym_err(&self, err: nhpid_sym::SymError) -> ModelError {
        ModelError::Symbolic {
            what: self.what.to_string(),
            message: err.to_string(),
            span: self.span,
        }
    }
}
