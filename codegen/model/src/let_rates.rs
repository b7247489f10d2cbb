//! The time derivatives of the spec's `let`s, kept as named quantities.
//!
//! `let p1x = p0x - d*cos(th1);` makes `dot(p1x) = dot(p0x) + d*sin(th1)*dth1`: a chain of
//! rates, each `O(1)` in the previous one. Lowered with the `let`s inlined (as the matrices
//! `G`, `A` are), the canonical sums flatten the chain and `dot(p_i)` is a sum of `i + 1` terms;
//! kept as symbols `W_k`, the kinetic energy is `T = T₀(q, v, W)` with `O(1)` terms per body and
//! every rate a short linear form in `v` and earlier rates. The recursive route
//! ([`crate::recursion`]) applies `G`, `A` and their derivatives through these chains, in time
//! linear in their length.
//!
//! Only the velocity level is structured: positions inside coefficients stay inlined (the
//! N-trailer's coefficients are `d·sin θ_i`, `d·cos θ_i`, whatever the chain's length).

use crate::error::ModelError;
use crate::frame::Frame;
use crate::lower::Lowerer;
use crate::symbols::StateSymbols;
use nhpid_spec::{BinOp, Expr, Metric, Spanned, System};
use nhpid_sym::{Ctx, HashMap, Id, SymbolKind};

/// A linear form `Σ_b c_b y_b` over the stacked velocities `y = (v, W)` (index `b < n` is the
/// frame velocity `v_b`, `n + l` the rate `W_l`), coefficients free of velocities.
pub type Linear = Vec<(usize, Id)>;

/// One `let`'s rate `W_l = dot(L_l)`.
#[derive(Clone, Debug)]
pub struct Rate {
    /// The `let`'s name (names the emitted quantities).
    pub name: String,
    /// The symbol `W_l` in [`LetRates::kinetic`] and [`LetRates::constraints`].
    pub sym: Id,
    /// `W_l` as a linear form in `v` and earlier rates only.
    pub form: Linear,
}

/// The kinetic energy and the constraints of a system over the rates of its `let`s.
#[derive(Clone, Debug)]
pub struct LetRates {
    /// Number of frame velocities `n`.
    pub n: usize,
    /// The coordinate symbol of each frame index (the frame is the coordinate frame).
    pub coords: Vec<Id>,
    /// The frame velocities' names.
    pub names: Vec<String>,
    /// In definition order: each rate reads only earlier ones.
    pub rates: Vec<Rate>,
    /// The Hessian of `T₀` in `y`, row by row (`hessian[a]`: the nonzero `∂²T₀/∂y_a∂y_b`), so
    /// `∂T₀/∂y_a = Σ_b H_ab y_b` (`T₀` is quadratic in `y`; its linear part does not enter `G`).
    pub hessian: Vec<Linear>,
    /// Each constraint one-form as a linear form in `y`.
    pub constraints: Vec<Linear>,
}

impl LetRates {
    /// The rates of `sys`'s `let`s, when they structure its kinetic energy: a `kinetic` metric on
    /// scalar factors (`R`, `S1`: the frame is the coordinate frame) whose energy or constraints
    /// take the rate of at least one `let`. `None` otherwise, or when the energy is not
    /// quadratic over the rates (it then has no such structure to use).
    pub fn try_new(
        ctx: &mut Ctx,
        sys: &System,
        syms: &StateSymbols,
        frame: &Frame,
    ) -> Result<Option<LetRates>, ModelError> {
        Self::counted(ctx, sys, syms, frame).map(|(rates, _)| rates)
    }

