//! The plant under a sampled-data controller, and the plant on its own.
//!
//! Firmware runs the controller at a fixed rate on sampled measurements and holds its output
//! between samples (zero-order hold). [`simulate_sampled`] does the same: at each sample instant
//! `t_k = k h` it calls [`SampledSystem::controller_step`] on the measured `(q, v)` and the
//! controller's own integral state `z`, clips the commands ([`Saturation`]), and integrates the
//! plant continuously with the held force — with the runtime's integrators, restarted at every
//! sample so no step straddles the jump of the force — exactly to `t_{k+1}`. With `input` items
//! the commands `u` are held (a held wheel torque keeps pushing along the current heading);
//! without, the force covector `γ` is.
//!
//! [`simulate_open_loop`] integrates the plant with a constant applied force (potential forces
//! act, no compensation, no `z`): free motion, energy conservation, comparison with other tools.

use crate::error::SimError;
use crate::options::SimOptions;
use crate::simulate::simulate;
use crate::state::State;
use crate::system::{LyapunovConstants, Observation, System, SystemError};
use crate::trajectory::{Stats, Trajectory};

/// What the sampled-data loop and the open-loop plant need beyond [`System`]. The tape-backed
/// system of the `nhpid` crate implements it from the model's `controller_step` and `plant`
/// blocks; generated code has the same blocks as methods.
pub trait SampledSystem: System {
    /// Names of the actuator inputs (`input` items), in order; empty when the control is the
    /// force covector itself.
    fn input_names(&self) -> Vec<String>;

    /// One controller sample at time `t` (the reference's clock of a tracking system; unused by
    /// a regulating one) at the measured `(q, v)` with its integral state `z` and period `h`:
    /// writes the control covector `γ`, the commands `u` (length [`Self::input_names`]) and the
    /// integral state for the next sample.
    #[allow(clippy::too_many_arguments)]
    fn controller_step(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        h: f64,
        gamma: &mut [f64],
        u: &mut [f64],
        z_next: &mut [f64],
    ) -> Result<(), SystemError>;

    /// The plant's `v̇` under the applied covector `γ` and commands `u` (`Σ u_i b_i` is added).
    fn plant(
        &self,
        q: &[f64],
        v: &[f64],
        gamma: &[f64],
        u: &[f64],
        v_dot: &mut [f64],
    ) -> Result<(), SystemError>;
}

/// Symmetric limits `|c| ≤ limit` on commands: actuator inputs by index, or (without inputs)
/// force covector components by frame index; with conditional integration (anti-windup, see
/// [`crate::saturation`]) unless `anti_windup` is off.
#[derive(Clone, Debug, PartialEq)]
pub struct Saturation {
    /// `(command index, limit)` pairs; a command without one is unlimited.
    pub limits: Vec<(usize, f64)>,
    /// Hold the integral state while a saturated command would be driven further (default on;
    /// off only to show what wind-up does).
    pub anti_windup: bool,
}

impl Default for Saturation {
    fn default() -> Self {
        Saturation {
            limits: Vec::new(),
            anti_windup: true,
        }
    }
}

impl Saturation {
    /// One limit per command (`width` of them), infinite where none is set.
    fn per_command(&self, width: usize) -> Vec<f64> {
        let mut l = vec![f64::INFINITY; width];
        for &(i, x) in &self.limits {
            l[i] = l[i].min(x);
        }
        l
    }
}

/// What one controller sample issues: the control covector `γ` (zero when the commands are
/// actuator inputs, which the plant applies), the commands `u`, the integral state for the next
/// sample and which commands saturated.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SampleOutput {
    /// The control covector `γ`, frame components.
    pub gamma: Vec<f64>,
    /// The actuator commands (empty without inputs), clipped to the limits.
    pub u: Vec<f64>,
    /// The integral state for the next sample.
    pub z_next: Vec<f64>,
    /// One flag per command (`u` with inputs, else `γ`): clipped at this sample.
    pub saturated: Vec<bool>,
}

