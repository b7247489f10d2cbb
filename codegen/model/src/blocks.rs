//! Builders of the model's blocks, one function per paper quantity.

use crate::christoffel;
use crate::frame::Frame;
use crate::matrix::{self, Mat, vadd, vscale, vsub};
use crate::plan::{Block, BlockKind, InputGroup, MatrixId, Output, Plan};
use crate::route::{
    ClosedForms, ClosedSolver, KktSolver, PlanBuilder, Route, SharedFactor, Solver, metric_inverse,
};
use crate::symbols::StateSymbols;
use crate::tangent;
use crate::tracking::Tracking;
use nhpid_sym::{Ctx, Id, Program};

/// The geometric data of a system, as expressions over the configuration and parameters.
#[derive(Clone, Debug)]
pub struct Geometry {
    /// The metric `G(q)` in the frame, `n × n`.
    pub g: Mat,
    /// The constraint matrix `A(q)`, `m × n` (rows are the one-forms).
    pub a: Mat,
    /// The inputs' force covectors `b_i` as rows (`k × n`; `0 × n` without `input` items).
    pub b: Mat,
    /// Whether the inputs span `D*` (checked at sample configurations; the spec's
    /// `option actuation` when checks are skipped): picks the actuation map.
    pub fully_actuated: bool,
    /// The Morse function `V(q)`.
    pub morse: Id,
    /// Its differential in the coframe, `dV_a = X_a(V)`.
    pub dv: Vec<Id>,
    /// The plant's potential energy `U(q)`, when the spec has one.
    pub potential: Option<Id>,
    /// Its differential `dU_a = X_a(U)`.
    pub du: Option<Vec<Id>>,
    /// Whether the controller cancels the potential's force (`option compensate_potential`).
    pub compensate_potential: bool,
    /// Whether `G` itself is invertible (blocks that need `G⁻¹` exist only then).
    pub metric_invertible: bool,
    /// The kinetic energy and constraints over the rates of the spec's `let`s, when they
    /// structure it (the recursive route).
    pub lets: Option<crate::let_rates::LetRates>,
}

/// Matrices bound in a plan for the vector form of `∇_v P_{D*⊥}`.
struct NablaMatrices {
    g: MatrixId,
    gdot: MatrixId,
    adot: MatrixId,
    c: MatrixId,
}

/// Builds blocks for one model, on one projection route (passed explicitly, so a block can only
/// be built with the route the model reports).
pub struct Builder<'a> {
    pub ctx: &'a mut Ctx,
    pub geo: &'a Geometry,
    pub route: &'a Route,
    pub frame: &'a Frame,
    pub syms: &'a StateSymbols,
    /// The tracking law's ingredients of a system with a `reference` (its `geo` then holds
    /// `V(E)` and `dV(E)`).
    pub tracking: Option<&'a Tracking>,
    /// The route's factorisation, computed once by the `projection_factor` block
    /// ([`SharedFactor::new`]): every primal solver factorises by a call of it. `None` builds
    /// each block's own (the route choice's `rhs`, costed alone).
    pub shared: Option<&'a SharedFactor>,
}

use InputGroup::*;

fn out(name: &str, rows: usize, cols: usize, exprs: Vec<Id>) -> Output {
    assert_eq!(exprs.len(), rows * cols);
    Output {
        name: name.to_string(),
        scalar: false,
        rows,
        cols,
        exprs,
    }
}

/// A scalar output (`V`, `W`, an energy): an `f64`, never a 1-vector of a one-dimensional system.
fn scalar(name: &str, e: Id) -> Output {
    Output {
        scalar: true,
        ..out(name, 1, 1, vec![e])
    }
}

fn unit(ctx: &mut Ctx, n: usize, k: usize) -> Vec<Id> {
    (0..n)
        .map(|i| if i == k { ctx.one() } else { ctx.zero() })
        .collect()
}

impl<'a> Builder<'a> {
    /// `inputs`, with the time of the reference for a tracking system (the blocks that read
    /// `V(E)`, `ζ_E` or `F_r`).
    fn timed(&self, mut inputs: Vec<InputGroup>) -> Vec<InputGroup> {
        if self.tracking.is_some() {
            inputs.push(Time);
        }
        inputs
    }

    /// The velocity in the damping term: `v`, or `ζ_E = v − η_r` when tracking.
    fn damped_velocity(&mut self) -> Vec<Id> {
        let v = self.syms.velocity.clone();
        match self.tracking {
            Some(tr) => tr.velocity_error(self.ctx, &v),
            None => v,
        }
    }

    fn n(&self) -> usize {
        self.geo.g.rows
    }

    fn m(&self) -> usize {
        self.geo.a.rows
    }

