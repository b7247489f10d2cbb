//! The recursive route: `G`, `A`, `Γ` and `X_v A` applied through the rates of the spec's
//! `let`s ([`LetRates`]) instead of as matrices, so the closed loop of a chain of bodies costs
//! time linear in its length.
//!
//! In coordinates `G` and `A` of a chain are dense (`(N + 3)²` entries for the N-trailer) and
//! every product with them is `O(N²)`. Through the rates `y = (v, W)` they are short recursions:
//!
//! - `G u = Jᵀ H J u` with `J u = (u, W^u)`: a forward pass for the rates at `u`
//!   (`W^u_l = Σ c u + Σ b W^u`), the Hessian `H` of `T₀` (a few terms per body), and a reverse
//!   pass accumulating the adjoints `W̄_l` (suffix sums along the chain);
//! - `A u`: each one-form is a short linear form in `y`;
//! - derivatives along the configuration (`(D_v G) w`, `(X_v A) w`) by forward mode through the
//!   plan's auxiliaries (each auxiliary's tangent is one more auxiliary), and `∇_q(vᵀ G w)` by
//!   reverse mode through the rates, whose adjoints are those the reverse passes of `G v` and
//!   `G w` already made; then `Γ(v, w) = ½((D_v G) w + (D_w G) v − ∇_q(vᵀ G w))` (the
//!   coordinate frame's lowered Christoffel symbols contracted, never formed). `v`, `w` are held
//!   fixed along the configuration: inputs, or values the plan made opaque (`z_p`);
//! - the elimination of the constant-pivot rows ([`Elimination`]) as forward substitution with
//!   these operators: the basis columns `E` and the particular solution `F h` in `O(N)` each.
//!
//! Every quantity is an auxiliary of the plan ([`PlanBuilder::compute`]) named after the `let`
//! and the vector it is taken at (`dp3x_v`: `dot(p3x)` at the velocity), so generated code reads
//! as the recursion it is.

use crate::ldl::STRAIGHT_LINE_MAX;
use crate::let_rates::LetRates;
use crate::matrix::Mat;
use crate::route::{Elimination, Factorisation, PlanBuilder, SharedFactor, kkt_entries};
use nhpid_sym::{Ctx, HashMap, Id};

/// The operators of one plan (auxiliaries are the plan's).
pub struct Recursion<'a> {
    lr: &'a LetRates,
    /// The frame velocities each rate reads (through earlier rates too).
    deps: Vec<Vec<bool>>,
    /// The coordinate of each frame index (the frame is the coordinate frame).
    coord_index: HashMap<Id, usize>,
    /// The frame velocities' names, for the eliminated velocities' labels.
    names: &'a [String],
    /// The auxiliaries made here: symbol → (value, label).
    defs: HashMap<Id, (Id, String)>,
    /// `W^u_l` by `(l, u restricted to what W_l reads)`.
    instances: HashMap<(usize, Vec<Id>), Id>,
    /// Directions `q̇` of the tangents, with their tags.
    directions: Vec<(Vec<Id>, String)>,
    tangents: HashMap<(Id, usize), Id>,
    /// `G u` by `u`, made once per plan, with the rates' adjoints `W̄` of its reverse pass.
    metrics: HashMap<Vec<Id>, (Vec<Id>, Vec<Id>)>,
}

