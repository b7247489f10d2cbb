//! Blocks and plans: what the model hands to evaluators and emitters.
//!
//! A [`Block`] computes one paper quantity (the metric, a projection, the closed-loop right-hand
//! side, ...) from groups of inputs. Its [`Plan`] is a short sequence of [`Step`]s: symbolic
//! computations into auxiliary symbols, and fixed-size numeric factorisations and solves where a
//! closed form would swell. Outputs are expressions over the inputs and the auxiliary symbols.

use nhpid_sym::Id;

/// The groups of inputs a block may read, in the order evaluators pass them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum InputGroup {
    /// The configuration, in the runtime's layout (each factor's slots, in factor order).
    Config,
    /// Frame velocities `v`.
    Velocity,
    /// Integral error `z`.
    Integral,
    /// The spec's parameters.
    Params,
    /// `kp, kd, ki`.
    Gains,
    /// Constant disturbance covector.
    Disturbance,
    /// An applied covector `γ` (for the constraint-force block).
    Covector,
    /// `α, β, γ, σ` of the Lyapunov function.
    Lyapunov,
    /// The sample period `h` of the sampled-data controller (one scalar).
    SamplePeriod,
    /// Actuator commands `u`, one per `input` item.
    Actuators,
    /// The time `t` of a tracking system's reference (one scalar).
    Time,
}

/// Names a factorisation within one plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FactorId(
    /// The index, unique within one plan.
    pub usize,
);

/// Names a bound numeric matrix within one plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MatrixId(
    /// The index, unique within one plan.
    pub usize,
);

/// One step of a plan.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// Evaluate `exprs` into the auxiliary symbols `targets` (same length).
    Compute {
        /// What the values are (names the emitted locals).
        label: String,
        /// The auxiliary symbols the values are bound to.
        targets: Vec<Id>,
        /// The values, one per target.
        exprs: Vec<Id>,
    },
    /// LU-factorise the `dim × dim` matrix whose row-major entries are the (already computed)
    /// auxiliary symbols or constants `matrix`.
    Factor {
        /// Names the factorisation for [`Step::Solve`].
        id: FactorId,
        /// Names the emitted local.
        label: String,
        /// The matrix in errors (`SystemError::Singular { what }`): `KKT`, `reduced KKT`, …
        what: &'static str,
        /// The matrix dimension.
        dim: usize,
        /// The `dim²` entries, row-major.
        matrix: Vec<Id>,
    },
    /// Solve with a factorisation: `results = M⁻¹ rhs`.
    Solve {
        /// The factorisation to solve with (an earlier [`Step::Factor`]).
        factor: FactorId,
        /// The right-hand side `b`, `dim` entries.
        rhs: Vec<Id>,
        /// The auxiliary symbols of `M⁻¹ b`.
        results: Vec<Id>,
    },
    /// Bind the `rows × cols` matrix whose row-major entries are the (already computed)
    /// auxiliary symbols or constants `entries`, for [`Step::Apply`]. A dense matrix–vector
    /// product is one line of code however large `n`; chains of symbolic matrix products
    /// (`∇_v P_{D*⊥}` on the numeric routes) would have been `O(n⁴)` terms.
    Matrix {
        /// Names the matrix for [`Step::Apply`].
        id: MatrixId,
        /// Names the emitted local.
        label: String,
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// The `rows · cols` entries, row-major.
        entries: Vec<Id>,
    },
    /// `results = M vector`, or `Mᵀ vector` when `transpose`, with a bound matrix.
    Apply {
        /// The bound matrix (an earlier [`Step::Matrix`]).
        matrix: MatrixId,
        /// Multiply by the transpose.
        transpose: bool,
        /// The vector multiplied.
        vector: Vec<Id>,
        /// The auxiliary symbols of the product.
        results: Vec<Id>,
    },
    /// Evaluate another block of the model (built earlier, reading a subset of this block's
    /// input groups): `results` are its outputs, flattened in order. `lyapunov_rate` calls `rhs`
    /// rather than repeating the closed loop; generated code calls the method.
    Call {
        /// The block called.
        block: BlockKind,
        /// The auxiliary symbols of its outputs, flattened in order.
        results: Vec<Id>,
    },
}

