//! The result of a simulation: states and diagnostics at the report times, and run statistics.

use crate::state::State;
use crate::system::Layout;

/// The state and its diagnostics at one report time.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The report time.
    pub t: f64,
    /// The state at `t`.
    pub state: State,
    /// The Morse function `V(q)`.
    pub morse: f64,
    /// The Lyapunov function `W`, when monitored.
    pub lyapunov: Option<f64>,
    /// `½⟨v, v⟩`.
    pub kinetic_energy: f64,
    /// The plant's potential energy `U(q)` (0 without `potential`).
    pub potential_energy: f64,
    /// The actuator commands `u` (empty without `input` items).
    pub inputs: Vec<f64>,
    /// The PID control covector `γ` (frame components).
    pub control: Vec<f64>,
    /// `|γ|` (Euclidean norm of the frame components).
    pub control_norm: f64,
    /// `|A(q) v|`.
    pub constraint_residual: f64,
    /// `|A(q) z|`.
    pub integral_residual: f64,
    /// Largest `|QᵀQ − I|_F` over the SO(3) factors (0 without rotations).
    pub orthogonality_error: f64,
    /// The reference configuration `g_r(t)` of a tracking system (`None` when regulating).
    pub reference: Option<Vec<f64>>,
    /// The tracking error `E = g_r⁻¹ g` per factor, as named sizes
    /// ([`crate::factor::KindOps::tracking_error`]; empty when regulating).
    pub tracking_error: Vec<(String, f64)>,
}

/// Counters of one run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Rejected steps (adaptive method only).
    pub rejected: u64,
}

/// A simulated closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// The system's name ([`System::name`](crate::System::name)).
    pub system: String,
    /// The state's shape, so that the samples can be read by name.
    pub layout: Layout,
    /// The states and diagnostics at the report times.
    pub samples: Vec<Sample>,
    /// What the integrator did.
    pub stats: Stats,
}

impl Sample {
    /// Kinetic plus potential energy.
    pub fn total_energy(&self) -> f64 {
        self.kinetic_energy + self.potential_energy
    }
}

impl Trajectory {
    /// The last sample (a trajectory always has at least the initial one).
    pub fn last(&self) -> &Sample {
        self.samples
            .last()
            .expect("a trajectory has at least one sample")
    }

    /// The sample whose time is closest to `t`.
    pub fn nearest(&self, t: f64) -> &Sample {
        self.samples
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .expect("a trajectory has at least one sample")
    }

    /// The time series of the scalar factor `name`, if there is one.
    pub fn scalar_series(&self, name: &str) -> Option<Vec<(f64, f64)>> {
        self.samples
            .iter()
            .map(|s| s.state.scalar(&self.layout, name).map(|x| (s.t, x)))
            .collect()
    }

    /// The largest `|A v|` over the samples.
    pub fn max_constraint_residual(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.constraint_residual)
            .fold(0.0, f64::max)
    }

    /// The largest `|A z|` over the samples.
    pub fn max_integral_residual(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.integral_residual)
            .fold(0.0, f64::max)
    }

    /// The largest `|QᵀQ − I|` over the samples.
    pub fn max_orthogonality_error(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.orthogonality_error)
            .fold(0.0, f64::max)
    }
}