/// One sample of the sampled-data controller: the model's `controller_step` at `(q, v, z)`,
/// then saturation with conditional integration ([`crate::saturation`]) — the generated
/// controller's `update`, step for step. `limits` has one entry per command (infinite: none).
#[allow(clippy::too_many_arguments)]
pub fn controller_sample<S: SampledSystem + ?Sized>(
    sys: &S,
    t: f64,
    q: &[f64],
    v: &[f64],
    z: &[f64],
    h: f64,
    limits: &[f64],
    anti_windup: bool,
    out: &mut SampleOutput,
) -> Result<(), SystemError> {
    let n = z.len();
    let k = sys.input_names().len();
    out.gamma.resize(n, 0.0);
    out.u.resize(k, 0.0);
    out.z_next.resize(n, 0.0);
    out.saturated.resize(if k > 0 { k } else { n }, false);
    sys.controller_step(t, q, v, z, h, &mut out.gamma, &mut out.u, &mut out.z_next)?;
    let commands = |o: &SampleOutput| if k > 0 { o.u.clone() } else { o.gamma.clone() };
    let c = commands(out);
    if crate::saturation::saturated(&c, limits, &mut out.saturated) {
        if anti_windup {
            let mut next = SampleOutput::default();
            next.gamma.resize(n, 0.0);
            next.u.resize(k, 0.0);
            next.z_next.resize(n, 0.0);
            sys.controller_step(
                t,
                q,
                v,
                &out.z_next,
                h,
                &mut next.gamma,
                &mut next.u,
                &mut next.z_next,
            )?;
            if crate::saturation::winds_up(&c, &commands(&next), &out.saturated) {
                // `z_p = P_D(q) z`: the step with a zero period.
                sys.controller_step(
                    t,
                    q,
                    v,
                    z,
                    0.0,
                    &mut next.gamma,
                    &mut next.u,
                    &mut out.z_next,
                )?;
            }
        }
        let commands = if k > 0 { &mut out.u } else { &mut out.gamma };
        crate::saturation::clip(commands, limits);
    }
    Ok(())
}

/// The plant with a force held constant: what the integrators see between two samples.
struct Held<'s, S: SampledSystem + ?Sized> {
    sys: &'s S,
    gamma: Vec<f64>,
    u: Vec<f64>,
    /// The controller's `γ` of this period, reported as `control` (with inputs the plant is
    /// driven by the held `u` and `gamma` is zero).
    control: Vec<f64>,
    /// The time the held run starts at on the system's clock.
    t0: f64,
}

impl<'s, S: SampledSystem + ?Sized> Held<'s, S> {
    /// The plant over a period that starts at `t0`, under the commands of one controller
    /// sample. With inputs the plant is driven by the commands `u`, so the applied covector is
    /// zero; `control` reports the controller's `γ` either way.
    fn commanded(sys: &'s S, out: &SampleOutput, has_inputs: bool, t0: f64) -> Self {
        let applied = if has_inputs {
            vec![0.0; out.gamma.len()]
        } else {
            out.gamma.clone()
        };
        Held {
            sys,
            gamma: applied,
            u: out.u.clone(),
            control: out.gamma.clone(),
            t0,
        }
    }
}

impl<S: SampledSystem + ?Sized> System for Held<'_, S> {
    crate::forward_system!(sys: name, layout, params, disturbance, lyapunov, constraint_apply,
        potential_energy, read_only("the held plant"));
    fn rhs(
        &self,
        q: &[f64],
        v: &[f64],
        _z: &[f64],
        v_dot: &mut [f64],
        z_dot: &mut [f64],
    ) -> Result<(), SystemError> {
        // The controller's z changes only at samples.
        z_dot.fill(0.0);
        self.sys.plant(q, v, &self.gamma, &self.u, v_dot)
    }
    fn observe(&self, q: &[f64], v: &[f64], z: &[f64]) -> Result<Observation, SystemError> {
        self.observe_at(0.0, q, v, z)
    }
    // A tracking system's diagnostics (V(E), the reference) follow its clock, offset by the
    // period's start (each period is integrated from its own t = 0).
    fn observe_at(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
    ) -> Result<Observation, SystemError> {
        let mut obs = self.sys.observe_at(self.t0 + t, q, v, z)?;
        obs.control = self.control.clone();
        Ok(obs)
    }
    fn reference(&self, t: f64) -> Option<Result<Vec<f64>, SystemError>> {
        self.sys.reference(self.t0 + t)
    }
    fn lyapunov_at(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        c: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        self.sys.lyapunov_at(self.t0 + t, q, v, z, c)
    }
    fn actuator_commands(&self, _: &[f64], _: &[f64], _: &[f64]) -> Result<Vec<f64>, SystemError> {
        Ok(self.u.clone())
    }
}

