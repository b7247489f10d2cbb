//! How projections are computed: a closed symbolic form, or a numeric KKT solve in the plan.
//!
//! Every projection in the paper reduces to one operation, the KKT solve
//! `[[G, Aᵀ], [A, 0]] [u; μ] = [g; h]`, which is uniquely solvable exactly when `A` has full row
//! rank and `G` is positive definite on `D` (so a degenerate `G` is fine). The closed form
//! `μ = S⁻¹(A G⁻¹ g − h)`, `u = G⁻¹(g − Aᵀμ)` with `S = A G⁻¹ Aᵀ` is used where `G⁻¹` and `S⁻¹`
//! are cheap (a diagonal metric, at most three constraints); otherwise the plan factorises `K`.

use crate::ldl::{ADJUGATE_MAX, Ldl, STRAIGHT_LINE_MAX, SmallInverse};
use crate::matrix::Mat;
use crate::nullspace::{self, Basis};
use crate::plan::{Block, BlockKind, FactorId, InputGroup, MatrixId, Output, Plan, Step};
use nhpid_sym::{Ctx, Id, SymbolKind};

/// Which projection route a model uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RouteKind {
    /// Closed symbolic forms of `G⁻¹` and `S⁻¹ = (A G⁻¹ Aᵀ)⁻¹`.
    Closed,
    /// A numeric LU factorisation of the KKT matrix in each block that needs it.
    Kkt,
    /// Constraints with constant pivots eliminated symbolically (`u = E w + F h`), then a small
    /// numeric KKT solve of the reduced system for the rest.
    Reduced,
    /// Every constraint eliminated: a symbolic basis `S` of `D` (`u = S w + F h`), and the
    /// `k × k` reduced metric `SᵀGS` solved in closed form ([`crate::nullspace`]).
    NullSpace,
    /// The reduced route's elimination with `G`, `A` and their derivatives applied through the
    /// rates of the spec's `let`s ([`crate::recursion`]) wherever a block solves on the route.
    Recursive,
}

impl RouteKind {
    /// Every route, in the order `auto` breaks ties in (closed first).
    ///
    /// ```
    /// use nhpid_model::RouteKind;
    /// for r in RouteKind::ALL {
    ///     assert_eq!(r.name().parse::<RouteKind>(), Ok(r));
    /// }
    /// assert!("fastest".parse::<RouteKind>().is_err());
    /// assert_eq!(RouteKind::requested(nhpid_spec::ProjectionRoute::Auto), None);
    /// ```
    pub const ALL: [RouteKind; 5] = [
        RouteKind::Closed,
        RouteKind::Kkt,
        RouteKind::Reduced,
        RouteKind::NullSpace,
        RouteKind::Recursive,
    ];

    /// The spec language's word for the route (`option projection = …`, `--route`).
    pub fn name(self) -> &'static str {
        match self {
            RouteKind::Closed => "closed",
            RouteKind::Kkt => "kkt",
            RouteKind::Reduced => "reduced",
            RouteKind::NullSpace => "nullspace",
            RouteKind::Recursive => "recursive",
        }
    }

    /// The route a spec's `option projection` asks for (`None`: auto), derived from the spec
    /// language's vocabulary so the two enums cannot drift apart.
    pub fn requested(p: nhpid_spec::ProjectionRoute) -> Option<RouteKind> {
        RouteKind::ALL
            .into_iter()
            .find(|r| nhpid_spec::vocab::projection_route(r.name()) == Some(p))
    }
}

impl std::str::FromStr for RouteKind {
    type Err = String;

    /// `closed`, `kkt`, `reduced`, `nullspace` or `recursive`.
    fn from_str(s: &str) -> Result<RouteKind, String> {
        RouteKind::ALL
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown projection route `{s}` (closed, kkt, reduced, nullspace, recursive)"
                )
            })
    }
}

/// The route a model's blocks are built with, carrying its data: the closed forms, nothing
/// (the full KKT system), or the symbolic elimination (partial, or of every row: a basis of `D`).
#[derive(Clone, Debug)]
pub enum Route {
    Closed(ClosedForms),
    Kkt,
    Reduced(Elimination),
    NullSpace(Basis),
    /// The reduced elimination; the blocks that solve on the route's solver apply the operators
    /// by recursion ([`Solver::Recursive`]), those that need multipliers or whole matrices are
    /// built as on [`Route::Reduced`].
    Recursive(Elimination),
}

