//! The simulation entry point: check the input, integrate, sample diagnostics at report times.

use crate::dopri5::Dopri5;
use crate::error::SimError;
use crate::method::{Method, Stepper, Stepping};
use crate::options::SimOptions;
use crate::rhs::Rhs;
use crate::state::{State, reduce_angles};
use crate::system::{System, SystemError};
use crate::trajectory::{Sample, Stats, Trajectory};

/// Simulate the closed loop of `system` from `initial` (at `t = 0`) to `opts.t_end`, sampling the
/// state and its diagnostics at the report times.
///
/// Fixed-step methods split every interval between report times into equal steps no longer than
/// `opts.dt`, so they land on each report time exactly. The adaptive method steps freely and
/// samples through its dense output (fourth order, the same accuracy as its steps).
///
/// Fails, rather than return NaNs, when the input does not fit the system, when `v₀` or `z₀` is
/// not admissible, when the state or a diagnostic is not finite, when the step size underflows
/// or the step budget runs out, and when the system reports an error; run-time errors carry the
/// time and the state.
///
/// ```
/// use nhpid_runtime::{simulate, SimOptions, State, System, reference::HandUnicycle};
/// let sys = HandUnicycle::default();
/// let l = sys.layout();
/// let x0 = State::zeros(l).with_scalar(l, "x", 1.0).unwrap();
/// let traj = simulate(&sys, &x0, &SimOptions::new(1.0).with_samples(11)).unwrap();
/// assert_eq!(traj.samples.len(), 11);
/// assert!(traj.max_constraint_residual() < 1e-12);
/// ```
pub fn simulate<S: System + ?Sized>(
    system: &S,
    initial: &State,
    opts: &SimOptions<'_>,
) -> Result<Trajectory, SimError> {
    let layout = system.layout();
    let at = opts.report_times();
    check_input(system, initial, opts, &at)?;
    let method = opts.method.unwrap_or_else(|| Method::default_for(layout));
    let mut run = Run {
        rhs: Rhs::new(system),
        opts,
        samples: Vec::with_capacity(at.len()),
        stats: Stats::default(),
    };
    let mut y = [&initial.q[..], &initial.v, &initial.z].concat();
    reduce_angles(layout, &mut y[..layout.config_len()]);
    let mut next = 0;
    while next < at.len() && at[next] <= 0.0 {
        run.sample(0.0, &y)?;
        next += 1;
    }
    match method.info().stepping {
        Stepping::Fixed(new) => run.fixed(new(layout), &mut y, &at[next..])?,
        Stepping::Adaptive => run.adaptive(&mut y, &at[next..])?,
    }
    Ok(Trajectory {
        system: system.name().to_string(),
        layout: layout.clone(),
        samples: run.samples,
        stats: Stats {
            rhs_evals: run.rhs.evals,
            ..run.stats
        },
    })
}

fn check_input<S: System + ?Sized>(
    system: &S,
    initial: &State,
    opts: &SimOptions<'_>,
    at: &[f64],
) -> Result<(), SimError> {
    let layout = system.layout();
    let bad = |s: String| Err(SimError::Invalid(s));
    if initial.q.len() != layout.config_len()
        || initial.v.len() != layout.dim()
        || initial.z.len() != layout.dim()
    {
        return bad(format!(
            "state has lengths (q {}, v {}, z {}), the layout needs ({}, {}, {})",
            initial.q.len(),
            initial.v.len(),
            initial.z.len(),
            layout.config_len(),
            layout.dim(),
            layout.dim()
        ));
    }
    if !initial.is_finite() {
        return bad(format!("initial state is not finite: {initial}"));
    }
    if !(opts.t_end.is_finite() && opts.t_end > 0.0) {
        return bad(format!(
            "t_end must be positive and finite, got {}",
            opts.t_end
        ));
    }
    if at.iter().any(|&t| !(0.0..=opts.t_end).contains(&t)) || at.windows(2).any(|w| w[0] >= w[1]) {
        return bad(format!(
            "report times must increase strictly within [0, {}]",
            opts.t_end
        ));
    }
    if !(opts.dt.is_finite() && opts.dt > 0.0) {
        return bad(format!("dt must be positive, got {}", opts.dt));
    }
    if !(opts.rtol > 0.0 && opts.atol > 0.0) {
        return bad(format!(
            "tolerances must be positive, got rtol {} atol {}",
            opts.rtol, opts.atol
        ));
    }
    let m = layout.constraints();
    if m > 0 {
        let mut out = vec![0.0; m];
        for (what, w) in [
            ("velocity v₀", &initial.v),
            ("integral error z₀", &initial.z),
        ] {
            system.constraint_apply(&initial.q, w, &mut out);
            let residual = norm(&out);
            let norm = norm(w);
            let tol = opts.admissibility_tol;
            if residual.is_nan() || residual > tol * (1.0 + norm) {
                return Err(SimError::NotAdmissible {
                    what,
                    residual,
                    norm,
                    tol,
                });
            }
        }
    }
    Ok(())
}