/// Options of the sampled-data loop.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledOptions {
    /// Sample rate in Hz (the period is `h = 1 / rate`).
    pub rate: f64,
    /// The actuator limits and anti-windup.
    pub saturation: Saturation,
    /// The loop counts as diverged when the kinetic energy exceeds this (a finite state that
    /// has left every physical scale; default 1e12).
    pub energy_limit: f64,
    /// The largest [`closed_loop_energy`] the continuous loop reaches from the same start over
    /// the same horizon, when known: the sampled loop counts as diverged as soon as its own
    /// exceeds [`GROWTH`] times this (plus [`GROWTH`] times the energy scale at the start), at
    /// the end of the first period where it does, instead of running on until `energy_limit`.
    pub energy_bound: Option<f64>,
}

/// How far above the continuous loop's bound the sampled loop's [`closed_loop_energy`] may
/// rise before it counts as diverged. A sampled loop that converges stays near the continuous
/// one (first order in the period); one that diverges grows geometrically, so the factor only
/// decides how early it is caught.
pub const GROWTH: f64 = 4.0;

/// `T + k_p V`: the kinetic energy plus the proportional gain times the Morse function (at the
/// tracking error when tracking) — the energy of the paper's PD loop, non-increasing along the
/// continuous regulation loop without integral action and bounded along the others.
pub fn closed_loop_energy(sample: &crate::trajectory::Sample, kp: f64) -> f64 {
    sample.kinetic_energy + kp * sample.morse
}

/// The proportional gain among a system's parameters (0 when it has none).
pub fn proportional_gain<S: System + ?Sized>(sys: &S) -> f64 {
    sys.params()
        .into_iter()
        .find(|(n, _)| n == "kp")
        .map_or(0.0, |(_, v)| v)
}

impl SampledOptions {
    /// Sampling at `rate` Hz without limits, diverged at a kinetic energy of 1e12, unbounded
    /// by a continuous run.
    pub fn new(rate: f64) -> Self {
        SampledOptions {
            rate,
            saturation: Saturation::default(),
            energy_limit: 1e12,
            energy_bound: None,
        }
    }

    /// Bound the run by a continuous run of the same system from the same start (see
    /// [`SampledOptions::energy_bound`]).
    pub fn bounded_by(mut self, continuous: &Trajectory, kp: f64) -> Self {
        let largest = continuous
            .samples
            .iter()
            .map(|s| closed_loop_energy(s, kp))
            .fold(0.0, f64::max);
        self.energy_bound = Some(largest);
        self
    }
}

/// What a sampled run reports beyond its trajectory.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SampledReport {
    /// Controller samples taken.
    pub periods: u64,
    /// The sample period `h` in seconds.
    pub period: f64,
    /// Time during which each command was clipped, in seconds, in command order (actuator
    /// inputs, or force components without inputs); all zero without saturation limits.
    pub saturated_time: Vec<f64>,
}

/// Simulate the plant under the sampled-data controller (module docs). The report times of
/// `opts` are kept; each period is integrated with `opts`' method and tolerances. A loop that
/// diverges ends with [`SimError::SampledDiverged`], naming the period.
pub fn simulate_sampled<S: SampledSystem + ?Sized>(
    sys: &S,
    initial: &State,
    opts: &SimOptions<'_>,
    sampled: &SampledOptions,
) -> Result<Trajectory, SimError> {
    simulate_sampled_report(sys, initial, opts, sampled).map(|(t, _)| t)
}