impl Route {
    /// The parameter-only expressions the route divides by symbolically (see
    /// [`Elimination::divisors`]; the closed route's `G⁻¹` is covered by the metric checks).
    pub fn divisors(&self) -> Vec<Id> {
        match self {
            Route::Closed(_) | Route::Kkt => Vec::new(),
            Route::Reduced(e) | Route::Recursive(e) => e.divisors.clone(),
            Route::NullSpace(b) => [&b.outer.divisors[..], &b.inner.divisors[..]].concat(),
        }
    }

    pub fn kind(&self) -> RouteKind {
        match self {
            Route::Closed(_) => RouteKind::Closed,
            Route::Kkt => RouteKind::Kkt,
            Route::Reduced(_) => RouteKind::Reduced,
            Route::NullSpace(_) => RouteKind::NullSpace,
            Route::Recursive(_) => RouteKind::Recursive,
        }
    }
}

/// Accumulates the steps of one block's plan, naming auxiliary symbols stably (`aux:BLOCK:LABELi`).
pub struct PlanBuilder {
    block: &'static str,
    pub steps: Vec<Step>,
    /// Labels taken (a set: the recursive route makes thousands of auxiliaries per plan).
    labels: nhpid_sym::HashSet<String>,
    factors: usize,
    /// `(rows, cols)` of each bound matrix.
    matrices: Vec<(usize, usize)>,
    /// Straight-line factorisations written into the steps ([`Factorisation`]).
    pub straight_solves: usize,
}

impl PlanBuilder {
    pub fn new(block: &'static str) -> Self {
        PlanBuilder {
            block,
            steps: Vec::new(),
            labels: Default::default(),
            factors: 0,
            matrices: Vec::new(),
            straight_solves: 0,
        }
    }

    fn unique_label(&mut self, label: &str) -> String {
        let mut l = label.to_string();
        let mut k = 1;
        while self.labels.contains(&l) {
            k += 1;
            l = format!("{label}{k}");
        }
        self.labels.insert(l.clone());
        l
    }

    /// Materialise `exprs` into auxiliary symbols. Rational constants stay constants; an
    /// irrational one (`sqrt(2)`, `sin(1)`) is bound like any other value, since a plan operand
    /// is a symbol or a number that evaluators and emitters can write without evaluating.
    pub fn compute(&mut self, ctx: &mut Ctx, label: &str, exprs: &[Id]) -> Vec<Id> {
        let label = self.unique_label(label);
        let mut targets = Vec::new();
        let mut values = Vec::new();
        let out = exprs
            .iter()
            .enumerate()
            .map(|(i, &e)| {
                if ctx.as_rational(e).is_some() {
                    e
                } else {
                    let s = ctx.symbol(
                        &format!("aux:{}:{label}_{i}", self.block),
                        SymbolKind::Auxiliary,
                    );
                    targets.push(s);
                    values.push(e);
                    s
                }
            })
            .collect();
        if !targets.is_empty() {
            self.steps.push(Step::Compute {
                label,
                targets,
                exprs: values,
            });
        }
        out
    }

    /// LU-factorise a `dim × dim` matrix given by expressions.
    pub fn factor(
        &mut self,
        ctx: &mut Ctx,
        label: &str,
        what: &'static str,
        dim: usize,
        entries: &[Id],
    ) -> FactorId {
        let matrix = self.compute(ctx, label, entries);
        let id = FactorId(self.factors);
        self.factors += 1;
        let label = self.unique_label(&format!("{label}_lu"));
        self.steps.push(Step::Factor {
            id,
            label,
            what,
            dim,
            matrix,
        });
        id
    }

    /// `len` fresh auxiliaries `aux:BLOCK:LABEL_i` for a step's results, under a unique label.
    fn result_symbols(&mut self, ctx: &mut Ctx, label: &str, len: usize) -> Vec<Id> {
        let label = self.unique_label(label);
        (0..len)
            .map(|i| {
                ctx.symbol(
                    &format!("aux:{}:{label}_{i}", self.block),
                    SymbolKind::Auxiliary,
                )
            })
            .collect()
    }

    /// `M⁻¹ rhs` with a factorisation; returns the auxiliary symbols of the result.
    pub fn solve(&mut self, ctx: &mut Ctx, factor: FactorId, label: &str, rhs: &[Id]) -> Vec<Id> {
        let rhs = self.compute(ctx, &format!("{label}_rhs"), rhs);
        let results = self.result_symbols(ctx, label, rhs.len());
        self.steps.push(Step::Solve {
            factor,
            rhs,
            results: results.clone(),
        });
        results
    }