/// The tracking error of `q` against the reference slots `r`, factor by factor.
pub fn tracking_error(layout: &crate::system::Layout, q: &[f64], r: &[f64]) -> Vec<(String, f64)> {
    layout
        .offsets()
        .flat_map(|(c, _, f)| {
            let len = f.kind.config_len();
            f.kind
                .ops()
                .tracking_error(&f.name, &q[c..c + len], &r[c..c + len])
        })
        .collect()
}

/// Euclidean norm.
pub(crate) fn norm(x: &[f64]) -> f64 {
    x.iter().map(|a| a * a).sum::<f64>().sqrt()
}

struct Run<'r, 's, S: System + ?Sized> {
    rhs: Rhs<'s, S>,
    opts: &'r SimOptions<'r>,
    samples: Vec<Sample>,
    stats: Stats,
}

impl<S: System + ?Sized> Run<'_, '_, S> {
    fn sys_err(&self, source: SystemError, t: f64, y: &[f64]) -> SimError {
        SimError::System {
            source,
            t,
            state: self.rhs.boxed_state(y),
        }
    }

    fn budget(&self, t: f64, y: &[f64]) -> Result<(), SimError> {
        if self.stats.steps + self.stats.rejected >= self.opts.max_steps {
            return Err(SimError::MaxSteps {
                max_steps: self.opts.max_steps,
                t,
                state: self.rhs.boxed_state(y),
            });
        }
        Ok(())
    }

    /// Record the diagnostics at `(t, y)`.
    fn sample(&mut self, t: f64, y: &[f64]) -> Result<(), SimError> {
        let state = self.rhs.state(y);
        let sys = self.rhs.sys;
        let obs = sys
            .observe_at(t, &state.q, &state.v, &state.z)
            .map_err(|e| self.sys_err(e, t, y))?;
        let lyapunov = match &self.opts.lyapunov {
            Some(c) => Some(
                sys.lyapunov_at(t, &state.q, &state.v, &state.z, c)
                    .map_err(|e| self.sys_err(e, t, y))?,
            ),
            None => None,
        };
        let potential_energy = sys
            .potential_energy(&state.q)
            .map_err(|e| self.sys_err(e, t, y))?;
        let inputs = sys
            .actuator_commands_at(t, &state.q, &state.v, &state.z)
            .map_err(|e| self.sys_err(e, t, y))?;
        let reference = match sys.reference(t) {
            Some(r) => Some(r.map_err(|e| self.sys_err(e, t, y))?),
            None => None,
        };
        let tracking_error = match &reference {
            Some(r) => tracking_error(self.rhs.layout, &state.q, r),
            None => Vec::new(),
        };
        let sample = Sample {
            t,
            reference,
            tracking_error,
            morse: obs.morse,
            lyapunov,
            kinetic_energy: obs.kinetic_energy,
            potential_energy,
            inputs,
            control_norm: norm(&obs.control),
            control: obs.control,
            constraint_residual: obs.constraint_residual,
            integral_residual: obs.integral_residual,
            orthogonality_error: state.orthogonality_error(self.rhs.layout),
            state,
        };
        let checks = [
            ("state", sample.state.is_finite()),
            ("Morse function V", sample.morse.is_finite()),
            (
                "Lyapunov function W",
                sample.lyapunov.is_none_or(f64::is_finite),
            ),
            ("kinetic energy", sample.kinetic_energy.is_finite()),
            ("potential energy", sample.potential_energy.is_finite()),
            (
                "actuator commands u",
                sample.inputs.iter().all(|x| x.is_finite()),
            ),
            ("control γ", sample.control_norm.is_finite()),
            (
                "constraint residual |A v|",
                sample.constraint_residual.is_finite(),
            ),
            (
                "integral residual |A z|",
                sample.integral_residual.is_finite(),
            ),
            (
                "orthogonality error",
                sample.orthogonality_error.is_finite(),
            ),
            (
                "reference g_r(t)",
                sample
                    .reference
                    .as_ref()
                    .is_none_or(|r| r.iter().all(|x| x.is_finite())),
            ),
        ];
        if let Some((what, _)) = checks.iter().find(|(_, ok)| !ok) {
            return Err(SimError::NonFinite {
                what,
                t,
                state: Box::new(sample.state),
            });
        }
        self.samples.push(sample);
        if let Some(p) = self.opts.progress {
            p(t);
        }
        Ok(())
    }

