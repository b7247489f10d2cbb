//! A sampled system that records what its controller asks for, before any clipping: the
//! sampled loop clips the commands it applies ([`nhpid_runtime::Saturation`]), and tuning must
//! know what an ideal actuator would have been asked.

use nhpid_runtime::{SampledSystem, System, SystemError};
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
    /// No command recorded yet, for `width` commands.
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
    /// The system whose controller is logged.
    pub sys: &'s S,
    /// The limits the log counts as saturation.
    pub limits: &'s [(usize, f64)],
    /// What the controller asked for so far.
    pub log: RefCell<CommandLog>,
}

impl<S: SampledSystem> System for Recorded<'_, S> {
    nhpid_runtime::forward_system!(sys: name, layout, params, disturbance, rhs, rhs_at, observe,
        observe_at, lyapunov, lyapunov_at, constraint_apply, potential_energy, reference,
        actuator_commands, actuator_commands_at, read_only("the recorded system"));
}

impl<S: SampledSystem> SampledSystem for Recorded<'_, S> {
    nhpid_runtime::forward_system!(sys: input_names, plant);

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
