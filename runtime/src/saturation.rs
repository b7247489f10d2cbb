//! Actuator saturation with conditional integration: the rule the sampled-data loop applies to
//! each sample's commands, and the generated controller's `update` too (the emitter prints the
//! same three functions into every controller; a test in `nhpid-emit` checks the two copies
//! agree bit for bit).
//!
//! At a sample the controller computes its commands `c` (actuator inputs, or the force covector
//! without `input` items) and the advanced integral state `z_next`. A command with `|c_i| > L_i`
//! is *saturated*. If the integral step would drive a saturated command further out — the
//! commands `c'` computed at the same `(q, v)` with `z_next` have `c_i·(c'_i − c_i) > 0` — the
//! step is not taken: `z` stays at `P_D(q) z` (conditional integration, also called clamping).
//! Then every command is clipped to `±L_i`.
//!
//! Why conditional integration and not back-calculation: it has no tuning constant (a tracking
//! time), needs no map from command space back to `D` (there is none when the inputs do not
//! span `D*`), and the held state `P_D(q) z` lies in `D(q)`, so `A(q) z = 0` holds exactly, as
//! after an unsaturated step. The whole increment is held, not only its saturated directions:
//! splitting it per command needs that inverse map.

/// Marks the commands over their limits (`|c_i| > L_i`; an infinite limit never saturates) and
/// returns whether any is.
pub fn saturated(c: &[f64], limits: &[f64], out: &mut [bool]) -> bool {
    let mut any = false;
    for i in 0..c.len() {
        out[i] = c[i].abs() > limits[i];
        any |= out[i];
    }
    any
}

/// Whether the integral step drives a saturated command further out: `c_i·(c'_i − c_i) > 0`
/// for a saturated `i`, `c'` the commands with the advanced integral state.
pub fn winds_up(c: &[f64], c_next: &[f64], saturated: &[bool]) -> bool {
    let mut winds = false;
    for i in 0..c.len() {
        winds |= saturated[i] && c[i] * (c_next[i] - c[i]) > 0.0;
    }
    winds
}

/// Clips each command to `±L_i`.
pub fn clip(c: &mut [f64], limits: &[f64]) {
    for i in 0..c.len() {
        c[i] = c[i].clamp(-limits[i], limits[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_marks_clips_and_detects_wind_up() {
        let limits = [1.0, f64::INFINITY, 2.0];
        let mut c = [1.5, -1e9, -1.0];
        let mut s = [false; 3];
        assert!(saturated(&c, &limits, &mut s));
        assert_eq!(s, [true, false, false]);
        // Further out in the saturated direction winds up; back towards the limit does not;
        // an unsaturated command moving out does not either.
        assert!(winds_up(&c, &[1.6, -1e9, -1.0], &s));
        assert!(!winds_up(&c, &[1.4, -2e9, -3.0], &s));
        clip(&mut c, &limits);
        assert_eq!(c, [1.0, -1e9, -1.0]);
        assert!(!saturated(&[0.5, 0.0, 2.0], &limits, &mut s));
    }
}