    /// The closed forms, on the closed route.
    fn closed(&self) -> Option<&'a ClosedForms> {
        let route: &'a Route = self.route;
        route.closed_forms()
    }

    /// The route's solver for one block's plan.
    fn solver(&self) -> Solver<'a> {
        let route: &'a Route = self.route;
        route.solver(self.geo, self.shared)
    }

    /// `G u`: through the route's operators where it has its own (the recursive route, through
    /// the spec's `let`s; `tag` names the auxiliaries), the metric otherwise.
    fn metric_of(
        &mut self,
        pb: &mut PlanBuilder,
        solver: &mut Solver,
        u: &[Id],
        tag: &str,
    ) -> Vec<Id> {
        match solver.metric(self.ctx, pb, u, tag) {
            Some(gu) => gu,
            None => self.geo.g.mul_vec(self.ctx, u),
        }
    }

    /// `Γ(v, w)`, as [`Self::metric_of`].
    fn coriolis_of(
        &mut self,
        pb: &mut PlanBuilder,
        solver: &mut Solver,
        v: (&[Id], &str),
        w: (&[Id], &str),
    ) -> Vec<Id> {
        match solver.christoffel(self.ctx, pb, v, w) {
            Some(c) => c,
            None => christoffel::contraction(self.ctx, self.frame, &self.geo.g, v.0, w.0),
        }
    }

    /// `(X_v A) w` at the velocity `v`, as [`Self::metric_of`].
    fn rate_of(&mut self, pb: &mut PlanBuilder, solver: &mut Solver, w: (&[Id], &str)) -> Vec<Id> {
        let v = self.syms.velocity.clone();
        match solver.constraint_rate(self.ctx, pb, (&v, "v"), w) {
            Some(r) => r,
            None => {
                let rate = self.rate();
                rate.mul_vec(self.ctx, w.0)
            }
        }
    }

    /// A solver that also returns multipliers (closed forms or the full KKT system).
    fn full_solver(&self) -> Solver<'a> {
        let geo: &'a Geometry = self.geo;
        match self.closed() {
            Some(forms) => Box::new(ClosedSolver::new(forms, &geo.a)),
            None => Box::new(KktSolver::new(&geo.g, &geo.a, geo.metric_invertible)),
        }
    }

    fn block(
        kind: BlockKind,
        inputs: Vec<InputGroup>,
        pb: PlanBuilder,
        outputs: Vec<Output>,
    ) -> Block {
        Block {
            kind,
            inputs,
            plan: Plan {
                steps: pb.steps,
                straight_solves: pb.straight_solves,
            },
            outputs,
        }
    }

    /// Build every block this system supports, in [`BlockKind::ALL`] order, around the `rhs`
    /// block already built on this route (the route choice builds it to cost it).
    ///
    /// With [`Self::shared`], the blocks that solve on the route's primal solver call one
    /// `projection_factor` block for their factorisation; `rhs` keeps its own, solved with twice
    /// (the route choice costs it alone, and it is the simulator's inner loop).
    pub fn all(&mut self, rhs: Block, christoffel: bool) -> Vec<Block> {
        debug_assert_eq!(rhs.kind, BlockKind::Rhs);
        let mut blocks = vec![self.metric()];
        if christoffel {
            blocks.push(self.christoffel());
        }
        blocks.extend([
            self.coriolis(),
            self.constraints(),
            self.constraint_rate(),
            self.morse_differential(),
            self.projections(),
        ]);
        blocks.extend(self.shared.map(|s| s.block.clone()));
        blocks.push(self.projected_gradient());
        if self.geo.metric_invertible {
            blocks.push(self.nabla_projection());
        }
        let pid = self.pid();
        let projected = blocks
            .iter()
            .find(|b| b.kind == BlockKind::ProjectedGradient)
            .expect("built above")
            .clone();
        blocks.push(self.constraint_force());
        let lyapunov = self.lyapunov(&projected);
        let lyapunov_rate = self.lyapunov_rate(&rhs);
        let observe = self.observe(&pid);
        blocks.extend([
            pid,
            self.integral(),
            rhs,
            self.energy(),
            self.morse(),
            lyapunov,
            lyapunov_rate,
            observe,
            self.plant(),
        ]);
        if self.geo.b.rows > 0 {
            blocks.push(self.actuation());
        }
        blocks.push(self.controller_step());
        if let Some(tr) = self.tracking {
            blocks.push(Self::reference(tr));
        }
        blocks
    }

    /// `g_r(t)` in the state's configuration layout and `ζ_r(t)`, for output and plots.
    pub fn reference(tr: &Tracking) -> Block {
        let config: Vec<Id> = tr.motion.config.iter().flatten().copied().collect();
        let velocity = tr.motion.velocity.clone();
        Self::block(
            BlockKind::Reference,
            vec![Params, Time],
            PlanBuilder::new("reference"),
            vec![
                out("g_r", config.len(), 1, config),
                out("zeta_r", velocity.len(), 1, velocity),
            ],
        )
    }

    pub fn metric(&mut self) -> Block {
        let n = self.n();
        let g = self.geo.g.data.clone();
        Self::block(
            BlockKind::Metric,
            vec![Config, Params],
            PlanBuilder::new("metric"),
            vec![out("G", n, n, g)],
        )
    }

    pub fn christoffel(&mut self) -> Block {
        let n = self.n();
        let gam = christoffel::christoffel_symbols(self.ctx, self.frame, &self.geo.g);
        Self::block(
            BlockKind::Christoffel,
            vec![Config, Params],
            PlanBuilder::new("christoffel"),
            vec![out("Gamma", n * n, n, gam)],
        )
    }

    pub fn coriolis(&mut self) -> Block {
        let n = self.n();
        let v = &self.syms.velocity;
        let c = christoffel::contraction(self.ctx, self.frame, &self.geo.g, v, v);
        Self::block(
            BlockKind::Coriolis,
            vec![Config, Velocity, Params],
            PlanBuilder::new("coriolis"),
            vec![out("Gamma_vv", n, 1, c)],
        )
    }

    pub fn constraints(&mut self) -> Block {
        let (n, m) = (self.n(), self.m());
        Self::block(
            BlockKind::Constraints,
            vec![Config, Params],
            PlanBuilder::new("constraints"),
            vec![out("A", m, n, self.geo.a.data.clone())],
        )
    }

    fn rate(&mut self) -> Mat {
        let v = &self.syms.velocity;
        self.frame.along_matrix(self.ctx, &self.geo.a, v)
    }

    pub fn constraint_rate(&mut self) -> Block {
        let (n, m) = (self.n(), self.m());
        let r = self.rate();
        Self::block(
            BlockKind::ConstraintRate,
            vec![Config, Velocity, Params],
            PlanBuilder::new("constraint_rate"),
            vec![out("XvA", m, n, r.data)],
        )
    }

    pub fn morse_differential(&mut self) -> Block {
        let n = self.n();
        Self::block(
            BlockKind::MorseDifferential,
            self.timed(vec![Config, Params]),
            PlanBuilder::new("morse_differential"),
            vec![out("dV", n, 1, self.geo.dv.clone())],
        )
    }

    /// `P_{D*⊥}` in the closed route: `Aᵀ S⁻¹ A G⁻¹` (reads like the paper's matrices).
    fn closed_perp(&mut self, forms: &ClosedForms) -> Mat {
        let a = &self.geo.a;
        let at = a.transpose();
        let t = at.mul(self.ctx, &forms.sinv);
        let t = t.mul(self.ctx, a);
        t.mul(self.ctx, &forms.ginv)
    }

    pub fn projections(&mut self) -> Block {
        let n = self.n();
        let mut pb = PlanBuilder::new("projections");
        let id = Mat::identity(self.ctx, n);
        let (pd, pds, perp) = match self.closed() {
            Some(forms) => {
                let perp = self.closed_perp(forms);
                let pds = id.sub(self.ctx, &perp);
                // P_D = I − G⁻¹ Aᵀ S⁻¹ A
                let gat = forms.ginv.mul(self.ctx, &self.geo.a.transpose());
                let t = gat.mul(self.ctx, &forms.sinv).mul(self.ctx, &self.geo.a);
                let pd = id.sub(self.ctx, &t);
                (pd, pds, perp)
            }
            None => {
                // P_{D*} = G U column by column (`U e_j` from one KKT solve each, `G` applied
                // as a dense product); P_D = U G = (G U)ᵀ as `U` and `G` are symmetric.
                let g = pb.matrix(self.ctx, "metric_matrix", &self.geo.g);
                let mut full = self.full_solver();
                let cols: Vec<Vec<Id>> = (0..n)
                    .map(|j| {
                        let e = unit(self.ctx, n, j);
                        let (u, _) = full.kkt(self.ctx, &mut pb, "kinv", &e, None);
                        pb.apply(self.ctx, g, false, "p_dstar_col", &u)
                    })
                    .collect();
                let pds = Mat::from_fn(n, n, |i, j| cols[j][i]);
                let pd = pds.transpose();
                let perp = id.sub(self.ctx, &pds);
                (pd, pds, perp)
            }
        };
        Self::block(
            BlockKind::Projections,
            vec![Config, Params],
            pb,
            vec![
                out("P_D", n, n, pd.data),
                out("P_Dstar", n, n, pds.data),
                out("P_Dstar_perp", n, n, perp.data),
            ],
        )
    }

    /// `(P_D grad V, P_{D*} dV)`.
    fn projected(
        &mut self,
        pb: &mut PlanBuilder,
        solver: &mut Solver,
        g: &[Id],
        label: &str,
    ) -> (Vec<Id>, Vec<Id>) {
        let u = solver.primal(self.ctx, pb, label, g, None);
        let gu = self.metric_of(pb, solver, &u, label);
        (u, gu)
    }

    pub fn projected_gradient(&mut self) -> Block {
        let n = self.n();
        let mut pb = PlanBuilder::new("projected_gradient");
        let mut solver = self.solver();
        let dv = self.geo.dv.clone();
        let (u, gu) = self.projected(&mut pb, &mut solver, &dv, "grad");
        Self::block(
            BlockKind::ProjectedGradient,
            self.timed(vec![Config, Params]),
            pb,
            vec![out("P_D_grad_V", n, 1, u), out("P_Dstar_dV", n, 1, gu)],
        )
    }

    /// `∇_v P_{D*⊥} = Ṫ − (C G⁻¹) T + T (C G⁻¹)` with `C[k] = Γ(v, e_k)`, `T = P_{D*⊥}`, in
    /// closed form (the numeric routes apply it to vectors: [`Self::nabla_perp_apply`]).
    fn nabla_perp(&mut self, forms: &ClosedForms) -> (Mat, Mat) {
        let v = self.syms.velocity.clone();
        let t = self.closed_perp(forms);
        let tdot = self.frame.along_matrix(self.ctx, &t, &v);
        let c = christoffel::contraction_matrix(self.ctx, self.frame, &self.geo.g, &v);
        let cg = c.mul(self.ctx, &forms.ginv);
        let left = cg.mul(self.ctx, &t);
        let right = t.mul(self.ctx, &cg);
        let nab = tdot.sub(self.ctx, &left).add(self.ctx, &right);
        (t, nab)
    }

    /// `(∇_v P_{D*⊥}) y` on the numeric routes, from KKT solves and matrix–vector products only.
    ///
    /// With `K⁻¹ = [[U, Wᵀ], [W, X]]` (symmetric), `T = I − G U` and `C` the contraction matrix,
    /// expanding `Ṫ − C G⁻¹ T + T C G⁻¹` applied to `y` cancels the two `C G⁻¹ y` terms:
    /// `(∇_v P_{D*⊥}) y = Ṫ y + C U y − G U C G⁻¹ y`, and `U̇ = −(U Ġ U + U Ȧᵀ W + Wᵀ Ȧ U)` gives
    /// `Ṫ y = −Ġ U y + G u'` with `u'` the primal part of `K⁻¹ [Ġ U y + Ȧᵀ W y; Ȧ U y]`.
    /// Three solves and seven dense products per vector, where the explicit matrices would cost
    /// `O(n⁴)` symbolic terms (an `n = 15` trailer spent most of its generated lines on them).
    /// `ginv_y` is `G⁻¹ y`, which callers know (`v` for `y = G v`, a metric solve for `y = e_l`).
    fn nabla_perp_apply(
        &mut self,
        pb: &mut PlanBuilder,
        full: &mut Solver<'a>,
        mats: &NablaMatrices,
        y: &[Id],
        ginv_y: &[Id],
    ) -> Vec<Id> {
        let ctx = &mut *self.ctx;
        let (uy, wy) = full.kkt(ctx, pb, "kinv_y", y, None);
        let gdot_uy = pb.apply(ctx, mats.gdot, false, "gdot_uy", &uy);
        let adot_wy = pb.apply(ctx, mats.adot, true, "adot_wy", &wy);
        let r = vadd(ctx, &gdot_uy, &adot_wy);
        let h = pb.apply(ctx, mats.adot, false, "adot_uy", &uy);
        let (up, _) = full.kkt(ctx, pb, "udot_y", &r, Some(&h));
        let gup = pb.apply(ctx, mats.g, false, "g_udot_y", &up);
        let cuy = pb.apply(ctx, mats.c, false, "c_uy", &uy);
        let cgy = pb.apply(ctx, mats.c, false, "c_ginv_y", ginv_y);
        let (ucgy, _) = full.kkt(ctx, pb, "u_c_ginv_y", &cgy, None);
        let gucgy = pb.apply(ctx, mats.g, false, "g_u_c_ginv_y", &ucgy);
        let tdot_y = vsub(ctx, &gup, &gdot_uy);
        let s = vadd(ctx, &tdot_y, &cuy);
        vsub(ctx, &s, &gucgy)
    }

    /// Binds `G`, `Ġ = X_v G`, `Ȧ = X_v A` and `C` (rows `C[k] = Γ(v, e_k)`) for
    /// [`Self::nabla_perp_apply`].
    fn nabla_matrices(&mut self, pb: &mut PlanBuilder) -> NablaMatrices {
        let v = self.syms.velocity.clone();
        let gdot = self.frame.along_matrix(self.ctx, &self.geo.g, &v);
        let adot = self.rate();
        let c = christoffel::contraction_matrix(self.ctx, self.frame, &self.geo.g, &v);
        NablaMatrices {
            g: pb.matrix(self.ctx, "metric_matrix", &self.geo.g),
            gdot: pb.matrix(self.ctx, "metric_rate", &gdot),
            adot: pb.matrix(self.ctx, "constraint_rate", &adot),
            c: pb.matrix(self.ctx, "contraction", &c),
        }
    }

    pub fn nabla_projection(&mut self) -> Block {
        let n = self.n();
        let mut pb = PlanBuilder::new("nabla_projection");
        let nab = if let Some(forms) = self.closed() {
            self.nabla_perp(forms).1
        } else {
            // Column by column: `(∇_v P_{D*⊥}) e_l`, with `G⁻¹ e_l` from one metric factorisation.
            let ginv = metric_inverse(self.ctx, &mut pb, &self.geo.g, None);
            let mats = self.nabla_matrices(&mut pb);
            let mut full = self.full_solver();
            let cols: Vec<Vec<Id>> = (0..n)
                .map(|l| {
                    let e = unit(self.ctx, n, l);
                    let gi: Vec<Id> = (0..n).map(|i| ginv.get(i, l)).collect();
                    self.nabla_perp_apply(&mut pb, &mut full, &mats, &e, &gi)
                })
                .collect();
            Mat::from_fn(n, n, |i, j| cols[j][i])
        };
        Self::block(
            BlockKind::NablaProjection,
            vec![Config, Velocity, Params],
            pb,
            vec![out("nabla_P_Dstar_perp", n, n, nab.data)],
        )
    }

    pub fn constraint_force(&mut self) -> Block {
        let n = self.n();
        let mut pb = PlanBuilder::new("constraint_force");
        let v = self.syms.velocity.clone();
        let gamma = self.syms.covector.clone();
        let mut outputs = Vec::new();
        // Multiplier form: K [v̇; μ] = [γ − Γ(v,v); −(X_v A) v], γ_λ = −Aᵀμ.
        let cor = christoffel::contraction(self.ctx, self.frame, &self.geo.g, &v, &v);
        let rhs = vsub(self.ctx, &gamma, &cor);
        let rate = self.rate();
        let av = rate.mul_vec(self.ctx, &v);
        let h: Vec<Id> = av.iter().map(|&e| self.ctx.neg(e)).collect();
        let mut solver = self.solver();
        let vdot = solver.primal(self.ctx, &mut pb, "force", &rhs, Some(&h));
        // G v̇ + Aᵀμ = γ − Γ(v, v), so the multiplier force is γ_λ = −Aᵀμ = G v̇ − (γ − Γ(v, v)).
        let gvd = self.geo.g.mul_vec(self.ctx, &vdot);
        let mult = vsub(self.ctx, &gvd, &rhs);
        if self.geo.metric_invertible {
            // Paper form (eq. cf): γ_λ = −P_{D*⊥}γ − (∇_v P_{D*⊥}) G v.
            let gv = self.geo.g.mul_vec(self.ctx, &v);
            let (tg, ngv) = if let Some(forms) = self.closed() {
                let (t, nab) = self.nabla_perp(forms);
                (t.mul_vec(self.ctx, &gamma), nab.mul_vec(self.ctx, &gv))
            } else {
                // P_{D*⊥}γ = γ − G U γ; (∇_v P_{D*⊥}) applied to G v, whose G⁻¹-image is v.
                let mats = self.nabla_matrices(&mut pb);
                let mut full = self.full_solver();
                let (ug, _) = full.kkt(self.ctx, &mut pb, "u_gamma", &gamma, None);
                let gug = pb.apply(self.ctx, mats.g, false, "g_u_gamma", &ug);
                let tg = vsub(self.ctx, &gamma, &gug);
                let ngv = self.nabla_perp_apply(&mut pb, &mut full, &mats, &gv, &v);
                (tg, ngv)
            };
            let s = vadd(self.ctx, &tg, &ngv);
            let paper: Vec<Id> = s.iter().map(|&e| self.ctx.neg(e)).collect();
            outputs.push(out("paper", n, 1, paper));
        }
        outputs.push(out("multiplier", n, 1, mult));
        Self::block(
            BlockKind::ConstraintForce,
            vec![Config, Velocity, Params, Covector],
            pb,
            outputs,
        )
    }

    /// The PID covector `γ` (with potential compensation), given `P_{D*}(k_p dV − dU)` solved in `pb`.
    fn pid_law(&mut self, pb: &mut PlanBuilder, solver: &mut Solver) -> (Vec<Id>, Vec<Id>) {
        let z = self.syms.integral.clone();
        self.pid_law_at(pb, solver, (&z, "z"))
    }

    /// The PID covector with the integral error `z` given as expressions (`tag` names them on
    /// the recursive route).
    fn pid_law_at(
        &mut self,
        pb: &mut PlanBuilder,
        solver: &mut Solver,
        (z, tag): (&[Id], &str),
    ) -> (Vec<Id>, Vec<Id>) {
        let [kp, kd, ki] = self.syms.gains;
        let v = self.syms.velocity.clone();
        let dv = self.geo.dv.clone();
        let (_, pdv) = self.projected(pb, solver, &dv, "grad");
        let mut gamma = vscale(self.ctx, kp, &pdv);
        if let (Some(du), true) = (self.geo.du.clone(), self.geo.compensate_potential) {
            let (_, pdu) = self.projected(pb, solver, &du, "gradu");
            gamma = vsub(self.ctx, &gamma, &pdu);
        }
        if let Some(tr) = self.tracking {
            // γ = −k_p P_{D*} dV(E) − k_i G z + P_{D*}(G F_r − k_d G ζ_E): `G z` is in D* (z is
            // kept in D), `G ζ_E` and `G F_r` are not once `η_r ∉ D`, so they are projected.
            let gz = self.metric_of(pb, solver, z, tag);
            let kgz = vscale(self.ctx, ki, &gz);
            let ze = tr.velocity_error(self.ctx, &v);
            let gze = self.geo.g.mul_vec(self.ctx, &ze);
            let kgze = vscale(self.ctx, kd, &gze);
            let w = vsub(self.ctx, &tr.feedforward, &kgze);
            let (_, pw) = self.projected(pb, solver, &w, "feedforward");
            let s = vadd(self.ctx, &gamma, &kgz);
            let s: Vec<Id> = s.iter().map(|&e| self.ctx.neg(e)).collect();
            return (vadd(self.ctx, &s, &pw), pdv);
        }
        let gv = self.metric_of(pb, solver, &v, "v");
        let gz = self.metric_of(pb, solver, z, tag);
        let kgv = vscale(self.ctx, kd, &gv);
        let kgz = vscale(self.ctx, ki, &gz);
        let s = vadd(self.ctx, &gamma, &kgv);
        let s = vadd(self.ctx, &s, &kgz);
        let gamma = s.iter().map(|&e| self.ctx.neg(e)).collect();
        (gamma, pdv)
    }

    pub fn pid(&mut self) -> Block {
        let n = self.n();
        let mut pb = PlanBuilder::new("pid");
        let mut solver = self.solver();
        let (gamma, _) = self.pid_law(&mut pb, &mut solver);
        Self::block(
            BlockKind::Pid,
            self.timed(vec![Config, Velocity, Integral, Params, Gains]),
            pb,
            vec![out("gamma", n, 1, gamma)],
        )
    }

    /// `ż` from `K [ż; μ] = [P_{D*}dV − Γ(v, z); −(X_v A) z]`.
    fn integral_rate(&mut self, pb: &mut PlanBuilder, solver: &mut Solver, pdv: &[Id]) -> Vec<Id> {
        let z = self.syms.integral.clone();
        self.integral_rate_at(pb, solver, pdv, (&z, "z"))
    }

    /// `ż` with the integral error `z` given as expressions.
    fn integral_rate_at(
        &mut self,
        pb: &mut PlanBuilder,
        solver: &mut Solver,
        pdv: &[Id],
        z: (&[Id], &str),
    ) -> Vec<Id> {
        let v = self.syms.velocity.clone();
        let cor = self.coriolis_of(pb, solver, (&v, "v"), z);
        let rhs = vsub(self.ctx, pdv, &cor);
        let az = self.rate_of(pb, solver, z);
        let h: Vec<Id> = az.iter().map(|&e| self.ctx.neg(e)).collect();
        solver.primal(self.ctx, pb, "zdot", &rhs, Some(&h))
    }

    pub fn integral(&mut self) -> Block {
        let n = self.n();
        let mut pb = PlanBuilder::new("integral");
        let mut solver = self.solver();
        // P_{D*} dV and dV differ by a covector in D*⊥, which the multiplier absorbs.
        let dv = self.geo.dv.clone();
        let zdot = self.integral_rate(&mut pb, &mut solver, &dv);
        Self::block(
            BlockKind::Integral,
            self.timed(vec![Config, Velocity, Integral, Params]),
            pb,
            vec![out("z_dot", n, 1, zdot)],
        )
    }

    /// `v̇` of the plant under the applied covector `f`: `G v̇ + Γ(v,v) = f + Aᵀλ` with
    /// `A v̇ + (X_v A) v = 0` (one KKT solve; shared by the closed loop and the plant alone).
    fn plant_rate(&mut self, pb: &mut PlanBuilder, solver: &mut Solver, f: &[Id]) -> Vec<Id> {
        let v = self.syms.velocity.clone();
        let cor = self.coriolis_of(pb, solver, (&v, "v"), (&v, "v"));
        let f = vsub(self.ctx, f, &cor);
        let av = self.rate_of(pb, solver, (&v, "v"));
        let h: Vec<Id> = av.iter().map(|&e| self.ctx.neg(e)).collect();
        solver.primal(self.ctx, pb, "vdot", &f, Some(&h))
    }

    /// The closed loop inside a plan: `(v̇, ż)`.
    ///
    /// `v̇` and `ż` are the primal parts of KKT solves, which do not change when a covector in
    /// `D*⊥ = range Aᵀ` is added to the right-hand side (the multiplier absorbs it). So the
    /// projections `P_{D*}` in the PID law and in the integral law are left out here — exactly
    /// the same `v̇`, `ż`, one solve fewer: the plant sees `−k_p dV − k_d G v − k_i G z + d − dU`
    /// (`+ dU` back when the controller compensates the potential), the integrator `dV`.
    fn closed_loop(&mut self, pb: &mut PlanBuilder, solver: &mut Solver) -> (Vec<Id>, Vec<Id>) {
        let [kp, kd, ki] = self.syms.gains;
        let z = self.syms.integral.clone();
        let dv = self.geo.dv.clone();
        let ve = self.damped_velocity();
        let gv = self.metric_of(pb, solver, &ve, "v");
        let gz = self.metric_of(pb, solver, &z, "z");
        let mut f: Vec<Id> = (0..self.n())
            .map(|k| {
                // One flat sum, so a diagonal G⁻¹ distributes over its terms.
                let m1 = self.ctx.int(-1);
                let t = [
                    self.syms.disturbance[k],
                    self.ctx.mul(&[m1, kp, dv[k]]),
                    self.ctx.mul(&[m1, kd, gv[k]]),
                    self.ctx.mul(&[m1, ki, gz[k]]),
                ];
                self.ctx.add(&t)
            })
            .collect();
        if let (Some(du), false) = (self.geo.du.clone(), self.geo.compensate_potential) {
            f = vsub(self.ctx, &f, &du);
        }
        if let Some(tr) = self.tracking {
            // the feedforward `𝕀 F_r`; its projection is absorbed like the others'
            f = vadd(self.ctx, &f, &tr.feedforward);
        }
        let vdot = self.plant_rate(pb, solver, &f);
        let zdot = self.integral_rate(pb, solver, &dv);
        (vdot, zdot)
    }

    pub fn rhs(&mut self) -> Block {
        let n = self.n();
        let mut pb = PlanBuilder::new("rhs");
        let mut solver = self.solver();
        solver.name_terms();
        let (vdot, zdot) = self.closed_loop(&mut pb, &mut solver);
        let (vdot, zdot) = if pb.steps.is_empty() {
            // A purely symbolic right-hand side (closed route): keep the simplified normal form
            // when it costs fewer flops (it cancels the `m·(…/m)` the closed forms leave).
            let inputs = self.timed(vec![Config, Velocity, Integral, Params, Gains, Disturbance]);
            let syms: Vec<Id> = inputs
                .iter()
                .flat_map(|g| crate::model::input_symbols(self.syms, *g).iter().copied())
                .collect();
            let both: Vec<Id> = vdot.iter().chain(&zdot).copied().collect();
            // Bounded: a normal form that swells past the budget (a tracking reference's
            // derivatives, a long let chain) is not cheaper, and must not cost minutes.
            let simple = self
                .ctx
                .simplify_within(&both, crate::route::SIMPLIFY_BUDGET);
            let cost = |ctx: &Ctx, e: &[Id]| {
                Program::new(ctx, &syms, e)
                    .map(|p| p.flops().total())
                    .unwrap_or(u32::MAX)
            };
            let chosen = match simple {
                Some(simple) if cost(self.ctx, &simple) < cost(self.ctx, &both) => simple,
                _ => both,
            };
            let n = vdot.len();
            (chosen[..n].to_vec(), chosen[n..].to_vec())
        } else {
            (vdot, zdot)
        };
        Self::block(
            BlockKind::Rhs,
            self.timed(vec![Config, Velocity, Integral, Params, Gains, Disturbance]),
            pb,
            vec![out("v_dot", n, 1, vdot), out("z_dot", n, 1, zdot)],
        )
    }

    fn kinetic(&mut self) -> Id {
        let v = self.syms.velocity.clone();
        let gv = self.geo.g.mul_vec(self.ctx, &v);
        let vgv = matrix::dot(self.ctx, &v, &gv);
        let h = matrix::half(self.ctx);
        self.ctx.mul2(h, vgv)
    }

    pub fn energy(&mut self) -> Block {
        let k = self.kinetic();
        let p = self.geo.potential.unwrap_or_else(|| self.ctx.zero());
        Self::block(
            BlockKind::Energy,
            vec![Config, Velocity, Params],
            PlanBuilder::new("energy"),
            vec![scalar("kinetic", k), scalar("potential", p)],
        )
    }

    pub fn morse(&mut self) -> Block {
        Self::block(
            BlockKind::Morse,
            self.timed(vec![Config, Params]),
            PlanBuilder::new("morse"),
            vec![scalar("V", self.geo.morse)],
        )
    }

    /// `W` (eq. `Wdef`) from `P_{D*} dV`.
    fn lyapunov_from(&mut self, pb: &mut PlanBuilder, solver: &mut Solver, pdv: &[Id]) -> Id {
        let v = self.damped_velocity();
        let z = self.syms.integral.clone();
        let [kp, _, _] = self.syms.gains;
        let [alpha, beta, gamma, sigma] = self.syms.lyapunov;
        let gv = self.metric_of(pb, solver, &v, "v");
        let gz = self.metric_of(pb, solver, &z, "z");
        let vv = matrix::dot(self.ctx, &v, &gv);
        let zz = matrix::dot(self.ctx, &z, &gz);
        let gradv = matrix::dot(self.ctx, pdv, &v); // ⟨P_D grad V, v⟩ = (P_{D*} dV)·v
        let zv = matrix::dot(self.ctx, &z, &gv);
        let gradz = matrix::dot(self.ctx, pdv, &z);
        let h = matrix::half(self.ctx);
        let t1 = self.ctx.mul2(kp, self.geo.morse);
        let t2 = self.ctx.mul2(h, vv);
        let t3 = self.ctx.mul(&[h, gamma, zz]);
        let t4 = self.ctx.mul2(alpha, gradv);
        let t5 = self.ctx.mul2(beta, zv);
        let t6 = self.ctx.mul2(sigma, gradz);
        self.ctx.add(&[t1, t2, t3, t4, t5, t6])
    }

    /// `W`, with `P_{D*} dV` from the `projected_gradient` block.
    pub fn lyapunov(&mut self, projected_gradient: &Block) -> Block {
        let n = self.n();
        let mut pb = PlanBuilder::new("lyapunov");
        let pg = pb.call(self.ctx, projected_gradient);
        let mut solver = self.solver();
        let w = self.lyapunov_from(&mut pb, &mut solver, &pg[n..]);
        Self::block(
            BlockKind::Lyapunov,
            self.timed(vec![Config, Velocity, Integral, Params, Gains, Lyapunov]),
            pb,
            vec![scalar("W", w)],
        )
    }

    /// `dW/dt` along the closed loop, exactly: forward-mode through the plan's solves, with
    /// `(v̇, ż)` from the `rhs` block.
    pub fn lyapunov_rate(&mut self, rhs: &Block) -> Block {
        let n = self.n();
        let mut pb = PlanBuilder::new("lyapunov_rate");
        let closed_loop = pb.call(self.ctx, rhs);
        let (vdot, zdot) = (closed_loop[..n].to_vec(), closed_loop[n..].to_vec());
        let dv = self.geo.dv.clone();
        // The full KKT system even on the elimination routes: forward mode through its one
        // numeric solve is one more solve, through the reduced route's straight-line solves
        // (or the recursive route's substitutions) it is the derivative of every entry, which
        // measured larger (N = 12 trailers: 6328 lines against 3373).
        let mut full = self.full_solver();
        let (_, pdv) = self.projected(&mut pb, &mut full, &dv, "grad");
        let w = self.lyapunov_from(&mut pb, &mut full, &pdv);
        let v = self.syms.velocity.clone();
        let mut field = self.frame.field_of(self.ctx, &v);
        field.extend(v.iter().copied().zip(vdot));
        field.extend(self.syms.integral.iter().copied().zip(zdot));
        if let Some(tr) = self.tracking {
            field.push((tr.time, self.ctx.one()));
        }
        let wdot = tangent::time_derivative(self.ctx, &mut pb, w, &field);
        Self::block(
            BlockKind::LyapunovRate,
            self.timed(vec![
                Config,
                Velocity,
                Integral,
                Params,
                Gains,
                Disturbance,
                Lyapunov,
            ]),
            pb,
            vec![scalar("W_dot", wdot), scalar("W", w)],
        )
    }

    /// Diagnostics, with the control `γ` from the `pid` block.
    pub fn observe(&mut self, pid: &Block) -> Block {
        let (n, m) = (self.n(), self.m());
        let mut pb = PlanBuilder::new("observe");
        let gamma = pb.call(self.ctx, pid);
        let k = self.kinetic();
        let a = self.geo.a.clone();
        let av = a.mul_vec(self.ctx, &self.syms.velocity);
        let az = a.mul_vec(self.ctx, &self.syms.integral);
        Self::block(
            BlockKind::Observe,
            self.timed(vec![Config, Velocity, Integral, Params, Gains]),
            pb,
            vec![
                scalar("V", self.geo.morse),
                scalar("kinetic", k),
                out("gamma", n, 1, gamma),
                out("Av", m, 1, av),
                out("Az", m, 1, az),
            ],
        )
    }
}

