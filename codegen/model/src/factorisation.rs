//! Factorisations in a plan (numeric LU, straight-line `LDLᵀ`, a small inverse, a diagonal),
//! the model-wide shared factorisation of a route's reduced system, and the KKT matrix.

use crate::ldl::{ADJUGATE_MAX, Ldl, STRAIGHT_LINE_MAX, SmallInverse};
use crate::matrix::Mat;
use crate::plan::{Block, BlockKind, FactorId, InputGroup, Output, Plan};
use crate::plan_builder::PlanBuilder;
use crate::route::ClosedForms;
use nhpid_sym::{Ctx, Id};

/// A factorisation in a plan: numeric (a [`Step::Factor`], pivoted LU at run time) or written
/// out straight-line ([`Ldl`]).
#[derive(Clone, Debug)]
pub enum Factorisation {
    Numeric(FactorId),
    Straight(Ldl),
    Inverse(SmallInverse),
    /// A diagonal matrix of parameters: `M⁻¹ b` is `b_i / m_i`, distributed over the terms of
    /// `b_i` so the canonical forms cancel `m⁻¹·m` (as a hand derivation does); no plan step.
    Diagonal(Vec<Id>),
}

impl Factorisation {
    /// Factorise the symmetric matrix `entries`: straight-line when `definite` (every leading
    /// principal minor is nonzero: `G` positive definite, see [`crate::ldl`]) and at most
    /// `straight_max` square, otherwise a numeric pivoted LU.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        what: &'static str,
        dim: usize,
        entries: &[Id],
        definite: bool,
        straight_max: usize,
    ) -> Factorisation {
        if definite && dim <= straight_max {
            pb.straight_solves += 1;
        }
        if definite
            && dim <= ADJUGATE_MAX
            && let Some(inv) = SmallInverse::new(ctx, pb, label, dim, entries)
        {
            Factorisation::Inverse(inv)
        } else if definite && dim <= straight_max {
            Factorisation::Straight(Ldl::new(ctx, pb, label, dim, entries))
        } else {
            Factorisation::Numeric(pb.factor(ctx, label, what, dim, entries))
        }
    }

    /// `M⁻¹ rhs`, as auxiliaries of the plan.
    pub fn solve(&self, ctx: &mut Ctx, pb: &mut PlanBuilder, label: &str, rhs: &[Id]) -> Vec<Id> {
        match self {
            Factorisation::Numeric(f) => pb.solve(ctx, *f, label, rhs),
            Factorisation::Straight(ldl) => ldl.solve(ctx, pb, label, rhs),
            Factorisation::Inverse(inv) => inv.solve(ctx, pb, label, rhs),
            Factorisation::Diagonal(d) => d
                .iter()
                .zip(rhs)
                .map(|(&di, &bi)| {
                    let one = ctx.one();
                    let inv = ctx.div(one, di);
                    distribute(ctx, inv, bi)
                })
                .collect(),
        }
    }
}

/// The factorisation a numeric route's primal solves use, computed once by the model's
/// `projection_factor` block and called by the blocks that solve with it (`projected_gradient`,
/// `pid`, `integral`, `constraint_force`, `plant`, `controller_step`, a partial `actuation`;
/// `rhs` keeps its own), so generated code holds one copy of the reduced system instead of one
/// per block. The block returns the factorisation's entries (a called block returns
/// vectors, not a factorisation): a straight-line one's (the adjugate's inverse, or `LDLᵀ`'s
/// `L` and reciprocal pivots), each caller solving with them; or, for a numeric LU, the
/// matrix, each caller factorising it. Both stay straight-line arithmetic, so the block itself
/// cannot fail: a vanishing pivot shows in the callers' checked results.
#[derive(Clone, Debug)]
pub struct SharedFactor {
    /// The `projection_factor` block.
    pub block: Block,
    /// The factorisation over the block's auxiliaries.
    shape: Shape,
    /// The block's output: the non-constant entries of `shape`, in order.
    entries: Vec<Id>,
}

