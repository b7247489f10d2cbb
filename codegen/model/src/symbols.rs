//! The symbols of a system's state, parameters and inputs, created once per model.
//!
//! Names are namespaced (`q:x`, `Q:Q[0,1]`, `v:dx`, `z:dx`, `p:m`, `g:kp`, `d:dx`, `in:gamma0`) so
//! user names never collide with internal ones; emitters map them to identifiers of their own.

use nhpid_spec::factors::{Atom, SlotKind, Term};
use nhpid_spec::{FactorKind, System};
use nhpid_sym::{Ctx, Id, SymbolKind};

/// The symbols of one factor's configuration: one per slot of its kind
/// ([`nhpid_spec::factors::KindDesc::slots`]), in the runtime's layout order.
#[derive(Clone, Debug)]
pub struct FactorSymbols {
    pub kind: FactorKind,
    pub slots: Vec<Id>,
}

impl FactorSymbols {
    /// The scalar of an `R` or `S1` factor (its only slot).
    pub fn scalar(&self) -> Id {
        self.slots[0]
    }

    /// Entry `[i][j]` of a matrix factor, as an expression in its slots.
    pub fn entry(&self, ctx: &mut Ctx, i: usize, j: usize) -> Id {
        term(ctx, self.kind.desc().entry(i, j), &self.slots)
    }
}

/// `coef · atom` of a factor's description, over the factor's slot symbols. A bare slot and an
/// integer are returned as they are (no product node).
pub fn term(ctx: &mut Ctx, t: Term, slots: &[Id]) -> Id {
    let atom = match t.atom {
        Atom::One => return ctx.int(t.coef),
        Atom::Slot(k) if t.coef == 1 => return slots[k],
        Atom::Slot(k) => slots[k],
        Atom::Cos(k) => ctx.cos(slots[k]),
        Atom::Sin(k) => ctx.sin(slots[k]),
    };
    if t.coef == 1 {
        return atom;
    }
    let c = ctx.int(t.coef);
    ctx.mul2(c, atom)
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
    /// The time `t` of the `reference` item (a one-element group; created last, so systems
    /// without a reference keep their symbol numbering).
    pub time: Vec<Id>,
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
            let slots: Vec<Id> = f
                .kind
                .desc()
                .slots()
                .iter()
                .map(|slot| {
                    let (prefix, kind) = match slot.kind {
                        SlotKind::Coordinate => ("q", SymbolKind::Coordinate),
                        SlotKind::Angle => ("q", SymbolKind::Angle),
                        SlotKind::RotationEntry => ("Q", SymbolKind::RotationEntry),
                    };
                    ctx.symbol(&format!("{prefix}:{}{}", f.name, slot.suffix), kind)
                })
                .collect();
            config.extend_from_slice(&slots);
            factors.push(FactorSymbols {
                kind: f.kind,
                slots,
            });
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
        let time = vec![ctx.symbol("t:t", SymbolKind::Parameter)];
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
            time,
        }
    }

    /// Frame dimension `n`.
    pub fn dim(&self) -> usize {
        self.velocity.len()
    }
}