/// The actuator map and the sampled-data controller (issue 11): built from the same solvers as
/// the blocks above, so tapes, forward mode and the emitter handle them unchanged.
impl<'a> Builder<'a> {
    /// `u` for a control covector `γ` (expressions), inside `pb`.
    ///
    /// Fully actuated (the inputs span `D*`): the minimum-`|u|` solution of
    /// `P_{D*}(Bᵀu) = P_{D*}γ`. `P_{D*}c = 0` exactly when `c ∈ range Aᵀ`, so the condition is
    /// `Bᵀu + Aᵀμ = γ` for some `μ`; minimising `½|u|²` under it gives `u = B y` with
    /// `[[BᵀB, Aᵀ], [A, 0]] [y; μ] = [γ; 0]`, a KKT system that is invertible exactly when
    /// `BᵀB` is positive definite on `D` — when the inputs span `D*`. One LU of size `n + m`,
    /// redundant inputs included.
    ///
    /// Under-actuated (`option actuation = partial;`): the least-squares `u` minimising the
    /// residual `r = P_{D*}(Bᵀu − γ)` in the metric's norm on `D*`, `|r|² = ⟨U r, G U r⟩ = rᵀ U r`
    /// (`U` the primal KKT map, so `U r` is the velocity change the residual force would
    /// produce: the norm is the kinetic energy of the unreached part, coordinate-free). The
    /// normal equations are `(B U Bᵀ) u = B U γ`, a `k × k` solve (unique when the inputs are
    /// independent on `D`, which the check ensures).
    fn actuation_map(&mut self, pb: &mut PlanBuilder, gamma: &[Id]) -> Vec<Id> {
        let (n, m, k) = (self.n(), self.m(), self.geo.b.rows);
        let b = self.geo.b.clone();
        if self.geo.fully_actuated {
            let btb = b.transpose().mul(self.ctx, &b);
            let zero = self.ctx.zero();
            let dim = n + m;
            let entries: Vec<Id> = (0..dim * dim)
                .map(|e| {
                    let (i, j) = (e / dim, e % dim);
                    match (i < n, j < n) {
                        (true, true) => btb.get(i, j),
                        (true, false) => self.geo.a.get(j - n, i),
                        (false, true) => self.geo.a.get(i - n, j),
                        (false, false) => zero,
                    }
                })
                .collect();
            let f = pb.factor(self.ctx, "actuation_kkt", "actuation KKT", dim, &entries);
            let mut rhs = gamma.to_vec();
            rhs.extend((0..m).map(|_| zero));
            let x = pb.solve(self.ctx, f, "actuation_y", &rhs);
            b.mul_vec(self.ctx, &x[..n])
        } else {
            let mut solver = self.solver();
            let ug = solver.primal(self.ctx, pb, "u_gamma_act", gamma, None);
            let ub: Vec<Vec<Id>> = (0..k)
                .map(|i| {
                    let bi: Vec<Id> = (0..n).map(|c| b.get(i, c)).collect();
                    solver.primal(self.ctx, pb, "u_input", &bi, None)
                })
                .collect();
            let row = |ctx: &mut Ctx, i: usize, w: &[Id]| {
                let bi: Vec<Id> = (0..n).map(|c| b.get(i, c)).collect();
                matrix::dot(ctx, &bi, w)
            };
            let mut entries = Vec::with_capacity(k * k);
            for i in 0..k {
                for ubj in &ub {
                    entries.push(row(self.ctx, i, ubj));
                }
            }
            let f = pb.factor(
                self.ctx,
                "actuation_normal",
                "actuation normal-equations",
                k,
                &entries,
            );
            let rhs: Vec<Id> = (0..k).map(|i| row(self.ctx, i, &ug)).collect();
            pb.solve(self.ctx, f, "actuation_u", &rhs)
        }
    }