/// A sequence of steps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Plan {
    /// The steps, in evaluation order.
    pub steps: Vec<Step>,
    /// Straight-line factorisations among the compute steps (`crate::ldl`): their pivots can
    /// still vanish, so the block's results are checked (non-finite is an error, as a
    /// singular [`Step::Factor`] is).
    pub straight_solves: usize,
}

impl Block {
    /// The block without the computed values nothing reads (no output, no later step): an
    /// operator may make a value its caller never needs (`G z`'s entry for a velocity whose
    /// metric row holds no configuration, when only the derivative of `G z` is read), and its
    /// inputs would otherwise be bound and unused in generated code. Steps other than
    /// computations are kept with everything they read.
    pub fn without_dead_values(mut self, ctx: &nhpid_sym::Ctx) -> Block {
        // Every node reached from a live value, walked once for the whole block: the values
        // share most of their subexpressions (a symbol per expression walk would cost the
        // block's size times its number of values), and a target is live when it was reached.
        let mut live: nhpid_sym::HashSet<Id> = Default::default();
        let mut stack: Vec<Id> = Vec::new();
        let mut mark = |live: &mut nhpid_sym::HashSet<Id>, e: Id| {
            stack.push(e);
            while let Some(x) = stack.pop() {
                if ctx.is_const(x) || !live.insert(x) {
                    continue;
                }
                match ctx.node(x) {
                    nhpid_sym::Node::Add(c) | nhpid_sym::Node::Mul(c) => stack.extend(c),
                    nhpid_sym::Node::Pow(b, _) | nhpid_sym::Node::Func(_, b) => stack.push(b),
                    nhpid_sym::Node::Sym { .. } | nhpid_sym::Node::Num(_) => {}
                }
            }
        };
        for e in self.output_exprs() {
            mark(&mut live, e);
        }
        for step in self.plan.steps.iter_mut().rev() {
            match step {
                Step::Compute { targets, exprs, .. } => {
                    let keep: Vec<bool> = targets.iter().map(|t| live.contains(t)).collect();
                    let mut k = keep.iter();
                    targets.retain(|_| *k.next().expect("one flag per target"));
                    let mut k = keep.iter();
                    exprs.retain(|_| *k.next().expect("one flag per value"));
                    for &e in exprs.iter() {
                        mark(&mut live, e);
                    }
                }
                Step::Factor { matrix, .. } => matrix.iter().for_each(|&e| mark(&mut live, e)),
                Step::Solve { rhs, .. } => rhs.iter().for_each(|&e| mark(&mut live, e)),
                Step::Matrix { entries, .. } => entries.iter().for_each(|&e| mark(&mut live, e)),
                Step::Apply { vector, .. } => vector.iter().for_each(|&e| mark(&mut live, e)),
                Step::Call { .. } => {}
            }
        }
        self.plan
            .steps
            .retain(|s| !matches!(s, Step::Compute { targets, .. } if targets.is_empty()));
        self
    }
}

impl Plan {
    /// Whether evaluating the plan can fail: a numeric factorisation, or a straight-line one.
    pub fn solves(&self) -> bool {
        self.straight_solves > 0 || self.steps.iter().any(|s| matches!(s, Step::Factor { .. }))
    }
}

/// One named output of a block: a scalar, vector or matrix (row-major), as expressions.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// A scalar quantity (printed as `f64`), as opposed to a 1×1 vector or matrix of a
    /// one-dimensional system.
    pub scalar: bool,
    /// The output's name (`v_dot`, `P_Dstar`), also the emitted local's.
    pub name: String,
    /// Rows (the length of a vector output).
    pub rows: usize,
    /// Columns (1 for a vector).
    pub cols: usize,
    /// The `rows × cols` entries, row-major.
    pub exprs: Vec<Id>,
}

