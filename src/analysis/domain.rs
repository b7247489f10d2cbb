//! The compact set `χ₀` the analyses sample: a box in the scalar coordinates, a ball (or the
//! whole group) in each rotation, and optionally ranges of frame velocities.

use super::AnalysisError;
use nhpid_runtime::AxisShape;
use nhpid_runtime::{Layout, so3};
use rand::RngExt;

/// A closed interval `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Range {
    /// The lower end.
    pub lo: f64,
    /// The upper end.
    pub hi: f64,
}

impl Range {
    /// `[lo, hi]`.
    pub fn new(lo: f64, hi: f64) -> Range {
        Range { lo, hi }
    }

    /// `hi − lo`.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }

    /// `x` moved into the interval.
    pub fn clamp(&self, x: f64) -> f64 {
        x.clamp(self.lo, self.hi)
    }
}

/// How one dimension of `χ₀` is sampled.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Axis {
    /// A scalar coordinate (config slot `slot`) uniform in `range`.
    Scalar {
        /// The coordinate's name (`--box NAME=…`).
        name: String,
        /// Its configuration slot.
        slot: usize,
        /// Where it is sampled.
        range: Range,
    },
    /// A rotation (config slots `slot..slot + 9`): Haar-uniform when `max_angle` is `None`,
    /// else `Q = exp(hat w)` with `w` uniform in the ball of that radius.
    Rotation {
        /// The factor's name.
        name: String,
        /// Its first configuration slot.
        slot: usize,
        /// The radius of the ball of rotation vectors, or `None` for the whole group.
        max_angle: Option<f64>,
    },
    /// A frame velocity (index `frame`) uniform in `range`, before projection onto `D`.
    Velocity {
        /// The velocity's name.
        name: String,
        /// Its index in the frame.
        frame: usize,
        /// Where it is sampled.
        range: Range,
    },
}

/// The sampled set `χ₀`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Domain {
    /// One axis per sampled dimension, in the system's order.
    pub axes: Vec<Axis>,
}

/// Parse `NAME=LO:HI`.
pub fn parse_range(s: &str) -> Result<(String, Range), String> {
    let (name, r) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected NAME=LO:HI"))?;
    let (lo, hi) = r
        .split_once(':')
        .ok_or_else(|| format!("`{s}`: expected NAME=LO:HI"))?;
    let num = |t: &str| -> Result<f64, String> {
        let t = t.trim();
        let x = match t {
            "pi" => std::f64::consts::PI,
            "-pi" => -std::f64::consts::PI,
            _ => t
                .parse::<f64>()
                .map_err(|_| format!("`{s}`: `{t}` is not a number"))?,
        };
        if x.is_finite() {
            Ok(x)
        } else {
            Err(format!("`{s}`: bounds must be finite"))
        }
    };
    let (lo, hi) = (num(lo)?, num(hi)?);
    if lo > hi {
        return Err(format!("`{s}`: LO must not exceed HI"));
    }
    Ok((name.trim().to_string(), Range::new(lo, hi)))
}

impl Domain {
    /// The default `χ₀`, from each factor kind's axes ([`KindOps::axes`](nhpid_runtime::KindOps::axes)): `[-2, 2]` for
    /// positions (`R`, the position of `SE2`/`SE3`), `[-π, π]` for angles (`S1`, the heading of
    /// `SE2`), the whole group for rotations (`SO3`, the rotation of `SE3`), and velocities at
    /// rest.
    pub fn default_for(layout: &Layout) -> Domain {
        let axes = layout
            .offsets()
            .flat_map(|(c, _, f)| {
                f.kind
                    .ops()
                    .axes(&f.name)
                    .into_iter()
                    .map(move |a| match a.shape {
                        AxisShape::Scalar { lo, hi, .. } => Axis::Scalar {
                            name: a.name,
                            slot: c + a.offset,
                            range: Range::new(lo, hi),
                        },
                        AxisShape::Rotation => Axis::Rotation {
                            name: a.name,
                            slot: c + a.offset,
                            max_angle: None,
                        },
                    })
            })
            .collect();
        Domain { axes }
    }

    /// The default with some ranges replaced: a coordinate name sets its range, a rotation name
    /// sets the largest angle (`Q=0:ANGLE`), a frame velocity name adds a velocity range when
    /// `velocities` is allowed.
    pub fn with_ranges(
        layout: &Layout,
        ranges: &[(String, Range)],
        velocities: bool,
    ) -> Result<Domain, AnalysisError> {
        let mut d = Domain::default_for(layout);
        for (name, r) in ranges {
            if let Some(axis) = d.axes.iter_mut().find(|a| a.name() == name) {
                match axis {
                    Axis::Scalar { range, .. } | Axis::Velocity { range, .. } => *range = *r,
                    Axis::Rotation { max_angle, .. } => {
                        // A ball of rotations about the identity: its radius is the only bound.
                        if r.lo != 0.0 || r.hi.is_nan() || r.hi <= 0.0 {
                            return Err(AnalysisError::Invalid(format!(
                                "`{name}={}:{}`: a rotation range is a ball about the identity, written `{name}=0:ANGLE` with ANGLE > 0",
                                r.lo, r.hi
                            )));
                        }
                        *max_angle = Some(r.hi)
                    }
                }
                continue;
            }
            let frame = layout.frame_names().iter().position(|v| v == name);
            match frame {
                Some(frame) if velocities => d.axes.push(Axis::Velocity {
                    name: name.clone(),
                    frame,
                    range: *r,
                }),
                _ => {
                    let mut known: Vec<&str> = d
                        .axes
                        .iter()
                        .filter(|a| !matches!(a, Axis::Velocity { .. }))
                        .map(Axis::name)
                        .collect();
                    if velocities {
                        known.extend(layout.frame_names());
                    }
                    return Err(AnalysisError::Invalid(format!(
                        "--box {name}: no such {}; known: {}",
                        if velocities {
                            "coordinate or velocity"
                        } else {
                            "coordinate"
                        },
                        known.join(", ")
                    )));
                }
            }
        }
        Ok(d)
    }