    pub fn actuation(&mut self) -> Block {
        let k = self.geo.b.rows;
        let mut pb = PlanBuilder::new("actuation");
        let gamma = self.syms.covector.clone();
        let u = self.actuation_map(&mut pb, &gamma);
        Self::block(
            BlockKind::Actuation,
            vec![Config, Params, Covector],
            pb,
            vec![out("u", k, 1, u)],
        )
    }

    /// The plant alone: `G v̇ + Γ(v, v) = γ + Bᵀu + d − dU + Aᵀλ`, `A v̇ + (X_v A) v = 0`.
    pub fn plant(&mut self) -> Block {
        let n = self.n();
        let k = self.geo.b.rows;
        let mut pb = PlanBuilder::new("plant");
        let mut solver = self.solver();
        let mut f = vadd(self.ctx, &self.syms.covector, &self.syms.disturbance);
        if k > 0 {
            let bu = self.geo.b.tr_mul_vec(self.ctx, &self.syms.actuators);
            f = vadd(self.ctx, &f, &bu);
        }
        if let Some(du) = self.geo.du.clone() {
            f = vsub(self.ctx, &f, &du);
        }
        let vdot = self.plant_rate(&mut pb, &mut solver, &f);
        let mut inputs = vec![Config, Velocity, Params, Disturbance, Covector];
        if k > 0 {
            inputs.push(Actuators);
        }
        Self::block(BlockKind::Plant, inputs, pb, vec![out("v_dot", n, 1, vdot)])
    }