    /// Bind a matrix for dense products ([`Step::Apply`]). An empty matrix (no constraints:
    /// `Ȧ` is `0 × n`) binds nothing; its products are empty or zero.
    pub fn matrix(&mut self, ctx: &mut Ctx, label: &str, m: &Mat) -> MatrixId {
        let id = MatrixId(self.matrices.len());
        self.matrices.push((m.rows, m.cols));
        if m.rows * m.cols == 0 {
            return id;
        }
        let entries = self.compute(ctx, &format!("{label}_entries"), &m.data);
        let label = self.unique_label(label);
        self.steps.push(Step::Matrix {
            id,
            label,
            rows: m.rows,
            cols: m.cols,
            entries,
        });
        id
    }

    /// `M v` (`Mᵀ v` when `transpose`) with a bound matrix; returns the result's auxiliaries.
    pub fn apply(
        &mut self,
        ctx: &mut Ctx,
        matrix: MatrixId,
        transpose: bool,
        label: &str,
        v: &[Id],
    ) -> Vec<Id> {
        let (r, c) = self.matrices[matrix.0];
        let (inner, outer) = if transpose { (r, c) } else { (c, r) };
        assert_eq!(v.len(), inner, "matrix–vector shapes");
        if inner * outer == 0 {
            return (0..outer).map(|_| ctx.zero()).collect();
        }
        let vector = self.compute(ctx, &format!("{label}_arg"), v);
        let results = self.result_symbols(ctx, label, outer);
        self.steps.push(Step::Apply {
            matrix,
            transpose,
            vector,
            results: results.clone(),
        });
        results
    }

    /// Evaluate `callee` (an already built block) with this block's inputs; returns the
    /// auxiliaries of its outputs, flattened. The caller must read every input group the callee
    /// reads.
    pub fn call(&mut self, ctx: &mut Ctx, callee: &crate::plan::Block) -> Vec<Id> {
        let results = self.result_symbols(ctx, callee.name(), callee.output_len());
        self.push_call(callee, results)
    }

    /// [`Self::call`] of a block whose outputs are auxiliaries of its own plan (a helper's
    /// entries), each result named in this block as the auxiliary it stands for: the helper's
    /// `aux:projection_factor:rkkt_inv_3` is `aux:pid:rkkt_inv_3` here, the name `pid`'s own
    /// factorisation gave it. Symbols order the canonical sums, so the solves keep their
    /// operand order (and their instruction count).
    fn call_renamed(&mut self, ctx: &mut Ctx, callee: &Block) -> Vec<Id> {
        let mut labels: Vec<(String, String)> = Vec::new();
        let results = callee
            .output_exprs()
            .into_iter()
            .map(|e| {
                let name = match ctx.node(e) {
                    nhpid_sym::Node::Sym { name, .. } => name.to_string(),
                    _ => unreachable!("a helper's outputs are auxiliaries of its plan"),
                };
                let last = name.rsplit(':').next().unwrap_or(&name);
                let (label, index) = last.rsplit_once('_').expect("aux:BLOCK:LABEL_i");
                let label = match labels.iter().find(|(l, _)| l == label) {
                    Some((_, unique)) => unique.clone(),
                    None => {
                        let unique = self.unique_label(label);
                        labels.push((label.to_string(), unique.clone()));
                        unique
                    }
                };
                ctx.symbol(
                    &format!("aux:{}:{label}_{index}", self.block),
                    SymbolKind::Auxiliary,
                )
            })
            .collect();
        self.push_call(callee, results)
    }

    fn push_call(&mut self, callee: &Block, results: Vec<Id>) -> Vec<Id> {
        // Callers read results entry by entry; matrices would need a layout convention.
        assert!(
            callee.outputs.iter().all(|o| o.cols == 1),
            "a called block returns scalars and vectors"
        );
        assert_eq!(results.len(), callee.output_len());
        self.steps.push(Step::Call {
            block: callee.kind,
            results: results.clone(),
        });
        results
    }
}

/// Closed forms shared by every block of a closed-route model.
#[derive(Clone, Debug)]
pub struct ClosedForms {
    pub ginv: Mat,
    pub sinv: Mat,
}