/// Which paper quantity a block computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BlockKind {
    /// `metric`: the metric `G(q)`.
    Metric,
    /// `christoffel`: the lowered Christoffel symbols.
    Christoffel,
    /// `coriolis`: `Γ(v, v)`.
    Coriolis,
    /// `constraints`: `A(q)`.
    Constraints,
    /// `constraint_rate`: `X_v A`.
    ConstraintRate,
    /// `morse_differential`: `dV`.
    MorseDifferential,
    /// `projections`: `P_D`, `P_{D*}`, `P_{D*⊥}`.
    Projections,
    /// `projection_factor`: the factorisation a numeric route's primal solves share (a private
    /// helper of every block but `rhs` that solves with it; see [`BlockKind::is_helper`]).
    ProjectionFactor,
    /// `projected_gradient`: `P_D grad V`, `P_{D*} dV`.
    ProjectedGradient,
    /// `nabla_projection`: `∇_v P_{D*⊥}` (needs `G⁻¹`).
    NablaProjection,
    /// `constraint_force`: `γ_λ` for an applied `γ`.
    ConstraintForce,
    /// `pid`: the PID law `γ`.
    Pid,
    /// `integral`: `ż`.
    Integral,
    /// `rhs`: the closed loop `(v̇, ż)`.
    Rhs,
    /// `energy`: kinetic (and potential) energy.
    Energy,
    /// `morse`: `V(q)`.
    Morse,
    /// `lyapunov`: `W`.
    Lyapunov,
    /// `lyapunov_rate`: `dW/dt` and `W`.
    LyapunovRate,
    /// `observe`: the diagnostics of one state.
    Observe,
    /// `plant`: the plant under an applied force.
    Plant,
    /// `actuation`: actuator commands for a `γ`.
    Actuation,
    /// `controller_step`: one sample of the sampled-data controller.
    ControllerStep,
    /// `reference`: the reference configuration `g_r(t)` and velocity `ζ_r(t)` of a tracking
    /// system.
    Reference,
}

impl BlockKind {
    /// All kinds, in the fixed order blocks appear in generated code.
    pub const ALL: [BlockKind; 23] = [
        BlockKind::Metric,
        BlockKind::Christoffel,
        BlockKind::Coriolis,
        BlockKind::Constraints,
        BlockKind::ConstraintRate,
        BlockKind::MorseDifferential,
        BlockKind::Projections,
        BlockKind::ProjectionFactor,
        BlockKind::ProjectedGradient,
        BlockKind::NablaProjection,
        BlockKind::ConstraintForce,
        BlockKind::Pid,
        BlockKind::Integral,
        BlockKind::Rhs,
        BlockKind::Energy,
        BlockKind::Morse,
        BlockKind::Lyapunov,
        BlockKind::LyapunovRate,
        BlockKind::Observe,
        BlockKind::Plant,
        BlockKind::Actuation,
        BlockKind::ControllerStep,
        BlockKind::Reference,
    ];