    /// [`Self::try_new`], and the number of expression nodes its lowering visited.
    fn counted(
        ctx: &mut Ctx,
        sys: &System,
        syms: &StateSymbols,
        frame: &Frame,
    ) -> Result<(Option<LetRates>, usize), ModelError> {
        let Metric::Kinetic(t) = &sys.metric else {
            return Ok((None, 0));
        };
        if sys.factors.iter().any(|f| f.kind.frame_dim() != 1) {
            return Ok((None, 0));
        }
        let mut b = RateBuilder {
            lets: &sys.lets,
            syms,
            frame,
            rates: Vec::new(),
            by_let: HashMap::default(),
            structured_lets: HashMap::default(),
            dot_in_let: HashMap::default(),
            visits: 0,
        };
        let kinetic = b.lower(ctx, t)?;
        let constraints: Vec<Id> = sys
            .constraints
            .iter()
            .map(|c| b.lower(ctx, c))
            .collect::<Result<_, _>>()?;
        if b.rates.is_empty() {
            return Ok((None, b.visits));
        }
        let n = syms.velocity.len();
        let y: Vec<Id> = syms
            .velocity
            .iter()
            .copied()
            .chain(b.rates.iter().map(|r| r.0))
            .collect();
        let index: HashMap<Id, usize> = y.iter().enumerate().map(|(i, &s)| (s, i)).collect();
        let linear = |ctx: &mut Ctx, e: Id| -> Option<Linear> {
            let mut form = Vec::new();
            for s in ctx.symbols_in(e) {
                if let Some(&b) = index.get(&s) {
                    let c = ctx.diff(e, s);
                    if ctx.symbols_in(c).iter().any(|x| index.contains_key(x)) {
                        return None;
                    }
                    form.push((b, c));
                }
            }
            form.sort_by_key(|&(b, _)| b);
            Some(form)
        };
        let mut rates = Vec::with_capacity(b.rates.len());
        for (sym, def, name) in &b.rates {
            let Some(form) = linear(ctx, *def) else {
                return Ok((None, b.visits));
            };
            rates.push(Rate {
                name: name.clone(),
                sym: *sym,
                form,
            });
        }
        let mut hessian = Vec::with_capacity(y.len());
        for &ya in &y {
            let ga = ctx.diff(kinetic, ya);
            let Some(row) = linear(ctx, ga) else {
                return Ok((None, b.visits));
            };
            hessian.push(row);
        }
        let mut forms = Vec::with_capacity(constraints.len());
        for &c in &constraints {
            let Some(form) = linear(ctx, c) else {
                return Ok((None, b.visits));
            };
            forms.push(form);
        }
        let visits = b.visits;
        Ok((
            Some(LetRates {
                n,
                coords: syms.factors.iter().map(|f| f.scalar()).collect(),
                names: sys.frame_names().into_iter().map(str::to_string).collect(),
                rates,
                hessian,
                constraints: forms,
            }),
            visits,
        ))
    }

    /// The frame velocities `rate` reads, directly or through earlier rates (`deps[l][b]`).
    pub fn dependencies(&self) -> Vec<Vec<bool>> {
        let mut deps: Vec<Vec<bool>> = Vec::with_capacity(self.rates.len());
        for r in &self.rates {
            let mut d = vec![false; self.n];
            for &(b, _) in &r.form {
                if b < self.n {
                    d[b] = true;
                } else {
                    for (x, &y) in d.iter_mut().zip(&deps[b - self.n]) {
                        *x |= y;
                    }
                }
            }
            deps.push(d);
        }
        deps
    }
}

/// Lowers the kinetic energy and the constraints with each `dot(let)` as a rate symbol.
struct RateBuilder<'a> {
    lets: &'a [nhpid_spec::Let],
    syms: &'a StateSymbols,
    frame: &'a Frame,
    /// `(W_l, its definition over v and earlier rates, the let's name)`.
    rates: Vec<(Id, Id, String)>,
    /// The rate symbol of each `let` index met so far.
    by_let: HashMap<usize, Id>,
    /// Each `let` body lowered by [`Self::structured`] so far: a `let` used twice is lowered
    /// once (a chain of shared `let`s would otherwise be walked as the exponential tree it
    /// stands for).
    structured_lets: HashMap<usize, Id>,
    /// Whether each `let` body looked into holds a `dot(...)` ([`Self::has_dot`]).
    dot_in_let: HashMap<usize, bool>,
    /// Expression nodes [`Self::structured`] visited (linear in the `let` DAG; a test reads it).
    visits: usize,
}