impl ClosedForms {
    /// Closed forms for a diagonal metric with at most three constraints, or `None`.
    pub fn try_new(ctx: &mut Ctx, g: &Mat, a: &Mat) -> Option<ClosedForms> {
        if !g.is_diagonal(ctx) || a.rows > 3 {
            return None;
        }
        let n = g.rows;
        let mut ginv = Mat::zeros(ctx, n, n);
        for i in 0..n {
            let gi = g.get(i, i);
            if ctx.as_rational(gi).is_some_and(|r| r.is_zero()) {
                return None; // degenerate metric: only the KKT route survives it
            }
            let one = ctx.one();
            ginv.data[i * n + i] = ctx.div(one, gi);
        }
        let ag = a.mul(ctx, &ginv);
        let s = ag.mul(ctx, &a.transpose()).map(|e| ctx.simplify(e));
        let sinv = s.inverse_small(ctx)?.map(|e| ctx.simplify(e));
        Some(ClosedForms { ginv, sinv })
    }
}

/// Symbolic elimination of the constraints that have a constant pivot.
///
/// Row `i` of `A u = h` with a coefficient `a_ip` that is a nonzero constant (or depends on
/// parameters only), on a variable `u_p` no earlier elimination touched, gives
/// `u_p = (h_i − Σ_{j≠p} a_ij u_j) / a_ip`. After all such rows, `u = E w + F h_R` over the free
/// variables `w`, and the KKT system shrinks to `[[EᵀGE, (A_S E)ᵀ], [A_S E, 0]]` for the remaining
/// rows `S` — for the N-trailer, from `2N + 4` unknowns to 4 (every hitch row has pivot `d`).
#[derive(Clone, Debug)]
pub struct Elimination {
    /// `n × k`: the free variables' contribution.
    pub e: Mat,
    /// `n × r`: the eliminated rows' right-hand sides' contribution.
    pub f: Mat,
    /// Eliminated rows `R`, in the order of `f`'s columns.
    pub eliminated: Vec<usize>,
    /// The velocity each eliminated row is solved for (its pivot), in the same order (empty
    /// on the null-space route's inner elimination, which also finishes rows by pairs).
    pub pivots: Vec<usize>,
    /// The free velocities `w`, in the order of `e`'s columns (empty there too).
    pub free_vars: Vec<usize>,
    /// Remaining rows `S`.
    pub remaining: Vec<usize>,
    /// The parameter-only expressions the elimination divides by (its pivots, and the
    /// null-space route's `a² + b²`): nonzero at the defaults, checked again when parameters
    /// change at run time ([`crate::Model::check_parameters`]).
    pub divisors: Vec<Id>,
}

impl Elimination {
    /// Eliminate what can be eliminated; `None` when no row has a constant pivot.
    /// `nonzero` decides whether a parameter-only pivot is safe to divide by (at the defaults).
    pub fn try_new(
        ctx: &mut Ctx,
        a: &Mat,
        nonzero: &dyn Fn(&Ctx, Id) -> bool,
    ) -> Option<Elimination> {
        let (m, n) = (a.rows, a.cols);
        let zero = ctx.zero();
        let one = ctx.one();
        // Row k of E and F: u_k = Σ_j e[k][j] w_j + Σ_l f[k][l] h_l.
        let mut e: Vec<Vec<Id>> = (0..n)
            .map(|k| (0..n).map(|j| if j == k { one } else { zero }).collect())
            .collect();
        let mut f: Vec<Vec<Id>> = vec![Vec::new(); n];
        let mut free = vec![true; n];
        let mut touched = vec![false; n];
        let mut eliminated = Vec::new();
        let mut pivots = Vec::new();
        let mut divisors = Vec::new();
        let mut remaining: Vec<usize> = (0..m).collect();
        loop {
            let mut progress = false;
            for idx in 0..remaining.len() {
                let i = remaining[idx];
                let pivot = (0..n).filter(|&p| free[p] && !touched[p]).find_map(|p| {
                    let c = ctx.simplify(a.get(i, p));
                    let param_only = ctx.symbols_in(c).iter().all(|&s| {
                        matches!(
                            ctx.node(s),
                            nhpid_sym::Node::Sym {
                                kind: SymbolKind::Parameter,
                                ..
                            }
                        )
                    });
                    (param_only && nonzero(ctx, c)).then_some((p, c))
                });
                let Some((p, c)) = pivot else { continue };
                divisors.push(c);
                let inv = ctx.div(one, c);
                let minv = ctx.neg(inv);
                let mut row_e = vec![zero; n];
                for j in 0..n {
                    if free[j] && j != p {
                        let terms: Vec<Id> =
                            (0..n).map(|k| ctx.mul2(a.get(i, k), e[k][j])).collect();
                        let cj = ctx.add(&terms);
                        row_e[j] = ctx.mul2(minv, cj);
                    }
                }
                let r = eliminated.len();
                let mut row_f = Vec::with_capacity(r + 1);
                // `l` is the column of `F` (rows `f[k]`), not an index into one slice.
                #[allow(clippy::needless_range_loop)]
                for l in 0..r {
                    let terms: Vec<Id> = (0..n).map(|k| ctx.mul2(a.get(i, k), f[k][l])).collect();
                    let dl = ctx.add(&terms);
                    row_f.push(ctx.mul2(minv, dl));
                }
                row_f.push(inv);
                for row in f.iter_mut() {
                    row.push(zero);
                }
                e[p] = row_e;
                f[p] = row_f;
                free[p] = false;
                for j in 0..n {
                    if free[j] && !ctx.as_rational(e[p][j]).is_some_and(|x| x.is_zero()) {
                        touched[j] = true;
                    }
                }
                eliminated.push(i);
                pivots.push(p);
                remaining.remove(idx);
                progress = true;
                break;
            }
            if !progress {
                break;
            }
        }
        if eliminated.is_empty() {
            return None;
        }
        let cols: Vec<usize> = (0..n).filter(|&j| free[j]).collect();
        let e = Mat::from_fn(n, cols.len(), |k, j| e[k][cols[j]]);
        let r = eliminated.len();
        let f = Mat::from_fn(n, r, |k, l| f[k][l]);
        Some(Elimination {
            e,
            f,
            eliminated,
            pivots,
            free_vars: cols,
            remaining,
            divisors,
        })
    }

