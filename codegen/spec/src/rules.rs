//! Value rules that hold wherever a value comes from: the spec's text (checked by [`crate::check`])
//! or the command line (`--set kp=…`, `sweep --gain-box kd=LO:HI`). One definition, so a value
//! the checker refuses is refused at run time with the same words and code.

use crate::codes;
use crate::vocab::GAIN_NAMES;

/// What a gain must satisfy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GainBound {
    /// `> 0` (kp, kd: without them the closed loop is not asymptotically stable).
    Positive,
    /// `≥ 0` (ki: 0 is PD control).
    NonNegative,
}

impl GainBound {
    /// Whether a value of this sign is allowed (`sign` of the value: -1, 0 or 1).
    pub fn admits_sign(self, sign: i32) -> bool {
        match self {
            GainBound::Positive => sign > 0,
            GainBound::NonNegative => sign >= 0,
        }
    }

    /// Whether a floating-point value is allowed (NaN never is).
    pub fn admits(self, x: f64) -> bool {
        x.is_finite()
            && self.admits_sign(if x > 0.0 {
                1
            } else if x == 0.0 {
                0
            } else {
                -1
            })
    }

    /// The bound in words, for messages (`positive`, `non-negative`).
    pub fn word(self) -> &'static str {
        match self {
            GainBound::Positive => "positive",
            GainBound::NonNegative => "non-negative",
        }
    }
}

/// The bound of a gain by name (`kp`, `kd`, `ki`), `None` for a name that is not a gain.
pub fn gain_bound(name: &str) -> Option<GainBound> {
    match GAIN_NAMES.iter().position(|g| *g == name)? {
        0 | 1 => Some(GainBound::Positive),
        _ => Some(GainBound::NonNegative),
    }
}

/// What a command's limit `|c| ≤ L` satisfies wherever it comes from: a `limit` item evaluated
/// at run-time parameter values (`nhpid simulate --set`, a generated controller's `set_param`)
/// and `--limit NAME=L`. A finite number `≥ 0` (`0` holds the command at zero; an input with no
/// limit is left out of the `limit` item).
pub const LIMIT_BOUND: GainBound = GainBound::NonNegative;

/// Why the gains must satisfy their bounds (the note of [`codes::BAD_GAINS`]).
pub const GAIN_NOTE: &str =
    "the closed loop is stable only for kp > 0, kd > 0, ki ≥ 0 (and the paper's bounds)";

/// The gain rule on a run-time value: `Err` carries the message, with the spec's code, that the
/// checker gives for the same value in a `gains` item.
///
/// ```
/// assert!(nhpid_spec::rules::check_gain("kp", 2.0).is_ok());
/// assert!(nhpid_spec::rules::check_gain("ki", 0.0).is_ok());
/// let e = nhpid_spec::rules::check_gain("kp", -1.0).unwrap_err();
/// assert!(e.starts_with("error[E0206]: the gain `kp` must be positive"));
/// ```
pub fn check_gain(name: &str, value: f64) -> Result<(), String> {
    match gain_bound(name) {
        Some(b) if !b.admits(value) => Err(format!(
            "error[{}]: the gain `{name}` must be {}, got {value}\n  = note: {GAIN_NOTE}",
            codes::BAD_GAINS,
            b.word()
        )),
        _ => Ok(()),
    }
}
