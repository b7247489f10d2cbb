//! The choice of integrator.

use crate::system::Layout;

/// The integration method of a simulation.
///
/// | method | step | on SO(3) factors |
/// |---|---|---|
/// | `Rk4` | fixed `dt` | embedding `Q̇ = Q·hat(ω)` in R⁹: drifts off SO(3) by `O(dt⁴)` |
/// | `Dopri5` | adaptive (`rtol`, `atol`), dense output | embedding in R⁹: drifts by about the tolerance |
/// | `Lie4` | fixed `dt` | commutator-free Lie-group RK4 (CF4): stays on SO(3) to round-off |
///
/// [`Method::default_for`] picks `Dopri5` when every factor is a vector space and `Lie4`
/// otherwise.
///
/// The one integrator enum: [`FromStr`](std::str::FromStr) parses the names (and aliases), and
/// with the `clap` feature it is a `clap::ValueEnum`, so a command line takes it directly (the
/// `nhpid` CLI's `--method`); no other enum translates to it.
///
/// ```
/// use nhpid_runtime::Method;
/// assert_eq!("dopri5".parse::<Method>(), Ok(Method::Dopri5));
/// assert_eq!("CF4".parse::<Method>(), Ok(Method::Lie4));
/// assert_eq!(Method::Rk4.name().parse::<Method>(), Ok(Method::Rk4));
/// assert!("euler".parse::<Method>().is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Method {
    /// Classical Runge–Kutta of order 4, fixed step (rotations embedded in R⁹).
    Rk4,
    /// Dormand–Prince 5(4), adaptive, dense output (rotations embedded in R⁹).
    #[cfg_attr(feature = "clap", value(alias = "dp5", alias = "rk45"))]
    Dopri5,
    /// Commutator-free Lie-group method of order 4 (CF4): rotations stay on SO(3).
    #[cfg_attr(feature = "clap", value(alias = "cf4"))]
    Lie4,
}

impl Method {
    /// `Dopri5` for vector spaces, `Lie4` as soon as one factor is a rotation group.
    ///
    /// ```
    /// use nhpid_runtime::{Method, System, reference::{HandSphere, HandUnicycle}};
    /// assert_eq!(Method::default_for(HandUnicycle::default().layout()), Method::Dopri5);
    /// assert_eq!(Method::default_for(HandSphere::default().layout()), Method::Lie4);
    /// ```
    pub fn default_for(layout: &Layout) -> Method {
        if layout.is_vector_space() {
            Method::Dopri5
        } else {
            Method::Lie4
        }
    }

    /// Whether the method chooses its own step size.
    pub fn is_adaptive(self) -> bool {
        matches!(self, Method::Dopri5)
    }

    /// Lower-case name (`rk4`, `dopri5`, `lie4`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Dopri5 => "dopri5",
            Method::Lie4 => "lie4",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "rk4" => Ok(Method::Rk4),
            "dopri5" | "dp5" | "rk45" => Ok(Method::Dopri5),
            "lie4" | "cf4" => Ok(Method::Lie4),
            other => Err(format!(
                "unknown method `{other}` (expected rk4, dopri5 or lie4)"
            )),
        }
    }
}