    /// A fixed-step method with equal steps `≤ dt` between report times, then on to `t_end`.
    fn fixed(
        &mut self,
        mut stepper: Box<dyn Stepper>,
        y: &mut [f64],
        at: &[f64],
    ) -> Result<(), SimError> {
        let len = self.rhs.len();
        let mut prev = vec![0.0; len];
        let mut t = 0.0;
        let t_end = self.opts.t_end;
        let targets = at
            .iter()
            .map(|&t| (t, true))
            .chain((at.last().is_none_or(|&l| l < t_end)).then_some((t_end, false)));
        for (target, report) in targets {
            let n = ((target - t) / self.opts.dt * (1.0 - 1e-12))
                .ceil()
                .max(1.0) as u64;
            let h = (target - t) / n as f64;
            for i in 0..n {
                self.budget(t, y)?;
                prev.copy_from_slice(y);
                let r = stepper.step(&mut self.rhs, t, y, h);
                r.map_err(|e| self.sys_err(e, t, &prev))?;
                self.stats.steps += 1;
                if !y.iter().all(|x| x.is_finite()) {
                    return Err(SimError::NonFinite {
                        what: "state after the next step (last finite state shown)",
                        t,
                        state: self.rhs.boxed_state(&prev),
                    });
                }
                reduce_angles(self.rhs.layout, &mut y[..self.rhs.layout.config_len()]);
                t = if i + 1 == n { target } else { t + h };
            }
            if report {
                self.sample(t, y)?;
            }
        }
        Ok(())
    }

    /// Dormand–Prince 5(4) with PI step control; samples through the dense output.
    fn adaptive(&mut self, y: &mut [f64], at: &[f64]) -> Result<(), SimError> {
        let len = self.rhs.len();
        let t_end = self.opts.t_end;
        let mut dp = Dopri5::new(len, self.opts.rtol, self.opts.atol);
        dp.start(&mut self.rhs, 0.0, y)
            .map_err(|e| self.sys_err(e, 0.0, y))?;
        let mut h = dp
            .initial_step(&mut self.rhs, 0.0, y, t_end)
            .map_err(|e| self.sys_err(e, 0.0, y))?;
        let mut buf = vec![0.0; len];
        let mut next = 0;
        let mut t = 0.0;
        let mut rejected_last = false;
        while t < t_end {
            self.budget(t, y)?;
            if t + 1.01 * h >= t_end {
                h = t_end - t;
            }
            if h.is_nan() || h <= 16.0 * f64::EPSILON * t.abs().max(1.0) {
                return Err(SimError::StepSizeUnderflow {
                    t,
                    h,
                    state: self.rhs.boxed_state(y),
                });
            }
            let err = dp
                .attempt(&mut self.rhs, t, y, h)
                .map_err(|e| self.sys_err(e, t, y))?;
            if err <= 1.0 {
                dp.accept(y, h, err);
                self.stats.steps += 1;
                let t_new = if h == t_end - t { t_end } else { t + h };
                while next < at.len() && at[next] <= t_new {
                    if at[next] == t_new {
                        self.sample(t_new, y)?;
                    } else {
                        dp.interpolate((at[next] - t) / h, &mut buf);
                        self.sample(at[next], &buf)?;
                    }
                    next += 1;
                }
                // after the dense output of this step is used: the next step starts afresh
                reduce_angles(self.rhs.layout, &mut y[..self.rhs.layout.config_len()]);
                t = t_new;
                h *= dp.factor(err, rejected_last);
                rejected_last = false;
            } else {
                self.stats.rejected += 1;
                h *= dp.factor(err, rejected_last);
                rejected_last = true;
            }
        }
        Ok(())
    }
}