    /// The method name emitters use.
    pub fn name(self) -> &'static str {
        match self {
            BlockKind::Metric => "metric",
            BlockKind::Christoffel => "christoffel",
            BlockKind::Coriolis => "coriolis",
            BlockKind::Constraints => "constraints",
            BlockKind::ConstraintRate => "constraint_rate",
            BlockKind::MorseDifferential => "morse_differential",
            BlockKind::Projections => "projections",
            BlockKind::ProjectionFactor => "projection_factor",
            BlockKind::ProjectedGradient => "projected_gradient",
            BlockKind::NablaProjection => "nabla_projection",
            BlockKind::ConstraintForce => "constraint_force",
            BlockKind::Pid => "pid",
            BlockKind::Integral => "integral",
            BlockKind::Rhs => "rhs",
            BlockKind::Energy => "energy",
            BlockKind::Morse => "morse",
            BlockKind::Lyapunov => "lyapunov",
            BlockKind::LyapunovRate => "lyapunov_rate",
            BlockKind::Observe => "observe",
            BlockKind::Plant => "plant",
            BlockKind::Actuation => "actuation",
            BlockKind::ControllerStep => "controller_step",
            BlockKind::Reference => "reference",
        }
    }

    /// Whether the block is a private helper of other blocks rather than a paper quantity:
    /// generated code emits it as a private method, and adapters never call it.
    pub fn is_helper(self) -> bool {
        self == BlockKind::ProjectionFactor
    }

    /// The paper quantity, with the equation label of the paper's source where it has one.
    pub fn doc(self) -> &'static str {
        match self {
            BlockKind::Metric => "The metric `G(q)` (the inertia tensor 𝕀) in the frame.",
            BlockKind::Christoffel => {
                "Lowered Christoffel symbols `Γ_ijk` of the metric in the frame (Koszul formula), indexed `(i·n + j)·n + k`."
            }
            BlockKind::Coriolis => {
                "The Christoffel contraction `Γ(v, v)_k = Σ_ij Γ_ijk v_i v_j`, so that `G∇_v v = G v̇ + Γ(v, v)`."
            }
            BlockKind::Constraints => {
                "The constraint matrix `A(q)`: its rows are the constraint one-forms, `D = {v : A v = 0}`."
            }
            BlockKind::ConstraintRate => {
                "The derivative of the constraint matrix along the motion, `(X_v A)`."
            }
            BlockKind::MorseDifferential => {
                "The differential `dV` of the Morse function in the coframe, `dV_a = X_a(V)`."
            }
            BlockKind::Projections => {
                "The projections `P_D` (vectors), `P_{D*}` and `P_{D*⊥}` (covectors) at `q` (eqs. `eqnmechD`, `eqnmechDperp`)."
            }
            BlockKind::ProjectionFactor => {
                "The entries of the factorisation the projections solve with on this route (the reduced KKT system's or the reduced metric's), computed once for the blocks that call it."
            }
            BlockKind::ProjectedGradient => {
                "`P_D grad V` (tangent) and `P_{D*} dV` (cotangent); the D-critical set is where the residual `P_{D*} dV` vanishes."
            }
            BlockKind::NablaProjection => {
                "The covariant derivative `∇_v P_{D*⊥}` of the (1,1) tensor `P_{D*⊥}` along `v` (needs `G⁻¹`)."
            }
            BlockKind::ConstraintForce => {
                "The constraint force for an applied covector `γ`: the paper's form `γ_λ = −P_{D*⊥}γ − (∇_v P_{D*⊥}) G v` (eq. `cf`) and the multiplier form `Aᵀλ` that enforces `A v̇ + (X_v A) v = 0`."
            }
            BlockKind::Pid => {
                "The PID law `γ = −k_p P_{D*} dV − k_d G v − k_i G z` (eq. `PID`); with a `reference`, `V` is evaluated at the tracking error `E = g_r⁻¹ g`, `v` becomes the velocity error `ζ_E = v − η_r` and the feedforward enters: `γ = −k_p P_{D*} dV(E) − k_i G z + P_{D*}(G F_r − k_d G ζ_E)`."
            }
            BlockKind::Integral => {
                "The integral-error dynamics `G∇_v z = P_{D*} dV − (∇_v P_{D*⊥}) G z` (eq. `interrorcons`), keeping `z` in D."
            }
            BlockKind::Rhs => {
                "The closed-loop right-hand side `(v̇, ż)`: the plant `G∇_v v = γ + γ_λ (+ disturbance)` under the PID law (eqs. `clrest`, `clrestt`)."
            }
            BlockKind::Energy => {
                "The kinetic energy `½⟨v, v⟩` (and the potential energy, when the spec has one)."
            }
            BlockKind::Morse => "The Morse (error) function `V(q)`.",
            BlockKind::Lyapunov => {
                "The Lyapunov function `W = k_p V + ½⟨v,v⟩ + (γ/2)⟨z,z⟩ + α⟨P_D grad V, v⟩ + β⟨z, v⟩ + σ⟨z, P_D grad V⟩` (eq. `Wdef`)."
            }
            BlockKind::LyapunovRate => {
                "The exact time derivative `dW/dt` of the Lyapunov function along the closed loop (eq. `wdot`), with `W` itself."
            }
            BlockKind::Observe => {
                "Diagnostics at one state: `V`, kinetic energy, the control `γ`, and the residuals `A v`, `A z`."
            }
            BlockKind::Plant => {
                "The plant alone under an applied force: `G∇_v v = γ + Σ u_i b_i − dU (+ disturbance) + γ_λ`, no compensation (open loop, and the plant of the sampled-data loop with the force held)."
            }
            BlockKind::Actuation => {
                "The actuator commands `u` for a control covector `γ`: `P_{D*}(Σ u_i b_i) = P_{D*} γ`, exactly with minimum `|u|` when the inputs span `D*`, otherwise the least-squares `u` in the metric's norm on `D*`."
            }
            BlockKind::ControllerStep => {
                "One sample of the sampled-data controller: `z_p = P_D z` at the measured `q`, `γ = PID(q, v, z_p)`, the actuator commands, and `z_next = z_p + h·ż(q, v, z_p)` (explicit Euler)."
            }
            BlockKind::Reference => {
                "The reference motion of a tracking system: the configuration `g_r(t)` (in the state's layout) and its body velocity `ζ_r = g_r⁻¹ ġ_r`, derived in `t` by the symbolic core."
            }
        }
    }
}

