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
    /// `e` in the symbolic core. Each `let` body is lowered once per call (a chain of `let`s
    /// is a DAG: lowering it as the tree it stands for would take exponential time).
    pub fn lower(&self, ctx: &mut Ctx, e: &Expr) -> Result<Id, ModelError> {
        self.lower_in(ctx, e, &mut nhpid_sym::HashMap::default())
    }

    fn lower_in(
        &self,
        ctx: &mut Ctx,
        e: &Expr,
        lets: &mut nhpid_sym::HashMap<usize, Id>,
    ) -> Result<Id, ModelError> {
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
            Expr::Let(k, body) => {
                if let Some(&id) = lets.get(k) {
                    return Ok(id);
                }
                let id = self.lower_in(ctx, body, lets)?;
                lets.insert(*k, id);
                return Ok(id);
            }
            Expr::Neg(a) => {
                let a = self.lower_in(ctx, a, lets)?;
                ctx.neg(a)
            }
            Expr::Binary(BinOp::Mul, a, b) => {
                // A product with an exact zero factor is zero even when the other factor's
                // exact value overflows (`0*1e38^5`): the overflow is no error of the product.
                match (self.lower_in(ctx, a, lets), self.lower_in(ctx, b, lets)) {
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
                let a = self.lower_in(ctx, a, lets)?;
                let b = self.lower_in(ctx, b, lets)?;
                self.binary(ctx, *op, a, b)?
            }
            Expr::Call(f, a) => {
                let a = self.lower_in(ctx, a, lets)?;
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
                let a = self.lower_in(ctx, a, lets)?;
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
