//! The choice of integrator.

use crate::lie4::Lie4;
use crate::rhs::Field;
use crate::rk4::Rk4;
use crate::system::{Layout, SystemError};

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

/// A fixed-step method: advance the flat state `y = [q | v | z]` by one step of size `h`.
/// A new fixed-step integrator is a file implementing this and one row of [`METHODS`].
pub(crate) trait Stepper {
    fn step(
        &mut self,
        field: &mut dyn Field,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<(), SystemError>;
}

/// How a method steps.
#[derive(Clone, Copy)]
pub(crate) enum Stepping {
    /// Equal steps `≤ dt` between report times, by a [`Stepper`] built for the layout.
    Fixed(fn(&Layout) -> Box<dyn Stepper>),
    /// Dormand–Prince 5(4) with its own step control and dense output.
    Adaptive,
}

/// One row per method: its name, the other spellings `--method` accepts, and how it steps.
pub(crate) struct MethodInfo {
    pub method: Method,
    pub name: &'static str,
    pub aliases: &'static [&'static str],
    pub stepping: Stepping,
}

pub(crate) const METHODS: &[MethodInfo] = &[
    MethodInfo {
        method: Method::Rk4,
        name: "rk4",
        aliases: &[],
        stepping: Stepping::Fixed(|l| Box::new(Rk4::new(l))),
    },
    MethodInfo {
        method: Method::Dopri5,
        name: "dopri5",
        aliases: &["dp5", "rk45"],
        stepping: Stepping::Adaptive,
    },
    MethodInfo {
        method: Method::Lie4,
        name: "lie4",
        aliases: &["cf4"],
        stepping: Stepping::Fixed(|l| Box::new(Lie4::new(l))),
    },
];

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

    /// The method's row of [`METHODS`].
    pub(crate) fn info(self) -> &'static MethodInfo {
        METHODS
            .iter()
            .find(|m| m.method == self)
            .expect("every Method has a METHODS row")
    }

    /// Whether the method chooses its own step size.
    pub fn is_adaptive(self) -> bool {
        matches!(self.info().stepping, Stepping::Adaptive)
    }

    /// Lower-case name (`rk4`, `dopri5`, `lie4`).
    pub fn name(self) -> &'static str {
        self.info().name
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.to_ascii_lowercase();
        METHODS
            .iter()
            .find(|m| m.name == s || m.aliases.contains(&s.as_str()))
            .map(|m| m.method)
            .ok_or_else(|| {
                let names: Vec<&str> = METHODS.iter().map(|m| m.name).collect();
                let (last, rest) = names.split_last().expect("METHODS is not empty");
                format!(
                    "unknown method `{s}` (expected {} or {last})",
                    rest.join(", ")
                )
            })
    }
}