#[derive(Clone, Debug)]
enum Shape {
    Inverse(SmallInverse),
    Ldl(Ldl),
    /// The matrix, for a pivoted LU in each caller (its factors are run-time values).
    Numeric {
        label: &'static str,
        what: &'static str,
        dim: usize,
        matrix: Vec<Id>,
    },
}

/// The system a route's primal solves share: what [`crate::route::Prepared::shared_system`]
/// returns, and [`SharedFactor::new`] factorises once for the whole model.
pub(crate) struct SharedSystem {
    /// Names the factorisation's auxiliaries (`rkkt`, `basis`).
    pub label: &'static str,
    /// Names the matrix in a singular-matrix error.
    pub what: &'static str,
    pub dim: usize,
    /// Row-major entries.
    pub entries: Vec<Id>,
    /// Every leading principal minor is nonzero (straight-line factorisations are safe).
    pub definite: bool,
}

impl SharedFactor {
    /// The shared factorisation of `route`'s primal solves on `geo`; `None` on routes whose
    /// solves have nothing to share (closed forms, the full KKT system, or a diagonal reduced
    /// metric of parameters, which is divided by in place).
    pub(crate) fn new(
        ctx: &mut Ctx,
        route: &dyn crate::route::Prepared,
        geo: &crate::blocks::Geometry,
    ) -> Option<SharedFactor> {
        let mut pb = PlanBuilder::new(BlockKind::ProjectionFactor.name());
        let SharedSystem {
            label,
            what,
            dim,
            entries,
            definite,
        } = route.shared_system(ctx, &mut pb, geo)?;
        // The choice `Factorisation::new` makes, without the LU step.
        let small = (definite && dim <= ADJUGATE_MAX)
            .then(|| SmallInverse::new(ctx, &mut pb, label, dim, &entries))
            .flatten();
        let (shape, name) = match small {
            Some(inv) => (Shape::Inverse(inv), format!("{label}_inv")),
            None if definite && dim <= STRAIGHT_LINE_MAX => (
                Shape::Ldl(Ldl::new(ctx, &mut pb, label, dim, &entries)),
                format!("{label}_ldl"),
            ),
            None => {
                let matrix = pb.compute(ctx, label, &entries);
                let shape = Shape::Numeric {
                    label,
                    what,
                    dim,
                    matrix,
                };
                (shape, label.to_string())
            }
        };
        let entries: Vec<Id> = match &shape {
            Shape::Inverse(inv) => inv.entries(),
            Shape::Ldl(ldl) => ldl.entries(),
            Shape::Numeric { matrix, .. } => matrix.clone(),
        }
        .into_iter()
        .filter(|&e| !ctx.is_const(e))
        .collect();
        if entries.is_empty() {
            return None; // a constant system: nothing computed, nothing to share
        }
        let block = Block {
            kind: BlockKind::ProjectionFactor,
            inputs: vec![InputGroup::Config, InputGroup::Params],
            plan: Plan {
                steps: pb.steps,
                straight_solves: 0,
            },
            outputs: vec![Output {
                scalar: false,
                name,
                rows: entries.len(),
                cols: 1,
                exprs: entries.clone(),
            }],
        };
        Some(SharedFactor {
            block,
            shape,
            entries,
        })
    }