    /// Number of sampled dimensions (a rotation counts three: its rotation vector).
    pub fn dims(&self) -> usize {
        self.axes
            .iter()
            .map(|a| {
                if matches!(a, Axis::Rotation { .. }) {
                    3
                } else {
                    1
                }
            })
            .sum()
    }

    /// Names of the sampled dimensions (`Q.0`, `Q.1`, `Q.2` for a rotation's rotation vector).
    pub fn dim_names(&self) -> Vec<String> {
        let mut out = Vec::new();
        for a in &self.axes {
            match a {
                Axis::Rotation { name, .. } => out.extend((0..3).map(|i| format!("{name}.{i}"))),
                _ => out.push(a.name().to_string()),
            }
        }
        out
    }

    /// A sample: configuration `q`, raw frame velocity (zero except sampled components, not yet
    /// projected onto `D`), and the sampled values by dimension (rotation vectors for rotations).
    pub fn sample(
        &self,
        layout: &Layout,
        rng: &mut impl rand::Rng,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut q = vec![0.0; layout.config_len()];
        let mut v = vec![0.0; layout.dim()];
        let mut coords = Vec::with_capacity(self.dims());
        for a in &self.axes {
            match a {
                Axis::Scalar { slot, range, .. } => {
                    let x = range.lo + range.width() * rng.random::<f64>();
                    q[*slot] = x;
                    coords.push(x);
                }
                Axis::Velocity { frame, range, .. } => {
                    let x = range.lo + range.width() * rng.random::<f64>();
                    v[*frame] = x;
                    coords.push(x);
                }
                Axis::Rotation {
                    slot, max_angle, ..
                } => {
                    let r = match max_angle {
                        None => haar_rotation(rng),
                        Some(a) => {
                            let w = ball(rng, *a);
                            so3::exp(&w)
                        }
                    };
                    so3::write_row_major(&r, &mut q[*slot..*slot + 9]);
                    coords.extend(so3::log(&r).iter());
                }
            }
        }
        (q, v, coords)
    }

    /// Clamp the scalar coordinates of `q` into their ranges (rotations are left alone: the whole
    /// group, or a ball the refinement may leave slightly).
    pub fn clamp(&self, q: &mut [f64]) {
        for a in &self.axes {
            if let Axis::Scalar { slot, range, .. } = a {
                q[*slot] = range.clamp(q[*slot]);
            }
        }
    }

    /// The slots of `layout` that hold angles (compared modulo 2π).
    pub fn angle_slots(layout: &Layout) -> Vec<usize> {
        layout
            .offsets()
            .flat_map(|(c, _, f)| {
                f.kind.ops().axes(&f.name).into_iter().filter_map(move |a| {
                    matches!(a.shape, AxisShape::Scalar { angle: true, .. }).then_some(c + a.offset)
                })
            })
            .collect()
    }

    /// One line per axis, e.g. `x ∈ [-2, 2]`, `Q ∈ SO(3)`.
    pub fn describe(&self) -> Vec<String> {
        self.axes
            .iter()
            .map(|a| match a {
                Axis::Scalar { name, range, .. } | Axis::Velocity { name, range, .. } => {
                    format!("{name} ∈ [{}, {}]", fmt_num(range.lo), fmt_num(range.hi))
                }
                Axis::Rotation {
                    name,
                    max_angle: None,
                    ..
                } => format!("{name} ∈ SO(3)"),
                Axis::Rotation {
                    name,
                    max_angle: Some(a),
                    ..
                } => {
                    format!("{name} = exp(hat w), |w| ≤ {}", fmt_num(*a))
                }
            })
            .collect()
    }
}

impl Axis {
    /// The name `--box` gives the axis.
    pub fn name(&self) -> &str {
        match self {
            Axis::Scalar { name, .. }
            | Axis::Rotation { name, .. }
            | Axis::Velocity { name, .. } => name,
        }
    }
}

/// A number printed briefly (`π` multiples recognised).
pub fn fmt_num(x: f64) -> String {
    let pi = std::f64::consts::PI;
    if x != 0.0 && ((x / pi).round() * pi - x).abs() < 1e-12 {
        let k = (x / pi).round() as i64;
        return match k {
            1 => "π".into(),
            -1 => "-π".into(),
            _ => format!("{k}π"),
        };
    }
    format!("{x}")
}

/// A Haar-uniform rotation (Shoemake's unit quaternion from three uniforms).
pub fn haar_rotation(rng: &mut impl rand::Rng) -> nalgebra::Matrix3<f64> {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = 2.0 * std::f64::consts::PI;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let q = nalgebra::Quaternion::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    );
    nalgebra::UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .into_inner()
}

/// A point uniform in the ball of radius `r` in R³.
fn ball(rng: &mut impl rand::Rng, r: f64) -> nalgebra::Vector3<f64> {
    loop {
        let w = nalgebra::Vector3::new(
            2.0 * rng.random::<f64>() - 1.0,
            2.0 * rng.random::<f64>() - 1.0,
            2.0 * rng.random::<f64>() - 1.0,
        );
        if w.norm_squared() <= 1.0 {
            return w * r;
        }
    }
}