impl<'a> Recursion<'a> {
    pub fn new(lr: &'a LetRates) -> Recursion<'a> {
        Recursion {
            lr,
            deps: lr.dependencies(),
            coord_index: lr.coords.iter().enumerate().map(|(k, &s)| (s, k)).collect(),
            names: &lr.names,
            defs: HashMap::default(),
            instances: HashMap::default(),
            directions: Vec::new(),
            tangents: HashMap::default(),
            metrics: HashMap::default(),
        }
    }

    /// `e` as an auxiliary of the plan (a constant or a lone symbol stays as it is).
    fn name(&mut self, ctx: &mut Ctx, pb: &mut PlanBuilder, label: &str, e: Id) -> Id {
        if ctx.is_const(e) || matches!(ctx.node(e), nhpid_sym::Node::Sym { .. }) {
            return e;
        }
        let s = pb.compute(ctx, label, &[e])[0];
        self.defs.insert(s, (e, label.to_string()));
        s
    }

    fn is_zero(ctx: &Ctx, e: Id) -> bool {
        ctx.as_rational(e).is_some_and(|r| r.is_zero())
    }

    /// `Σ c_b y_b` of a linear form at the stacked `y`.
    fn form_at(ctx: &mut Ctx, form: &[(usize, Id)], y: &dyn Fn(usize) -> Id) -> Id {
        let pairs: Vec<(Id, Id)> = form.iter().map(|&(b, c)| (c, y(b))).collect();
        weighted_sum(ctx, &pairs)
    }

    /// Entry `b` of `y = (u, W^u)`: a frame component, or a rate at `u`.
    fn stacked_entry(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        b: usize,
        u: &[Id],
        tag: &str,
    ) -> Id {
        let n = self.lr.n;
        if b < n {
            u[b]
        } else {
            self.rate_at(ctx, pb, b - n, u, tag)
        }
    }

    /// A linear form of the rates at `u`.
    fn linear_at(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        form: &[(usize, Id)],
        u: &[Id],
        tag: &str,
    ) -> Id {
        let pairs: Vec<(Id, Id)> = form
            .iter()
            .map(|&(b, c)| (c, self.stacked_entry(ctx, pb, b, u, tag)))
            .collect();
        weighted_sum(ctx, &pairs)
    }

    /// The rate `W_l` at the frame vector `u` (memoised on the part of `u` it reads).
    fn rate_at(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        l: usize,
        u: &[Id],
        tag: &str,
    ) -> Id {
        let zero = ctx.zero();
        let key: Vec<Id> = u
            .iter()
            .zip(&self.deps[l])
            .map(|(&x, &d)| if d { x } else { zero })
            .collect();
        if let Some(&w) = self.instances.get(&(l, key.clone())) {
            return w;
        }
        let lr = self.lr;
        let e = self.linear_at(ctx, pb, &lr.rates[l].form, u, tag);
        let label = format!("d{}_{tag}", self.lr.rates[l].name);
        let w = self.name(ctx, pb, &label, e);
        self.instances.insert((l, key), w);
        w
    }

    /// `y = (u, W^u)`.
    fn stacked(&mut self, ctx: &mut Ctx, pb: &mut PlanBuilder, u: &[Id], tag: &str) -> Vec<Id> {
        let mut y = u.to_vec();
        for l in 0..self.lr.rates.len() {
            y.push(self.rate_at(ctx, pb, l, u, tag));
        }
        y
    }

    /// `G u` (made once per `u`; `tag` names its auxiliaries).
    pub fn metric(&mut self, ctx: &mut Ctx, pb: &mut PlanBuilder, u: &[Id], tag: &str) -> Vec<Id> {
        self.metric_with_adjoints(ctx, pb, u, tag).0
    }

    /// `G u` and the adjoints `W̄` of the rates (zero where the reverse pass had nothing).
    fn metric_with_adjoints(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        u: &[Id],
        tag: &str,
    ) -> (Vec<Id>, Vec<Id>) {
        if let Some(found) = self.metrics.get(u) {
            return found.clone();
        }
        let (gu, adjoints) = self.metric_new(ctx, pb, u, tag);
        let gu: Vec<Id> = gu
            .iter()
            .enumerate()
            .map(|(k, &e)| self.name(ctx, pb, &format!("g{tag}{k}"), e))
            .collect();
        self.metrics
            .insert(u.to_vec(), (gu.clone(), adjoints.clone()));
        (gu, adjoints)
    }

    fn metric_new(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        u: &[Id],
        tag: &str,
    ) -> (Vec<Id>, Vec<Id>) {
        let lr = self.lr;
        let n = lr.n;
        let y = self.stacked(ctx, pb, u, tag);
        // ȳ = H y, then the adjoints of the rates in reverse order, then Jᵀ ȳ.
        let ybar: Vec<Id> = (0..y.len())
            .map(|a| Self::form_at(ctx, &lr.hessian[a], &|b| y[b]))
            .collect();
        let k = lr.rates.len();
        let mut acc: Vec<Vec<Id>> = (0..n + k).map(|a| vec![ybar[a]]).collect();
        let mut adjoints = vec![ctx.zero(); k];
        for l in (0..k).rev() {
            let total = ctx.add(&acc[n + l]);
            if Self::is_zero(ctx, total) {
                continue;
            }
            let label = format!("adj{}_{tag}", lr.rates[l].name);
            let adj = self.name(ctx, pb, &label, total);
            adjoints[l] = adj;
            for &(b, c) in &lr.rates[l].form {
                let t = ctx.mul2(c, adj);
                acc[b].push(t);
            }
        }
        let gu = acc[..n].iter().map(|ts| ctx.add(ts)).collect();
        (gu, adjoints)
    }

    /// `A_i u`, one-form `i` at `u`.
    pub fn constraint(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        i: usize,
        u: &[Id],
        tag: &str,
    ) -> Id {
        let lr = self.lr;
        self.linear_at(ctx, pb, &lr.constraints[i], u, tag)
    }

    /// The vectors of `Γ` and `X_v A` are held fixed along the configuration (the formulas
    /// differentiate `G` and `A` only): none of their entries may read an auxiliary made here
    /// (a basis column or a particular solution depends on `q`). A caller with such a vector
    /// binds it first (`PlanBuilder::compute`, as the controller step does with `z_p`).
    fn assert_held_fixed(&self, ctx: &Ctx, vectors: &[&[Id]]) {
        for &e in vectors.iter().flat_map(|v| v.iter()) {
            assert!(
                ctx.symbols_in(e).iter().all(|s| !self.defs.contains_key(s)),
                "the vectors of Γ and X_v A are held fixed along the configuration"
            );
        }
    }

    /// The index of the direction `q̇ = dq` of tangents (`tag` names them), registered once.
    fn direction(&mut self, dq: &[Id], tag: &str) -> usize {
        if let Some(d) = self.directions.iter().position(|(x, _)| x == dq) {
            return d;
        }
        self.directions.push((dq.to_vec(), tag.to_string()));
        self.directions.len() - 1
    }

    /// The derivative of `e` along the configuration direction `dir` (inputs other than the
    /// configuration held fixed), through the auxiliaries made here.
    pub fn tangent(&mut self, ctx: &mut Ctx, pb: &mut PlanBuilder, e: Id, dir: usize) -> Id {
        let mut terms = Vec::new();
        for s in ctx.symbols_in(e) {
            let ds = if let Some(&k) = self.coord_index.get(&s) {
                self.directions[dir].0[k]
            } else if self.defs.contains_key(&s) {
                self.tangent_aux(ctx, pb, s, dir)
            } else {
                continue;
            };
            if Self::is_zero(ctx, ds) {
                continue;
            }
            let d = ctx.diff(e, s);
            if !Self::is_zero(ctx, d) {
                terms.push(ctx.mul2(d, ds));
            }
        }
        ctx.add(&terms)
    }

    fn tangent_aux(&mut self, ctx: &mut Ctx, pb: &mut PlanBuilder, s: Id, dir: usize) -> Id {
        if let Some(&t) = self.tangents.get(&(s, dir)) {
            return t;
        }
        let (def, label) = self.defs[&s].clone();
        let t = self.tangent(ctx, pb, def, dir);
        let label = format!("{label}_t{}", self.directions[dir].1);
        let t = self.name(ctx, pb, &label, t);
        self.tangents.insert((s, dir), t);
        t
    }

    /// `∇_q(vᵀ G w)` with `v`, `w` held fixed, from `vᵀGw = (y^v)ᵀ H y^w` (`y^u = (u, W^u)`).
    ///
    /// Reverse mode through the rates needs the adjoint of each `W^v_l`, which is
    /// `(H y^w)_l + Σ_k W̄_k c_kl` — exactly the adjoint `W̄^w_l` of the reverse pass of `G w`
    /// (and `W̄^v` for `W^w`), already made. So the gradient is the derivative of `H` and of
    /// the rates' coefficients only: `Σ ∂H_ab y^v_a y^w_b + Σ_l W̄^w_l Σ_b ∂c_lb y^v_b + Σ_l
    /// W̄^v_l Σ_b ∂c_lb y^w_b`, no new pass.
    fn bilinear_gradient(
        &self,
        ctx: &mut Ctx,
        (yv, adj_v): (&[Id], &[Id]),
        (yw, adj_w): (&[Id], &[Id]),
    ) -> Vec<Id> {
        let lr = self.lr;
        let n = lr.n;
        let mut grad: Vec<Vec<Id>> = vec![Vec::new(); n];
        let add = |ctx: &mut Ctx, coef: Id, weight: &[Id], grad: &mut Vec<Vec<Id>>| {
            for x in ctx.symbols_in(coef) {
                let Some(&k) = self.coord_index.get(&x) else {
                    continue;
                };
                let d = ctx.diff(coef, x);
                if !Self::is_zero(ctx, d) {
                    let mut f = weight.to_vec();
                    f.push(d);
                    grad[k].push(ctx.mul(&f));
                }
            }
        };
        for (a, row) in lr.hessian.iter().enumerate() {
            if Self::is_zero(ctx, yv[a]) {
                continue;
            }
            for &(b, h) in row {
                if !Self::is_zero(ctx, yw[b]) && !ctx.is_const(h) {
                    add(ctx, h, &[yv[a], yw[b]], &mut grad);
                }
            }
        }
        for (l, rate) in lr.rates.iter().enumerate() {
            for &(b, c) in &rate.form {
                if ctx.is_const(c) {
                    continue;
                }
                for (adj, y) in [(adj_w[l], yv[b]), (adj_v[l], yw[b])] {
                    if !Self::is_zero(ctx, adj) && !Self::is_zero(ctx, y) {
                        add(ctx, c, &[adj, y], &mut grad);
                    }
                }
            }
        }
        grad.iter().map(|ts| ctx.add(ts)).collect()
    }

    /// `Γ(v, w) = ½((D_v G) w + (D_w G) v − ∇_q(vᵀ G w))`, or `(D_v G) v − ½ ∇_q(vᵀ G v)` when
    /// `v` and `w` are the same vector (`tv`, `tw` name their auxiliaries).
    pub fn christoffel(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        (v, tv): (&[Id], &str),
        (w, tw): (&[Id], &str),
    ) -> Vec<Id> {
        self.assert_held_fixed(ctx, &[v, w]);
        let (gv, adj_v) = self.metric_with_adjoints(ctx, pb, v, tv);
        let (gw, adj_w) = self.metric_with_adjoints(ctx, pb, w, tw);
        let dv = self.direction(v, tv);
        let dw = self.direction(w, tw);
        let yv = self.stacked(ctx, pb, v, tv);
        let yw = self.stacked(ctx, pb, w, tw);
        let grad = self.bilinear_gradient(ctx, (&yv, &adj_v), (&yw, &adj_w));
        let half = ctx.num(nhpid_sym::Rational::new(1, 2).expect("nonzero denominator"));
        let n = self.lr.n;
        (0..n)
            .map(|k| {
                if dv == dw {
                    let d = self.tangent(ctx, pb, gv[k], dv);
                    let g = ctx.mul2(half, grad[k]);
                    ctx.sub(d, g)
                } else {
                    let a = self.tangent(ctx, pb, gw[k], dv);
                    let b = self.tangent(ctx, pb, gv[k], dw);
                    let sum = ctx.add2(a, b);
                    let diff = ctx.sub(sum, grad[k]);
                    ctx.mul2(half, diff)
                }
            })
            .collect()
    }

    /// `(X_v A) w`: the one-forms at `w` differentiated along `v` (`tv`, `tw` name the
    /// auxiliaries).
    pub fn constraint_rate(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        (v, tv): (&[Id], &str),
        (w, tag): (&[Id], &str),
    ) -> Vec<Id> {
        self.assert_held_fixed(ctx, &[v, w]);
        let dir = self.direction(v, tv);
        (0..self.lr.constraints.len())
            .map(|i| {
                let a = self.constraint(ctx, pb, i, w, tag);
                self.tangent(ctx, pb, a, dir)
            })
            .collect()
    }

    /// The solution `u` of the eliminated rows `A_R u = h_R` (one `h` per eliminated row, in
    /// order) with the free velocities set to `free` (`(index, value)`, the rest zero), by
    /// forward substitution through the constant pivots.
    fn substitute(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        elim: &Elimination,
        free: &[(usize, Id)],
        h: Option<&[Id]>,
        tag: &str,
    ) -> Vec<Id> {
        let mut u = vec![ctx.zero(); self.lr.n];
        for &(k, x) in free {
            u[k] = x;
        }
        for (r, (&i, &p)) in elim.eliminated.iter().zip(&elim.pivots).enumerate() {
            // u_p is still zero: `rest` is row i without its pivot's term.
            let rest = self.constraint(ctx, pb, i, &u, tag);
            let hi = h.map_or(ctx.zero(), |h| h[r]);
            let num = ctx.sub(hi, rest);
            let value = ctx.div(num, elim.divisors[r]);
            let label = format!("{tag}_{}", self.names[p]);
            u[p] = self.name(ctx, pb, &label, value);
        }
        u
    }
}

/// The reduced KKT solves of one plan on the recursive route: the basis columns `E` (one per
/// free velocity) and the factorisation of `[[EᵀGE, (A_S E)ᵀ], [A_S E, 0]]`, made once.
pub struct RecursiveSolver<'a> {
    pub elim: &'a Elimination,
    /// `G` is positive definite (small systems are factorised straight-line).
    pub definite: bool,
    /// The model's `projection_factor` block, whose factorisation the solves use (`None`: made
    /// in this plan).
    shared: Option<&'a SharedFactor>,
    columns: Option<Vec<Vec<Id>>>,
    factor: Option<Factorisation>,
}

