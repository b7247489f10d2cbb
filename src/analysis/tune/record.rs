//! A sampled system that records what its controller asks for, before any clipping: the
//! sampled loop clips the commands it applies ([`nhpid_runtime::Saturation`]), and tuning must
//! know what an ideal actuator would have been asked.

use nhpid_runtime::{Layout, LyapunovConstants, Observation, SampledSystem, System, SystemError};
use std::cell::RefCell;

/// The peaks of the commands of one run and the samples at which some command was beyond its
/// limit.
#[derive(Clone, Debug, Default)]
pub struct CommandLog {
    /// Per command (input, or force component without inputs): the largest `|c|` and its time.
    pub peak: Vec<(f64, f64)>,
    /// Controller samples at which some limited command exceeded its limit.
    pub saturated_samples: usize,
    /// The time of the last sample recorded.
    last: Option<f64>,
}

impl CommandLog {
    pub fn new(width: usize) -> CommandLog {
        CommandLog {
            peak: vec![(0.0, 0.0); width],
            saturated_samples: 0,
            last: None,
        }
    }

    /// Record the commands `c` sampled at time `t` against `limits` (command index, limit).
    /// Only the first commands of a sample count: the loop may evaluate the controller again at
    /// the same instant (anti-windup asks what the advanced integral state would command), and
    /// those commands are never issued.
    pub fn record(&mut self, t: f64, c: &[f64], limits: &[(usize, f64)]) {
        if self.last == Some(t) {
            return;
        }
        self.last = Some(t);
        for (p, x) in self.peak.iter_mut().zip(c) {
            if x.abs() > p.0 {
                *p = (x.abs(), t);
            }
        }
        if limits.iter().any(|&(i, l)| c[i].abs() > l) {
            self.saturated_samples += 1;
        }
    }
}

/// `sys` with its controller's commands logged (see [`CommandLog`]).
pub struct Recorded<'s, S: SampledSystem> {
    pub sys: &'s S,
    pub limits: &'s [(usize, f64)],
    pub log: RefCell<CommandLog>,
}

impl<S: SampledSystem> System for Recorded<'_, S> {
    fn name(&self) -> &str {
        self.sys.name()
    }
    fn layout(&self) -> &Layout {
        self.sys.layout()
    }
    fn params(&self) -> Vec<(String, f64)> {
        self.sys.params()
    }
    fn set_param(&mut self, name: &str, _value: f64) -> Result<(), SystemError> {
        Err(SystemError::UnknownParam {
            name: name.to_string(),
            known: "none (the recorded system is read-only)".into(),
        })
    }
    fn disturbance(&self) -> Vec<f64> {
        self.sys.disturbance()
    }
    fn set_disturbance(&mut self, _frame_index: usize, _value: f64) {}
    fn rhs(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        v_dot: &mut [f64],
        z_dot: &mut [f64],
    ) -> Result<(), SystemError> {
        self.sys.rhs(q, v, z, v_dot, z_dot)
    }
    fn observe(&self, q: &[f64], v: &[f64], z: &[f64]) -> Result<Observation, SystemError> {
        self.sys.observe(q, v, z)
    }
    fn observe_at(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
    ) -> Result<Observation, SystemError> {
        self.sys.observe_at(t, q, v, z)
    }
    fn lyapunov(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        c: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        self.sys.lyapunov(q, v, z, c)
    }
    fn lyapunov_at(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        c: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        self.sys.lyapunov_at(t, q, v, z, c)
    }
    fn constraint_apply(&self, q: &[f64], w: &[f64], out: &mut [f64]) {
        self.sys.constraint_apply(q, w, out)
    }
    fn potential_energy(&self, q: &[f64]) -> Result<f64, SystemError> {
        self.sys.potential_energy(q)
    }
    fn reference(&self, t: f64) -> Option<Result<Vec<f64>, SystemError>> {
        self.sys.reference(t)
    }
}

impl<S: SampledSystem> SampledSystem for Recorded<'_, S> {
    fn input_names(&self) -> Vec<String> {
        self.sys.input_names()
    }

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
    ) -> Result<(), SystemError> {
        self.sys.controller_step(t, q, v, z, h, gamma, u, z_next)?;
        // Before the loop clips them: what an ideal actuator would be asked.
        let commands: &[f64] = if u.is_empty() { gamma } else { u };
        self.log.borrow_mut().record(t, commands, self.limits);
        Ok(())
    }

    fn plant(
        &self,
        q: &[f64],
        v: &[f64],
        gamma: &[f64],
        u: &[f64],
        v_dot: &mut [f64],
    ) -> Result<(), SystemError> {
        self.sys.plant(q, v, gamma, u, v_dot)
    }
}

#[cfg(test)]
mod tests {
    use super::CommandLog;

    #[test]
    fn peaks_and_saturated_samples_count_each_sample_once() {
        let mut log = CommandLog::new(2);
        let limits = [(1, 1.0)];
        log.record(0.0, &[0.5, -2.0], &limits);
        // A second evaluation at the same instant is not a command issued.
        log.record(0.0, &[9.0, -9.0], &limits);
        log.record(0.1, &[-0.7, 0.5], &limits);
        assert_eq!(log.peak, vec![(0.7, 0.1), (2.0, 0.0)]);
        assert_eq!(log.saturated_samples, 1);
    }
}