/// One block of the model.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    /// Which paper quantity it computes.
    pub kind: BlockKind,
    /// The input groups it reads, in the order evaluators pass them.
    pub inputs: Vec<InputGroup>,
    /// How it computes its auxiliaries (symbolic steps, solves, calls).
    pub plan: Plan,
    /// Its named outputs, as expressions over the inputs and auxiliaries.
    pub outputs: Vec<Output>,
}

impl Block {
    /// The method name of its kind ([`BlockKind::name`]).
    pub fn name(&self) -> &'static str {
        self.kind.name()
    }

    /// The blocks this block's plan calls ([`Step::Call`]), in plan order.
    pub fn callees(&self) -> Vec<BlockKind> {
        self.plan
            .steps
            .iter()
            .filter_map(|s| match s {
                Step::Call { block, .. } => Some(*block),
                _ => None,
            })
            .collect()
    }

    /// The output called `name`.
    ///
    /// ```
    /// let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../specs/unicycle.nhpid")).unwrap();
    /// let model = nhpid_model::Model::new(&nhpid_spec::load(&src).unwrap().system, &Default::default()).unwrap();
    /// let observe = model.block(nhpid_model::BlockKind::Observe).unwrap();
    /// assert!(observe.output("V").unwrap().scalar);
    /// assert_eq!(observe.output("gamma").unwrap().rows, 3);
    /// assert!(observe.output("nothing").is_none());
    /// ```
    pub fn output(&self, name: &str) -> Option<&Output> {
        self.outputs.iter().find(|o| o.name == name)
    }

    /// Total number of output scalars.
    pub fn output_len(&self) -> usize {
        self.outputs.iter().map(|o| o.exprs.len()).sum()
    }

    /// All output expressions, flattened in order.
    pub fn output_exprs(&self) -> Vec<Id> {
        self.outputs
            .iter()
            .flat_map(|o| o.exprs.iter().copied())
            .collect()
    }

    /// Counted flops of the numeric steps (LU: `⅔k³`, each solve: `2k²`, a dense `r × c`
    /// product: `2rc`; multiply-add as 2), without called blocks.
    pub fn solve_cost(&self) -> SolveCost {
        let mut c = SolveCost::default();
        let mut dims = std::collections::HashMap::new();
        let mut shapes = std::collections::HashMap::new();
        for s in &self.plan.steps {
            match s {
                Step::Factor { id, dim, .. } => {
                    dims.insert(*id, *dim);
                    c.factor_flops += (2 * dim * dim * dim) as u64 / 3;
                    c.factors += 1;
                }
                Step::Solve { factor, .. } => {
                    let k = dims[factor];
                    c.solve_flops += (2 * k * k) as u64;
                    c.solves += 1;
                }
                Step::Matrix { id, rows, cols, .. } => {
                    shapes.insert(*id, rows * cols);
                }
                Step::Apply { matrix, .. } => {
                    c.product_flops += 2 * shapes[matrix] as u64;
                    c.products += 1;
                }
                // The callee's cost is its own (`Model::block_cost` adds it).
                Step::Compute { .. } | Step::Call { .. } => {}
            }
        }
        c
    }
}

/// Flops of a block's numeric factorisations and solves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SolveCost {
    /// LU factorisations.
    pub factors: u32,
    /// Solves with a factorisation.
    pub solves: u32,
    /// Dense matrix–vector products ([`Step::Apply`]).
    pub products: u32,
    /// Counted flops of the factorisations (`⅔k³` each).
    pub factor_flops: u64,
    /// Counted flops of the solves (`2k²` each).
    pub solve_flops: u64,
    /// Counted flops of the products (`2rc` each).
    pub product_flops: u64,
}

impl SolveCost {
    /// All counted flops.
    ///
    /// ```
    /// let c = nhpid_model::SolveCost { factors: 1, solves: 2, factor_flops: 42, solve_flops: 64, ..Default::default() };
    /// assert_eq!(c.total(), 106);
    /// ```
    pub fn total(&self) -> u64 {
        self.factor_flops + self.solve_flops + self.product_flops
    }
}