/// The columns of `E`, one per free velocity (`1` there, `0` at the other free velocities, the
/// eliminated ones by forward substitution).
fn basis_columns(
    ctx: &mut Ctx,
    pb: &mut PlanBuilder,
    rec: &mut Recursion,
    elim: &Elimination,
) -> Vec<Vec<Id>> {
    elim.free_vars
        .iter()
        .map(|&j| {
            let one = ctx.one();
            let tag = format!("e{}", rec.names[j]);
            rec.substitute(ctx, pb, elim, &[(j, one)], None, &tag)
        })
        .collect()
}

/// The basis columns `E` of the eliminated rows (one per free velocity, by forward
/// substitution) and the row-major entries of the reduced KKT matrix
/// `[[EᵀGE, (A_S E)ᵀ], [A_S E, 0]]`.
pub fn reduced_system(
    ctx: &mut Ctx,
    pb: &mut PlanBuilder,
    rec: &mut Recursion,
    elim: &Elimination,
) -> (Vec<Vec<Id>>, Vec<Id>) {
    let cols = basis_columns(ctx, pb, rec, elim);
    let k = cols.len();
    let gcols: Vec<Vec<Id>> = cols
        .iter()
        .zip(&elim.free_vars)
        .map(|(c, &j)| {
            let tag = format!("e{}", rec.names[j]);
            rec.metric(ctx, pb, c, &tag)
        })
        .collect();
    // symmetric: each entry once
    let mut ghat = Mat::zeros(ctx, k, k);
    for (a, col) in cols.iter().enumerate() {
        for (b, gcol) in gcols.iter().enumerate().skip(a) {
            let e = dot(ctx, col, gcol);
            ghat.data[a * k + b] = e;
            ghat.data[b * k + a] = e;
        }
    }
    let s = elim.remaining.len();
    let mut ahat = Mat::zeros(ctx, s, k);
    for (r, &i) in elim.remaining.iter().enumerate() {
        for (b, (c, &j)) in cols.iter().zip(&elim.free_vars).enumerate() {
            let tag = format!("e{}", rec.names[j]);
            ahat.data[r * k + b] = rec.constraint(ctx, pb, i, c, &tag);
        }
    }
    let entries = kkt_entries(ctx, &ghat, &ahat);
    (cols, entries)
}

