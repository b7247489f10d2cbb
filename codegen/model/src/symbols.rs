//! The symbols of a system's state, parameters and inputs, created once per model.
//!
//! Names are namespaced (`q:x`, `Q:Q[0,1]`, `v:dx`, `z:dx`, `p:m`, `g:kp`, `d:dx`, `in:gamma0`) so
//! user names never collide with internal ones; emitters map them to identifiers of their own.

use nhpid_spec::{FactorKind, System};
use nhpid_sym::{Ctx, Id, SymbolKind};

/// The symbols of one factor's configuration.
#[derive(Clone, Debug)]
pub enum FactorSymbols {
    /// A scalar coordinate (`R` or `S1`).
    Scalar(Id),
    /// The nine entries of a rotation matrix, row-major.
    Rotation([Id; 9]),
}

/// All symbols a model's blocks may take as inputs.
#[derive(Clone, Debug)]
pub struct StateSymbols {
    /// Each factor's configuration symbols, in spec order.
    pub factors: Vec<FactorSymbols>,
    /// Configuration symbols flattened in the runtime's layout order.
    pub config: Vec<Id>,
    /// Frame velocities `v`.
    pub velocity: Vec<Id>,
    /// The integral error `z` (frame components).
    pub integral: Vec<Id>,
    /// The spec's parameters, in declaration order.
    pub params: Vec<Id>,
    /// `kp, kd, ki`.
    pub gains: [Id; 3],
    /// The constant disturbance covector (frame components).
    pub disturbance: Vec<Id>,
    /// An applied covector `γ` (input of the constraint-force block).
    pub covector: Vec<Id>,
    /// `α, β, γ, σ` of the Lyapunov function.
    pub lyapunov: [Id; 4],
    /// The sample period `h` of the sampled-data controller (a one-element group).
    pub sample_period: Vec<Id>,
    /// Actuator commands `u`, one per `input` item.
    pub actuators: Vec<Id>,
}

impl StateSymbols {
    /// The symbols of `sys`, created in `ctx` (names are namespaced, see the module doc).
    ///
    /// ```
    /// let src = "system S { space x: R, theta: S1; param m = 1; metric diag(m, 1); morse 0.5 * x^2; gains kp = 1, kd = 1, ki = 0; }";
    /// let sys = nhpid_spec::load(src).unwrap().system;
    /// let mut ctx = nhpid_sym::Ctx::new();
    /// let s = nhpid_model::StateSymbols::new(&mut ctx, &sys);
    /// assert_eq!((s.config.len(), s.velocity.len(), s.params.len()), (2, 2, 1));
    /// assert_eq!(s.dim(), 2);
    /// ```
    pub fn new(ctx: &mut Ctx, sys: &System) -> Self {
        let mut factors = Vec::new();
        let mut config = Vec::new();
        for f in &sys.factors {
            match f.kind {
                FactorKind::R | FactorKind::S1 => {
                    let kind = if f.kind == FactorKind::S1 {
                        SymbolKind::Angle
                    } else {
                        SymbolKind::Coordinate
                    };
                    let s = ctx.symbol(&format!("q:{}", f.name), kind);
                    config.push(s);
                    factors.push(FactorSymbols::Scalar(s));
                }
                FactorKind::SO3 => {
                    let mut e = [ctx.zero(); 9];
                    for i in 0..3 {
                        for j in 0..3 {
                            e[3 * i + j] = ctx.symbol(
                                &format!("Q:{}[{i},{j}]", f.name),
                                SymbolKind::RotationEntry,
                            );
                        }
                    }
                    config.extend_from_slice(&e);
                    factors.push(FactorSymbols::Rotation(e));
                }
            }
        }
        let names = sys.frame_names();
        let velocity = names
            .iter()
            .map(|n| ctx.symbol(&format!("v:{n}"), SymbolKind::Velocity))
            .collect();
        let integral = names
            .iter()
            .map(|n| ctx.symbol(&format!("z:{n}"), SymbolKind::Velocity))
            .collect();
        let disturbance = names
            .iter()
            .map(|n| ctx.symbol(&format!("d:{n}"), SymbolKind::Parameter))
            .collect();
        let covector = (0..names.len())
            .map(|i| ctx.symbol(&format!("in:gamma{i}"), SymbolKind::Auxiliary))
            .collect();
        let params = sys
            .params
            .iter()
            .map(|p| ctx.symbol(&format!("p:{}", p.name), SymbolKind::Parameter))
            .collect();
        let gains =
            ["kp", "kd", "ki"].map(|g| ctx.symbol(&format!("g:{g}"), SymbolKind::Parameter));
        let lyapunov = ["alpha", "beta", "gamma", "sigma"]
            .map(|g| ctx.symbol(&format!("w:{g}"), SymbolKind::Parameter));
        let sample_period = vec![ctx.symbol("t:h", SymbolKind::Parameter)];
        let actuators = sys
            .inputs
            .iter()
            .map(|i| ctx.symbol(&format!("u:{}", i.name), SymbolKind::Parameter))
            .collect();
        StateSymbols {
            factors,
            config,
            velocity,
            integral,
            params,
            gains,
            disturbance,
            covector,
            lyapunov,
            sample_period,
            actuators,
        }
    }

    /// Frame dimension `n`.
    pub fn dim(&self) -> usize {
        self.velocity.len()
    }
}