    /// The factorisation inside a calling block: one [`Step::Call`] of the block, its results
    /// in place of the block's entries.
    pub(crate) fn factorisation(&self, ctx: &mut Ctx, pb: &mut PlanBuilder) -> Factorisation {
        let results = pb.call_renamed(ctx, &self.block);
        let map: std::collections::HashMap<Id, Id> =
            self.entries.iter().copied().zip(results).collect();
        let at = |e: Id| map.get(&e).copied().unwrap_or(e);
        match &self.shape {
            Shape::Inverse(inv) => {
                // Its pivots can vanish: the caller's results are checked.
                pb.straight_solves += 1;
                Factorisation::Inverse(inv.map(at))
            }
            Shape::Ldl(ldl) => {
                pb.straight_solves += 1;
                Factorisation::Straight(ldl.map(at))
            }
            Shape::Numeric {
                label,
                what,
                dim,
                matrix,
            } => {
                let m: Vec<Id> = matrix.iter().map(|&e| at(e)).collect();
                Factorisation::Numeric(pb.factor(ctx, label, what, *dim, &m))
            }
        }
    }
}

/// Reduced metrics up to this many flops are simplified (the null-space route's `BasisSystem`).
pub(crate) const SIMPLIFY_MAX_FLOPS: u32 = 64;

/// Term products an opportunistic simplification may form ([`Ctx::simplify_within`]) before
/// the unsimplified form is kept: far above what the shipped specs' normal forms need, far
/// below the minutes a swelling expansion (a tracking reference's second derivative through
/// `atan` and `sqrt`) would take.
pub(crate) const SIMPLIFY_BUDGET: u64 = 200_000;

/// Counted flops of straight-line code computing `exprs` (CSE over them together).
pub(crate) fn flops(ctx: &Ctx, exprs: &[Id]) -> u32 {
    let mut inputs: Vec<Id> = Vec::new();
    for s in exprs.iter().flat_map(|&e| ctx.symbols_in(e)) {
        if !inputs.contains(&s) {
            inputs.push(s);
        }
    }
    nhpid_sym::Program::new(ctx, &inputs, exprs).map_or(u32::MAX, |p| p.flops().total())
}

/// `G⁻¹` for the blocks that need it (the explicit `∇_v P_{D*⊥}`): closed or a numeric solve.
pub fn metric_inverse(
    ctx: &mut Ctx,
    pb: &mut PlanBuilder,
    g: &Mat,
    closed: Option<&ClosedForms>,
) -> Mat {
    if let Some(c) = closed {
        return c.ginv.clone();
    }
    let n = g.rows;
    // Only systems with an invertible (so positive definite) metric build this block.
    let f = Factorisation::new(
        ctx,
        pb,
        "metric",
        "metric",
        n,
        &g.data,
        true,
        STRAIGHT_LINE_MAX,
    );
    let mut cols = Vec::with_capacity(n);
    for j in 0..n {
        let e: Vec<Id> = (0..n)
            .map(|i| if i == j { ctx.one() } else { ctx.zero() })
            .collect();
        cols.push(f.solve(ctx, pb, "ginv", &e));
    }
    Mat::from_fn(n, n, |i, j| cols[j][i])
}

/// `s·e`, with `s` multiplied into each term when `e` is a sum.
pub(crate) fn distribute(ctx: &mut Ctx, s: Id, e: Id) -> Id {
    let terms: Option<Vec<Id>> = match ctx.node(e) {
        nhpid_sym::Node::Add(ts) => Some(ts.to_vec()),
        _ => None,
    };
    match terms {
        Some(ts) => {
            let scaled: Vec<Id> = ts.into_iter().map(|t| ctx.mul2(s, t)).collect();
            ctx.add(&scaled)
        }
        None => ctx.mul2(s, e),
    }
}

/// The row-major entries of `[[G, Aᵀ], [A, 0]]`.
pub(crate) fn kkt_entries(ctx: &mut Ctx, g: &Mat, a: &Mat) -> Vec<Id> {
    let (n, k) = (g.rows, g.rows + a.rows);
    let zero = ctx.zero();
    let mut entries = Vec::with_capacity(k * k);
    for i in 0..k {
        for j in 0..k {
            entries.push(match (i < n, j < n) {
                (true, true) => g.get(i, j),
                (true, false) => a.get(j - n, i),
                (false, true) => a.get(i - n, j),
                (false, false) => zero,
            });
        }
    }
    entries
}