impl<'a> RecursiveSolver<'a> {
    pub fn new(
        elim: &'a Elimination,
        definite: bool,
        shared: Option<&'a SharedFactor>,
    ) -> RecursiveSolver<'a> {
        RecursiveSolver {
            elim,
            definite,
            shared,
            columns: None,
            factor: None,
        }
    }

    /// The primal part `u` of `[[G, Aᵀ], [A, 0]] [u; μ] = [g; h]` (`tag` names the particular
    /// solution's auxiliaries).
    pub fn primal(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        rec: &mut Recursion,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> Vec<Id> {
        let zeros = vec![ctx.zero(); self.elim.eliminated.len() + self.elim.remaining.len()];
        let h = h.unwrap_or(&zeros);
        let elim = self.elim;
        let n = g.len();
        if self.columns.is_none() {
            let dim = elim.free_vars.len() + elim.remaining.len();
            let (cols, factor) = match self.shared {
                // the columns only: the helper holds the factorisation
                Some(shared) => (
                    basis_columns(ctx, pb, rec, elim),
                    shared.factorisation(ctx, pb),
                ),
                None => {
                    let (cols, entries) = reduced_system(ctx, pb, rec, elim);
                    let f = Factorisation::new(
                        ctx,
                        pb,
                        "rkkt",
                        "reduced KKT",
                        dim,
                        &entries,
                        self.definite,
                        STRAIGHT_LINE_MAX,
                    );
                    (cols, f)
                }
            };
            self.factor = Some(factor);
            self.columns = Some(cols);
        }
        let cols = self.columns.clone().expect("just set");
        let hr: Vec<Id> = elim.eliminated.iter().map(|&i| h[i]).collect();
        let e0 = rec.substitute(ctx, pb, elim, &[], Some(&hr), label);
        let ge0 = rec.metric(ctx, pb, &e0, label);
        let gr = crate::matrix::vsub(ctx, g, &ge0);
        let mut rhs: Vec<Id> = cols.iter().map(|c| dot(ctx, c, &gr)).collect();
        for &i in &elim.remaining {
            let a = rec.constraint(ctx, pb, i, &e0, label);
            rhs.push(ctx.sub(h[i], a));
        }
        let x = self
            .factor
            .as_ref()
            .expect("just set")
            .solve(ctx, pb, label, &rhs);
        (0..n)
            .map(|r| {
                let mut terms = vec![e0[r]];
                for (c, &xj) in cols.iter().zip(&x) {
                    if !Recursion::is_zero(ctx, c[r]) {
                        terms.push(ctx.mul2(c[r], xj));
                    }
                }
                ctx.add(&terms)
            })
            .collect()
    }
}

/// `Σ a_i b_i`, skipping structural zeros.
fn dot(ctx: &mut Ctx, a: &[Id], b: &[Id]) -> Id {
    let pairs: Vec<(Id, Id)> = a.iter().copied().zip(b.iter().copied()).collect();
    weighted_sum(ctx, &pairs)
}

/// `Σ c y` over `(c, y)` pairs, a pair with a structural zero left out (no `0·y` node).
fn weighted_sum(ctx: &mut Ctx, pairs: &[(Id, Id)]) -> Id {
    let mut terms = Vec::with_capacity(pairs.len());
    for &(c, y) in pairs {
        if !Recursion::is_zero(ctx, c) && !Recursion::is_zero(ctx, y) {
            terms.push(ctx.mul2(c, y));
        }
    }
    ctx.add(&terms)
}