    /// Number of free variables `k`.
    pub fn free(&self) -> usize {
        self.e.cols
    }
}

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

/// The KKT solver of one block: closed forms, or a lazily created factorisation in the plan.
/// `definite`: `G` is positive definite (not only on `D`), so small systems are factorised
/// straight-line.
pub enum Solver<'a> {
    /// `name_terms`: bind `G⁻¹g` as auxiliaries (one `let` each in generated code) so the
    /// solution `u = G⁻¹g − G⁻¹Aᵀμ` shares them instead of re-expanding the flattened sums.
    Closed {
        forms: &'a ClosedForms,
        a: &'a Mat,
        name_terms: bool,
    },
    Kkt {
        g: &'a Mat,
        a: &'a Mat,
        definite: bool,
        factor: Option<Factorisation>,
    },
    /// Reduced after symbolic elimination; the reduced factorisation is created lazily (or
    /// taken from `shared`, the model's `projection_factor` block).
    Reduced {
        elim: &'a Elimination,
        g: &'a Mat,
        a: &'a Mat,
        definite: bool,
        factor: Option<(Factorisation, Mat)>,
        shared: Option<&'a SharedFactor>,
    },
    /// A basis `S = E T` of `D` (the null-space route); the `k × k` reduced metric `TᵀĜT` is
    /// factorised lazily, kept with `Ĝ = EᵀGE` and `A_S`.
    Basis {
        basis: &'a Basis,
        g: &'a Mat,
        a: &'a Mat,
        /// Whether `G` itself is positive definite: only the full-system fallback for
        /// multipliers reads it (`TᵀĜT` is definite either way).
        definite: bool,
        factor: Option<(Factorisation, Mat, Mat)>,
        shared: Option<&'a SharedFactor>,
    },
    /// The reduced elimination by forward substitution with the operators of the recursive
    /// route (`ops`: `G`, `A`, `Γ`, `X_v A` through the rates of the spec's `let`s), which the
    /// blocks solving with it use for those products too (so `G v` is made once per plan).
    Recursive {
        ops: crate::recursion::Recursion<'a>,
        solver: crate::recursion::RecursiveSolver<'a>,
        g: &'a Mat,
        a: &'a Mat,
        definite: bool,
    },
}