/// [`simulate_sampled`], with the counts of the run ([`SampledReport`]).
///
/// Each reported sample at a sample instant `t_k` carries the commands issued at `t_k` (held
/// over `[t_k, t_{k+1})`) as `inputs` and the controller's `γ` of that sample as `control`; a
/// sample between instants carries those of the last instant before it. The final sample, when
/// `t_end` is a sample instant, carries the commands the controller would issue there.
pub fn simulate_sampled_report<S: SampledSystem + ?Sized>(
    sys: &S,
    initial: &State,
    opts: &SimOptions<'_>,
    sampled: &SampledOptions,
) -> Result<(Trajectory, SampledReport), SimError> {
    if !(sampled.rate.is_finite() && sampled.rate > 0.0) {
        return Err(SimError::Invalid(format!(
            "the sample rate must be positive and finite, got {}",
            sampled.rate
        )));
    }
    let h = 1.0 / sampled.rate;
    let layout = sys.layout();
    let n = layout.dim();
    let k = sys.input_names().len();
    let width = if k > 0 { k } else { n };
    check_limits(&sampled.saturation, width)?;
    let at = opts.report_times();
    let t_end = opts.t_end;
    let periods = (t_end / h * (1.0 - 1e-12)).ceil().max(1.0) as u64;
    let mut state = initial.clone();
    let mut samples = Vec::with_capacity(at.len());
    let mut stats = Stats::default();
    let mut next = 0;
    let limits = sampled.saturation.per_command(width);
    let mut out = SampleOutput::default();
    let mut saturated_time = vec![0.0; width];
    let kp = proportional_gain(sys);
    // The energy scale the bound is measured against: the continuous loop's largest energy, or
    // at least the start's (a start at rest on V = 0 has none).
    let ceiling = sampled.energy_bound.map(|b| GROWTH * b.max(1e-9));
    for p in 0..periods {
        let t0 = p as f64 * h;
        let last_period = p + 1 == periods;
        let t1 = if last_period {
            t_end
        } else {
            (p + 1) as f64 * h
        };
        let diverged = |cause: String, saturated: &[f64]| SimError::SampledDiverged {
            period: h,
            t: t0,
            cause,
            advice: advice(saturated),
        };
        let anti_windup = sampled.saturation.anti_windup;
        sample_commands(sys, t0, &state, h, &limits, anti_windup, &mut out)
            .map_err(|cause| diverged(cause, &saturated_time))?;
        for (time, _) in saturated_time
            .iter_mut()
            .zip(&out.saturated)
            .filter(|(_, s)| **s)
        {
            *time += t1 - t0;
        }
        let held = Held::commanded(sys, &out, k > 0, t0);
        let (inner_at, reported) = period_report_times(&at, &mut next, t0, t1, last_period);
        let mut inner = opts.clone().with_at(inner_at);
        inner.t_end = t1 - t0;
        inner.progress = None;
        if p > 0 {
            // v stays in D along the plant's flow; z is projected by the controller at the next
            // sample, so neither is re-checked against the tolerance within the run.
            inner.admissibility_tol = f64::INFINITY;
        }
        let z_held = std::mem::replace(&mut state.z, out.z_next.clone());
        let start = State {
            z: z_held,
            ..state.clone()
        };
        let traj = match simulate(&held, &start, &inner) {
            Ok(t) => t,
            Err(e @ (SimError::Invalid(_) | SimError::NotAdmissible { .. })) if p == 0 => {
                return Err(e);
            }
            Err(e) => {
                return Err(diverged(
                    format!("the plant's integration failed: {e}"),
                    &saturated_time,
                ));
            }
        };
        stats.steps += traj.stats.steps;
        stats.rhs_evals += traj.stats.rhs_evals;
        stats.rejected += traj.stats.rejected;
        let last = traj.last().clone();
        for (s, &t) in traj.samples.into_iter().zip(&reported) {
            samples.push(crate::trajectory::Sample { t, ..s });
        }
        if last.kinetic_energy > sampled.energy_limit {
            return Err(diverged(
                format!("the kinetic energy reached {:.3e}", last.kinetic_energy),
                &saturated_time,
            ));
        }
        check_energy(&last, kp, ceiling, h, t1, &saturated_time)?;
        state.q = last.state.q;
        state.v = last.state.v;
        if let Some(f) = opts.progress {
            f(t1);
        }
    }
    // A final sample at a sample instant carries the command the controller issues there.
    let on_instant = (periods as f64 * h - t_end).abs() <= 1e-9 * t_end;
    if let Some(last) = samples.last_mut().filter(|s| s.t == t_end && on_instant) {
        let anti_windup = sampled.saturation.anti_windup;
        let ok = controller_sample(
            sys,
            t_end,
            &last.state.q,
            &last.state.v,
            &last.state.z,
            h,
            &limits,
            anti_windup,
            &mut out,
        );
        if ok.is_ok() && out.gamma.iter().chain(&out.u).all(|x| x.is_finite()) {
            last.control_norm = norm(&out.gamma);
            last.control = out.gamma.clone();
            if k > 0 {
                last.inputs = out.u.clone();
            }
        }
    }
    let traj = Trajectory {
        system: sys.name().to_string(),
        layout: layout.clone(),
        samples,
        stats,
    };
    let report = SampledReport {
        periods,
        period: h,
        saturated_time,
    };
    Ok((traj, report))
}