impl RateBuilder<'_> {
    fn lower(&mut self, ctx: &mut Ctx, e: &Spanned<Expr>) -> Result<Id, ModelError> {
        let low = Lowerer {
            syms: self.syms,
            frame: self.frame,
            what: "the kinetic energy or a constraint",
            span: e.span,
        };
        self.structured(ctx, &low, &e.value)
    }

    /// `e` with every `dot(...)` lowered by [`Self::dotted`], each `let` body once.
    fn structured(&mut self, ctx: &mut Ctx, low: &Lowerer, e: &Expr) -> Result<Id, ModelError> {
        self.visits += 1;
        if !self.has_dot(e) {
            return low.lower(ctx, e);
        }
        Ok(match e {
            Expr::Dot(a) => self.dotted(ctx, low, a)?,
            Expr::Let(k, body) => match self.structured_lets.get(k) {
                Some(&x) => x,
                None => {
                    let x = self.structured(ctx, low, body)?;
                    self.structured_lets.insert(*k, x);
                    x
                }
            },
            Expr::Neg(a) => {
                let a = self.structured(ctx, low, a)?;
                ctx.neg(a)
            }
            Expr::Binary(op, a, b) => {
                let a = self.structured(ctx, low, a)?;
                let b = self.structured(ctx, low, b)?;
                low.binary(ctx, *op, a, b)?
            }
            // velocities inside a function are rejected by the checker for these items
            _ => low.lower(ctx, e)?,
        })
    }

    /// Whether `e` holds a `dot(...)`, each `let` body looked into once.
    fn has_dot(&mut self, e: &Expr) -> bool {
        match e {
            Expr::Dot(_) => true,
            Expr::Let(k, body) => match self.dot_in_let.get(k) {
                Some(&d) => d,
                None => {
                    let d = self.has_dot(body);
                    self.dot_in_let.insert(*k, d);
                    d
                }
            },
            Expr::Neg(a) | Expr::Call(_, a) => self.has_dot(a),
            Expr::Binary(_, a, b) => self.has_dot(a) || self.has_dot(b),
            _ => false,
        }
    }

    /// `dot(e)` (no velocities in `e`): a `let` is its rate symbol; sums and products follow
    /// the rules of differentiation over their operands; anything else is differentiated
    /// along the frame with its `let`s inlined (correct, merely unstructured).
    fn dotted(&mut self, ctx: &mut Ctx, low: &Lowerer, e: &Expr) -> Result<Id, ModelError> {
        if !has_let(e) {
            let x = low.lower(ctx, e)?;
            return Ok(self.frame.along(ctx, x, &self.syms.velocity));
        }
        Ok(match e {
            Expr::Let(k, body) => match self.by_let.get(k) {
                Some(&w) => w,
                None => {
                    let def = self.dotted(ctx, low, body)?;
                    let name = self.lets[*k].name.clone();
                    let w = ctx.symbol(&format!("rate:{name}"), SymbolKind::Auxiliary);
                    self.rates.push((w, def, name));
                    self.by_let.insert(*k, w);
                    w
                }
            },
            Expr::Neg(a) => {
                let a = self.dotted(ctx, low, a)?;
                ctx.neg(a)
            }
            Expr::Binary(op @ (BinOp::Add | BinOp::Sub), a, b) => {
                let a = self.dotted(ctx, low, a)?;
                let b = self.dotted(ctx, low, b)?;
                if *op == BinOp::Add {
                    ctx.add2(a, b)
                } else {
                    ctx.sub(a, b)
                }
            }
            Expr::Binary(BinOp::Mul, a, b) => {
                let (da, db) = (self.dotted(ctx, low, a)?, self.dotted(ctx, low, b)?);
                let (a, b) = (low.lower(ctx, a)?, low.lower(ctx, b)?);
                let t1 = ctx.mul2(da, b);
                let t2 = ctx.mul2(a, db);
                ctx.add2(t1, t2)
            }
            _ => {
                let x = low.lower(ctx, e)?;
                self.frame.along(ctx, x, &self.syms.velocity)
            }
        })
    }
}

fn has_let(e: &Expr) -> bool {
    any(e, &|x| matches!(x, Expr::Let(..)))
}

fn any(e: &Expr, f: &impl Fn(&Expr) -> bool) -> bool {
    e.any_node(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A kinetic energy over a chain of `n` shared `let`s whose bodies hold `dot(...)`:
    /// `w_i = (w_{i-1} + w_{i-2}) / 2` uses each earlier `let` twice, so its tree has `~2^n`
    /// nodes while the DAG has `~n`.
    fn chain(n: usize) -> String {
        let mut lets = String::from("    let w0 = dot(x);\n    let w1 = dot(y);\n");
        for i in 2..n {
            lets.push_str(&format!(
                "    let w{i} = (w{} + w{}) * 0.5;\n",
                i - 1,
                i - 2
            ));
        }
        format!(
            "system Chain {{\n    space x: R, y: R, theta: S1;\n    param m = 1;\n{lets}    kinetic 0.5 * m * (dx^2 + dy^2) + 0.5 * dtheta^2 + 0.001 * w{}^2;\n    constraint sin(theta) * dx - cos(theta) * dy;\n    morse 0.5 * (x^2 + y^2) + (1 - cos(theta));\n    gains kp = 20, kd = 2, ki = 0.5;\n    initial x = 1, y = -0.1, theta = 0.6;\n}}\n",
            n - 1
        )
    }

    fn visits(n: usize) -> usize {
        let src = chain(n);
        let sys = nhpid_spec::load(&src)
            .unwrap_or_else(|d| panic!("{}", nhpid_spec::render(&d, "chain.nhpid", &src)))
            .system;
        let mut ctx = Ctx::new();
        let syms = StateSymbols::new(&mut ctx, &sys);
        let frame = Frame::new(&mut ctx, &syms);
        let (_, visits) = LetRates::counted(&mut ctx, &sys, &syms, &frame).unwrap();
        visits
    }

    /// Before the memo, the lowering walked the tree: `2^40` visits for 40 `let`s (it never
    /// finished). Each `let` body is now lowered once, so the visits grow linearly.
    #[test]
    fn shared_lets_with_rates_are_lowered_once_each() {
        let (short, long) = (visits(20), visits(40));
        assert!(long < 20 * 40, "{long} visits for 40 lets");
        assert!(
            long <= 2 * short + 20,
            "{short} visits for 20 lets, {long} for 40"
        );
    }
}