impl Solver<'_> {
    /// The primal part `u` of the KKT solve (all that most blocks need).
    pub fn primal(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> Vec<Id> {
        if let Solver::Recursive { ops, solver, .. } = self {
            return solver.primal(ctx, pb, ops, label, g, h);
        }
        if let Solver::Basis {
            basis,
            g: gm,
            a,
            factor,
            shared,
            ..
        } = self
        {
            if factor.is_none() {
                let system = BasisSystem::new(ctx, basis, gm, a);
                let f = match shared {
                    Some(shared) => shared.factorisation(ctx, pb),
                    None => system.factorise(ctx, pb),
                };
                *factor = Some((f, system.ghat, system.a_s));
            }
            return basis_primal(ctx, pb, label, basis, gm, factor, g, h);
        }
        let Solver::Reduced {
            elim,
            g: gm,
            a,
            definite,
            factor,
            shared,
        } = self
        else {
            return self.kkt(ctx, pb, label, g, h).0;
        };
        let k = elim.free();
        if factor.is_none() {
            let system = ReducedSystem::new(ctx, elim, gm, a);
            let f = match shared {
                Some(shared) => shared.factorisation(ctx, pb),
                None => Factorisation::new(
                    ctx,
                    pb,
                    "rkkt",
                    "reduced KKT",
                    system.dim,
                    &system.entries,
                    *definite,
                    STRAIGHT_LINE_MAX,
                ),
            };
            *factor = Some((f, system.a_s));
        }
        let (f, a_s) = factor.as_ref().expect("just set");
        let ehat = &elim.e;
        // e0 = F h_R; ĝ = Eᵀ(g − G e0); reduced rhs [ĝ; h_S − A_S e0]; u = E w + e0.
        let n = gm.rows;
        let e0: Vec<Id> = match h {
            Some(h) => {
                let hr: Vec<Id> = elim.eliminated.iter().map(|&i| h[i]).collect();
                elim.f.mul_vec(ctx, &hr)
            }
            None => (0..n).map(|_| ctx.zero()).collect(),
        };
        let ge0 = gm.mul_vec(ctx, &e0);
        let gr = crate::matrix::vsub(ctx, g, &ge0);
        let mut rhs = ehat.tr_mul_vec(ctx, &gr);
        let ae0 = a_s.mul_vec(ctx, &e0);
        for (r, &i) in elim.remaining.iter().enumerate() {
            let hs = match h {
                Some(h) => h[i],
                None => ctx.zero(),
            };
            rhs.push(ctx.sub(hs, ae0[r]));
        }
        let x = f.solve(ctx, pb, label, &rhs);
        let ew = ehat.mul_vec(ctx, &x[..k]);
        crate::matrix::vadd(ctx, &ew, &e0)
    }

    /// Solve `[[G, Aᵀ], [A, 0]] [u; μ] = [g; h]`; `h = None` means zero.
    pub fn kkt(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> (Vec<Id>, Vec<Id>) {
        match self {
            Solver::Closed {
                forms,
                a,
                name_terms,
            } => {
                // G⁻¹ is diagonal here. Distributing it over the terms of g and multiplying it
                // into each Aᵀμ term as one product lets the canonical forms cancel `m⁻¹·m`
                // (`G⁻¹(k_d G v) = k_d v`), which is what a hand derivation does.
                let n = g.len();
                let gi: Vec<Id> = (0..n)
                    .map(|k| distribute(ctx, forms.ginv.get(k, k), g[k]))
                    .collect();
                let gi = if *name_terms {
                    pb.compute(ctx, &format!("{label}_g"), &gi)
                } else {
                    gi
                };
                let mut r = a.mul_vec(ctx, &gi);
                if let Some(h) = h {
                    r = crate::matrix::vsub(ctx, &r, h);
                }
                let mu = forms.sinv.mul_vec(ctx, &r);
                let u = (0..n)
                    .map(|k| {
                        let mut terms = vec![gi[k]];
                        for (i, &mi) in mu.iter().enumerate() {
                            let t = ctx.mul(&[forms.ginv.get(k, k), a.get(i, k), mi]);
                            terms.push(ctx.neg(t));
                        }
                        ctx.add(&terms)
                    })
                    .collect();
                (u, mu)
            }
            Solver::Reduced {
                g: gm, a, definite, ..
            }
            | Solver::Basis {
                g: gm, a, definite, ..
            }
            | Solver::Recursive {
                g: gm, a, definite, ..
            } => {
                // Multipliers are not available from the reduced system: solve the full one
                // (blocks that need multipliers ask for a full solver up front).
                let mut full = Solver::Kkt {
                    g: gm,
                    a,
                    definite: *definite,
                    factor: None,
                };
                full.kkt(ctx, pb, label, g, h)
            }
            Solver::Kkt {
                g: gm,
                a,
                definite,
                factor,
            } => {
                let n = gm.rows;
                let m = a.rows;
                if factor.is_none() {
                    let entries = kkt_entries(ctx, gm, a);
                    // The full system stays numeric beyond the adjugate's size: its
                    // straight-line `LDLᵀ` is a chain of `n + m` dependent divisions, measured
                    // slower than the closed and reduced routes it competes with (the sphere:
                    // 80 ns against 40 closed), and the reduced route is the small system.
                    let f = Factorisation::new(
                        ctx,
                        pb,
                        "kkt",
                        "KKT",
                        n + m,
                        &entries,
                        *definite,
                        ADJUGATE_MAX,
                    );
                    *factor = Some(f);
                }
                let f = factor.as_ref().expect("just set");
                let mut rhs = g.to_vec();
                match h {
                    Some(h) => rhs.extend_from_slice(h),
                    None => rhs.extend((0..m).map(|_| ctx.zero())),
                }
                let x = f.solve(ctx, pb, label, &rhs);
                (x[..n].to_vec(), x[n..].to_vec())
            }
        }
    }
}

/// The primal part of a KKT solve through a basis `S = E T` of `D`:
/// `e0 = F h_R`, `r_S = h_S − A_S e0`, `w0 = P r_S`, then `TᵀĜT y = Tᵀ(Eᵀ(g − G e0) − Ĝ w0)`,
/// `u = E (T y + w0) + e0`, with `factor` the factorisation of `TᵀĜT`, `Ĝ` and `A_S`.
#[allow(clippy::too_many_arguments)]
fn basis_primal(
    ctx: &mut Ctx,
    pb: &mut PlanBuilder,
    label: &str,
    basis: &Basis,
    gm: &Mat,
    factor: &Option<(Factorisation, Mat, Mat)>,
    g: &[Id],
    h: Option<&[Id]>,
) -> Vec<Id> {
    let (outer, inner) = (&basis.outer, &basis.inner);
    let (f, ghat, a_s) = factor.as_ref().expect("just set");
    let n = gm.rows;
    let zero = ctx.zero();
    let (e0, w0) = match h {
        Some(h) => {
            let hr: Vec<Id> = outer.eliminated.iter().map(|&i| h[i]).collect();
            let e0 = outer.f.mul_vec(ctx, &hr);
            let ae0 = a_s.mul_vec(ctx, &e0);
            let rs: Vec<Id> = inner
                .eliminated
                .iter()
                .map(|&r| ctx.sub(h[outer.remaining[r]], ae0[r]))
                .collect();
            (e0, inner.f.mul_vec(ctx, &rs))
        }
        None => (vec![zero; n], vec![zero; outer.e.cols]),
    };
    let ge0 = gm.mul_vec(ctx, &e0);
    let gr = crate::matrix::vsub(ctx, g, &ge0);
    let ghat_r = outer.e.tr_mul_vec(ctx, &gr);
    let gw0 = ghat.mul_vec(ctx, &w0);
    let red = crate::matrix::vsub(ctx, &ghat_r, &gw0);
    let rhs = inner.e.tr_mul_vec(ctx, &red);
    let y = f.solve(ctx, pb, label, &rhs);
    let ty = inner.e.mul_vec(ctx, &y);
    let w = crate::matrix::vadd(ctx, &ty, &w0);
    let ew = outer.e.mul_vec(ctx, &w);
    crate::matrix::vadd(ctx, &ew, &e0)
}

/// The reduced KKT system of an elimination, `[[Ĝ, Âᵀ], [Â, 0]]` with `Ĝ = EᵀGE` and
/// `Â = A_S E` (row-major `entries`), and the remaining rows `A_S` its right-hand side reads.
struct ReducedSystem {
    dim: usize,
    entries: Vec<Id>,
    a_s: Mat,
}

impl ReducedSystem {
    fn new(ctx: &mut Ctx, elim: &Elimination, gm: &Mat, a: &Mat) -> ReducedSystem {
        let ge = gm.mul(ctx, &elim.e);
        let ghat = elim.e.transpose().mul(ctx, &ge);
        let s = elim.remaining.len();
        let a_s = Mat::from_fn(s, a.cols, |i, j| a.get(elim.remaining[i], j));
        let ahat = a_s.mul(ctx, &elim.e);
        ReducedSystem {
            dim: elim.free() + s,
            entries: kkt_entries(ctx, &ghat, &ahat),
            a_s,
        }
    }
}

/// The null-space route's reduced metric `TᵀĜT` (`m`), with `Ĝ = EᵀGE` and `A_S`, which the
/// right-hand side reads.
struct BasisSystem {
    m: Mat,
    ghat: Mat,
    a_s: Mat,
    /// `m` is diagonal with parameter-only entries: solved by division, no plan step.
    diagonal_params: bool,
}

impl BasisSystem {
    fn new(ctx: &mut Ctx, basis: &Basis, gm: &Mat, a: &Mat) -> BasisSystem {
        let (outer, inner) = (&basis.outer, &basis.inner);
        let ge = gm.mul(ctx, &outer.e);
        let ghat = outer.e.transpose().mul(ctx, &ge);
        let gt = ghat.mul(ctx, &inner.e);
        // Small, and its entries often simplify (the unicycle's `m cos²θ + m sin²θ = m`). The
        // trig normal form expands products, which for long entries (the N-trailer's, 400
        // flops at N = 3) costs more time than it saves, and flops: keep the cheaper, and try
        // only short entries.
        let m = inner.e.transpose().mul(ctx, &gt);
        let plain = flops(ctx, &m.data);
        let m = if plain <= SIMPLIFY_MAX_FLOPS {
            let simple = m.map(|e| ctx.simplify(e));
            if flops(ctx, &simple.data) < plain {
                simple
            } else {
                m
            }
        } else {
            m
        };
        let s = outer.remaining.len();
        let a_s = Mat::from_fn(s, a.cols, |i, j| a.get(outer.remaining[i], j));
        let k = m.rows;
        let diagonal_params =
            m.is_diagonal(ctx) && (0..k).all(|i| nullspace::param_only(ctx, m.get(i, i)));
        BasisSystem {
            m,
            ghat,
            a_s,
            diagonal_params,
        }
    }

    /// The factorisation of `TᵀĜT` in `pb` (positive definite whatever `G` is).
    fn factorise(&self, ctx: &mut Ctx, pb: &mut PlanBuilder) -> Factorisation {
        let k = self.m.rows;
        if self.diagonal_params {
            Factorisation::Diagonal((0..k).map(|i| self.m.get(i, i)).collect())
        } else {
            Factorisation::new(
                ctx,
                pb,
                "basis",
                "reduced metric",
                k,
                &self.m.data,
                true,
                STRAIGHT_LINE_MAX,
            )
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

impl SharedFactor {
    /// The shared factorisation of `route`'s primal solves (`g`, `a`: the metric and the
    /// constraints; `definite`: `G` is positive definite); `None` on routes whose solves have
    /// nothing to share (closed forms, the full KKT system, or a diagonal reduced metric of
    /// parameters, which is divided by in place).
    pub fn new(
        ctx: &mut Ctx,
        route: &Route,
        g: &Mat,
        a: &Mat,
        definite: bool,
        lets: Option<&crate::let_rates::LetRates>,
    ) -> Option<SharedFactor> {
        let mut pb = PlanBuilder::new(BlockKind::ProjectionFactor.name());
        let (label, what, dim, entries, definite) = match route {
            Route::Recursive(elim) => {
                let lets = lets.expect("the recursive route has the let rates");
                let mut rec = crate::recursion::Recursion::new(lets);
                let (_, entries) = crate::recursion::reduced_system(ctx, &mut pb, &mut rec, elim);
                let dim = elim.free_vars.len() + elim.remaining.len();
                ("rkkt", "reduced KKT", dim, entries, definite)
            }
            Route::Reduced(elim) => {
                let system = ReducedSystem::new(ctx, elim, g, a);
                ("rkkt", "reduced KKT", system.dim, system.entries, definite)
            }
            Route::NullSpace(basis) => {
                let system = BasisSystem::new(ctx, basis, g, a);
                if system.diagonal_params {
                    return None;
                }
                let k = system.m.rows;
                ("basis", "reduced metric", k, system.m.data, true)
            }
            Route::Closed(_) | Route::Kkt => return None,
        };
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

/// Reduced metrics up to this many flops are simplified (see [`basis_primal`]).
const SIMPLIFY_MAX_FLOPS: u32 = 64;

/// Term products an opportunistic simplification may form ([`Ctx::simplify_within`]) before
/// the unsimplified form is kept: far above what the shipped specs' normal forms need, far
/// below the minutes a swelling expansion (a tracking reference's second derivative through
/// `atan` and `sqrt`) would take.
pub(crate) const SIMPLIFY_BUDGET: u64 = 200_000;

/// Counted flops of straight-line code computing `exprs` (CSE over them together).
fn flops(ctx: &Ctx, exprs: &[Id]) -> u32 {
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
fn distribute(ctx: &mut Ctx, s: Id, e: Id) -> Id {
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