/// The controller's sample at `t0` from `state` into `out`; the cause of the divergence when
/// it fails or its output (commands, next `z`) is not finite.
fn sample_commands<S: SampledSystem + ?Sized>(
    sys: &S,
    t0: f64,
    state: &State,
    h: f64,
    limits: &[f64],
    anti_windup: bool,
    out: &mut SampleOutput,
) -> Result<(), String> {
    controller_sample(
        sys,
        t0,
        &state.q,
        &state.v,
        &state.z,
        h,
        limits,
        anti_windup,
        out,
    )
    .map_err(|e| format!("the controller failed: {e}"))?;
    if !out
        .gamma
        .iter()
        .chain(&out.u)
        .chain(&out.z_next)
        .all(|x| x.is_finite())
    {
        return Err("the controller's output is not finite".into());
    }
    Ok(())
}

/// Saturation limits must be non-negative and name one of the `width` commands.
fn check_limits(saturation: &Saturation, width: usize) -> Result<(), SimError> {
    match saturation
        .limits
        .iter()
        .find(|(i, l)| *i >= width || l.is_nan() || *l < 0.0)
    {
        Some(&(i, l)) => Err(SimError::Invalid(format!(
            "saturation limit {l} on command {i}: limits must be non-negative, on one of {width} commands"
        ))),
        None => Ok(()),
    }
}

/// The report times of the period `[t0, t1)` (and `t1` itself in the last period), taken from
/// `at` from index `next` on (advanced past them): relative to `t0`, with `t1 - t0` appended so
/// the period is integrated to its end, and the absolute times of the samples to report.
fn period_report_times(
    at: &[f64],
    next: &mut usize,
    t0: f64,
    t1: f64,
    last_period: bool,
) -> (Vec<f64>, Vec<f64>) {
    let mut inner_at = Vec::new();
    let mut reported = Vec::new();
    while *next < at.len() && (at[*next] < t1 || (last_period && at[*next] <= t1)) {
        inner_at.push((at[*next] - t0).clamp(0.0, t1 - t0));
        reported.push(at[*next]);
        *next += 1;
    }
    let end_reported = inner_at.last() == Some(&(t1 - t0));
    if !end_reported {
        inner_at.push(t1 - t0);
    }
    inner_at.dedup();
    (inner_at, reported)
}

/// [`SimError::SampledDiverged`] at the end of the period (`t1`) when the loop's energy left
/// the continuous loop's bound (`ceiling`, [`SampledOptions::energy_bound`]).
fn check_energy(
    last: &crate::trajectory::Sample,
    kp: f64,
    ceiling: Option<f64>,
    h: f64,
    t1: f64,
    saturated_time: &[f64],
) -> Result<(), SimError> {
    let energy = closed_loop_energy(last, kp);
    // A NaN energy is beyond any bound.
    match ceiling.filter(|c| energy.is_nan() || energy > *c) {
        Some(ceiling) => Err(SimError::SampledDiverged {
            period: h,
            t: t1,
            advice: advice(saturated_time),
            cause: format!(
                "its energy T + k_p·V reached {energy:.3e}, more than {GROWTH} times the \
                 continuous loop's largest ({:.3e}; V = {:.3e}, |v| = {:.3e})",
                ceiling / GROWTH,
                last.morse,
                norm(&last.state.v)
            ),
        }),
        None => Ok(()),
    }
}

/// What to change when the loop diverged: with commands clipped, the limits hold the loop
/// back whatever the rate; otherwise the period is too long for the loop's bandwidth.
fn advice(saturated_time: &[f64]) -> String {
    if saturated_time.iter().any(|t| *t > 0.0) {
        "commands were saturated: the limits cannot hold this loop from this start — raise \
         them, lower the gains or start closer"
            .into()
    } else {
        "the loop is unstable at this rate — try a higher --sample-rate".into()
    }
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|a| a * a).sum::<f64>().sqrt()
}

/// Integrate the plant alone with the applied covector `gamma` and constant commands `u`
/// (potential forces act; no compensation; `z` stays as given, normally zero).
pub fn simulate_open_loop<S: SampledSystem + ?Sized>(
    sys: &S,
    initial: &State,
    opts: &SimOptions<'_>,
    gamma: &[f64],
    u: &[f64],
) -> Result<Trajectory, SimError> {
    let held = Held {
        sys,
        gamma: gamma.to_vec(),
        u: u.to_vec(),
        control: gamma.to_vec(),
        t0: 0.0,
    };
    simulate(&held, initial, opts)
}
