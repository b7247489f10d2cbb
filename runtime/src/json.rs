//! JSON output of a trajectory.
//!
//! # Schema
//!
//! ```text
//! {
//!   "system": "unicycle",                      // System::name
//!   "frame": ["xdot", "ydot", "thetadot"],     // frame velocity names, in frame order
//!   "samples": [                               // one per report time
//!     {
//!       "t": 0.0,
//!       "q": { "x": 1.0, "theta": 0.6,         // scalar factors: a number
//!              "Q": [[1,0,0],[0,1,0],[0,0,1]] },  // SO3 factors: 3×3, row-major
//!       "v": [0.0, 0.0, 0.0],                  // frame velocity, in "frame" order
//!       "z": [0.0, 0.0, 0.0],                  // integral error, in "frame" order
//!       "V": 0.67,                             // Morse function (at the tracking error E when tracking)
//!       "W": 13.4,                             // Lyapunov function (only when monitored)
//!       "control": [-20.0, 2.0, -11.3],        // PID control covector γ
//!       "constraint_residual": 0.0,            // |A v|
//!       "integral_residual": 0.0,              // |A z|
//!       "kinetic_energy": 0.0,                 // ½⟨v, v⟩
//!       "potential_energy": 0.0,               // U(q) (0 without `potential`)
//!       "total_energy": 0.0,                   // kinetic + potential
//!       "inputs": [1.2, -0.4],                 // actuator commands u (only with `input` items)
//!       "orthogonality_error": 0.0,            // max |QᵀQ − I|_F over SO3 factors
//!       "reference": { "x": 2.0, "theta": 1.57 },  // g_r(t), like "q" (only when tracking)
//!       "tracking_error": { "x": 0.1, "theta": 0.02 } // |E − e| per factor (only when tracking):
//!                                              // |q − q_r|, wrapped angle, rotation angle, P.pos/P.rot
//!     }
//!   ],
//!   "stats": { "steps": 1718, "rhs_evals": 10544 }
//! }
//! ```
//!
//! Keys appear in this order; the factors in `q` in layout order. Numbers are printed so that
//! they parse back to the same `f64`.

use serde::Serialize;
use serde::ser::SerializeMap;

use crate::trajectory::Trajectory;

#[derive(Serialize)]
struct Doc<'a> {
    system: &'a str,
    frame: Vec<&'a str>,
    samples: Vec<SampleDoc<'a>>,
    stats: StatsDoc,
}

#[derive(Serialize)]
struct StatsDoc {
    steps: u64,
    rhs_evals: u64,
}

#[derive(Serialize)]
struct SampleDoc<'a> {
    t: f64,
    q: QDoc<'a>,
    v: &'a [f64],
    z: &'a [f64],
    #[serde(rename = "V")]
    morse: f64,
    #[serde(rename = "W", skip_serializing_if = "Option::is_none")]
    lyapunov: Option<f64>,
    control: &'a [f64],
    constraint_residual: f64,
    integral_residual: f64,
    kinetic_energy: f64,
    potential_energy: f64,
    total_energy: f64,
    #[serde(skip_serializing_if = "<[f64]>::is_empty")]
    inputs: &'a [f64],
    orthogonality_error: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    reference: Option<QDoc<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tracking_error: Option<ErrorDoc<'a>>,
}

/// A configuration as JSON: scalars as numbers, group factors as matrices.
struct QDoc<'a> {
    traj: &'a Trajectory,
    q: &'a [f64],
}

/// The tracking error's named sizes as a JSON object.
struct ErrorDoc<'a>(&'a [(String, f64)]);

impl Serialize for ErrorDoc<'_> {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        let mut map = ser.serialize_map(Some(self.0.len()))?;
        for (name, x) in self.0 {
            map.serialize_entry(name, x)?;
        }
        map.end()
    }
}

impl Serialize for QDoc<'_> {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        let layout = &self.traj.layout;
        let q = self.q;
        let mut map = ser.serialize_map(Some(layout.factors().len()))?;
        for (c, _, f) in layout.offsets() {
            let slots = &q[c..c + f.kind.config_len()];
            match f.kind.ops().matrix(slots) {
                None => map.serialize_entry(&f.name, &slots[0])?,
                Some(rows) => map.serialize_entry(&f.name, &rows)?,
            }
        }
        map.end()
    }
}

fn doc(traj: &Trajectory) -> Doc<'_> {
    Doc {
        system: &traj.system,
        frame: traj.layout.frame_names(),
        samples: traj
            .samples
            .iter()
            .map(|s| SampleDoc {
                t: s.t,
                q: QDoc {
                    traj,
                    q: &s.state.q,
                },
                v: &s.state.v,
                z: &s.state.z,
                morse: s.morse,
                lyapunov: s.lyapunov,
                control: &s.control,
                constraint_residual: s.constraint_residual,
                integral_residual: s.integral_residual,
                kinetic_energy: s.kinetic_energy,
                potential_energy: s.potential_energy,
                total_energy: s.total_energy(),
                inputs: &s.inputs,
                orthogonality_error: s.orthogonality_error,
                reference: s.reference.as_deref().map(|q| QDoc { traj, q }),
                tracking_error: s.reference.is_some().then_some(ErrorDoc(&s.tracking_error)),
            })
            .collect(),
        stats: StatsDoc {
            steps: traj.stats.steps,
            rhs_evals: traj.stats.rhs_evals,
        },
    }
}

/// The trajectory as compact JSON (see the [module documentation](self) for the schema).
///
/// ```
/// use nhpid_runtime::{json, simulate, SimOptions, State, System, reference::HandUnicycle};
/// let sys = HandUnicycle::default();
/// let traj = simulate(&sys, &State::zeros(sys.layout()), &SimOptions::new(1.0).with_samples(2)).unwrap();
/// let v: serde_json::Value = serde_json::from_str(&json::to_string(&traj)).unwrap();
/// assert_eq!(v["frame"][2], "thetadot");
/// assert_eq!(v["samples"][1]["t"], 1.0);
/// ```
pub fn to_string(traj: &Trajectory) -> String {
    serde_json::to_string(&doc(traj)).expect("serialising plain numbers and strings cannot fail")
}

/// The trajectory as indented JSON.
pub fn to_string_pretty(traj: &Trajectory) -> String {
    serde_json::to_string_pretty(&doc(traj))
        .expect("serialising plain numbers and strings cannot fail")
}

/// Write the trajectory as compact JSON.
pub fn write<W: std::io::Write>(traj: &Trajectory, w: W) -> serde_json::Result<()> {
    serde_json::to_writer(w, &doc(traj))
}
