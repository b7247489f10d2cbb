//! Options of a simulation run, with `with_*` builders.

use crate::method::Method;
use crate::system::LyapunovConstants;

/// Number of report times in the default grid.
pub const DEFAULT_SAMPLES: usize = 201;

/// How to run a simulation. Start from [`SimOptions::new`] and refine with the `with_*` methods.
///
/// ```
/// use nhpid_runtime::{Method, SimOptions};
/// let o = SimOptions::new(30.0).with_method(Method::Lie4).with_dt(1e-3);
/// assert_eq!(o.report_times().len(), 201);
/// assert_eq!(o.report_times()[200], 30.0);
/// ```
#[derive(Clone)]
pub struct SimOptions<'a> {
    /// Final time (the run starts at `t = 0`).
    pub t_end: f64,
    /// Report times, increasing, within `[0, t_end]`; empty means a regular grid of
    /// [`DEFAULT_SAMPLES`] points from 0 to `t_end`.
    pub at: Vec<f64>,
    /// Integrator; `None` means [`Method::default_for`] the system's layout.
    pub method: Option<Method>,
    /// Step size of the fixed-step methods (each interval between report times is split into
    /// equal steps no longer than `dt`).
    pub dt: f64,
    /// Relative tolerance of the adaptive method.
    pub rtol: f64,
    /// Absolute tolerance of the adaptive method.
    pub atol: f64,
    /// Step budget (accepted plus rejected steps).
    pub max_steps: u64,
    /// Monitor the Lyapunov function `W` with these constants.
    pub lyapunov: Option<LyapunovConstants>,
    /// Called with the current time at each report time (for progress bars).
    pub progress: Option<&'a dyn Fn(f64)>,
    /// Admissibility tolerance: the run refuses `v₀` (and `z₀`) unless
    /// `|A(q₀)·v₀| ≤ admissibility_tol·(1 + |v₀|)`.
    pub admissibility_tol: f64,
}

impl<'a> SimOptions<'a> {
    /// Defaults: 201 report times, default method, `dt = 1e-3`, `rtol = 1e-10`, `atol = 1e-12`,
    /// `max_steps = 10⁷`, no `W` monitor, no progress callback, admissibility tolerance `1e-9`.
    pub fn new(t_end: f64) -> Self {
        SimOptions {
            t_end,
            at: Vec::new(),
            method: None,
            dt: 1e-3,
            rtol: 1e-10,
            atol: 1e-12,
            max_steps: 10_000_000,
            lyapunov: None,
            progress: None,
            admissibility_tol: 1e-9,
        }
    }

    /// These report times ([`SimOptions::at`]).
    pub fn with_at(mut self, at: Vec<f64>) -> Self {
        self.at = at;
        self
    }

    /// A regular grid of `n ≥ 2` report times from 0 to `t_end`.
    pub fn with_samples(mut self, n: usize) -> Self {
        self.at = grid(self.t_end, n.max(2));
        self
    }

    /// This integrator instead of the layout's default.
    pub fn with_method(mut self, method: Method) -> Self {
        self.method = Some(method);
        self
    }

    /// The fixed-step methods' largest step ([`SimOptions::dt`]).
    pub fn with_dt(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }

    /// The adaptive method's relative and absolute tolerances.
    pub fn with_tolerances(mut self, rtol: f64, atol: f64) -> Self {
        self.rtol = rtol;
        self.atol = atol;
        self
    }

    /// The step budget ([`SimOptions::max_steps`]).
    pub fn with_max_steps(mut self, max_steps: u64) -> Self {
        self.max_steps = max_steps;
        self
    }

    /// Monitor `W` with these constants ([`SimOptions::lyapunov`]).
    pub fn with_lyapunov(mut self, c: LyapunovConstants) -> Self {
        self.lyapunov = Some(c);
        self
    }

    /// Call `f` with the time at each report time.
    pub fn with_progress(mut self, f: &'a dyn Fn(f64)) -> Self {
        self.progress = Some(f);
        self
    }

    /// The admissibility tolerance of `v₀` and `z₀` ([`SimOptions::admissibility_tol`]).
    pub fn with_admissibility_tol(mut self, tol: f64) -> Self {
        self.admissibility_tol = tol;
        self
    }

    /// The report times in effect (the default grid when `at` is empty).
    pub fn report_times(&self) -> Vec<f64> {
        if self.at.is_empty() {
            grid(self.t_end, DEFAULT_SAMPLES)
        } else {
            self.at.clone()
        }
    }
}

impl std::fmt::Debug for SimOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimOptions")
            .field("t_end", &self.t_end)
            .field("at", &self.at.len())
            .field("method", &self.method)
            .field("dt", &self.dt)
            .field("rtol", &self.rtol)
            .field("atol", &self.atol)
            .field("max_steps", &self.max_steps)
            .field("lyapunov", &self.lyapunov)
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

/// `n` equally spaced times from 0 to `t_end` (the last exactly `t_end`).
fn grid(t_end: f64, n: usize) -> Vec<f64> {
    let n = n.max(2);
    (0..n)
        .map(|i| {
            if i + 1 == n {
                t_end
            } else {
                t_end * i as f64 / (n - 1) as f64
            }
        })
        .collect()
}