    /// One sample of the controller at the measured `(q, v)` with the held integral error `z`.
    ///
    /// `z` was advanced at the previous configuration, so it first goes back into `D(q)` by the
    /// `G`-orthogonal projection `z_p = P_D z` (the primal part of `K [z_p; μ] = [G z; 0]`); then
    /// `γ = PID(q, v, z_p)` and `z_next = z_p + h·ż(q, v, z_p)`, explicit Euler — first order,
    /// like the zero-order hold of `γ` itself.
    pub fn controller_step(&mut self) -> Block {
        let n = self.n();
        let k = self.geo.b.rows;
        let mut pb = PlanBuilder::new("controller_step");
        let mut solver = self.solver();
        let z = self.syms.integral.clone();
        let gz = self.metric_of(&mut pb, &mut solver, &z, "z");
        let zp = solver.primal(self.ctx, &mut pb, "z_projected", &gz, None);
        let zp = pb.compute(self.ctx, "z_p", &zp);
        let (gamma, _) = self.pid_law_at(&mut pb, &mut solver, (&zp, "zp"));
        let dv = self.geo.dv.clone();
        let zdot = self.integral_rate_at(&mut pb, &mut solver, &dv, (&zp, "zp"));
        let h = self.syms.sample_period[0];
        let hz = vscale(self.ctx, h, &zdot);
        let z_next = vadd(self.ctx, &zp, &hz);
        let mut outputs = vec![out("gamma", n, 1, gamma.clone())];
        if k > 0 {
            let gamma = pb.compute(self.ctx, "gamma", &gamma);
            let u = self.actuation_map(&mut pb, &gamma);
            outputs.push(out("u", k, 1, u));
        }
        outputs.push(out("z_next", n, 1, z_next));
        Self::block(
            BlockKind::ControllerStep,
            self.timed(vec![
                Config,
                Velocity,
                Integral,
                Params,
                Gains,
                SamplePeriod,
            ]),
            pb,
            outputs,
        )
    }
}
