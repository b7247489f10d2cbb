//! [`forward_system!`](crate::forward_system): the methods of [`System`](crate::System) and
//! [`SampledSystem`](crate::SampledSystem) a wrapper passes on to the system it wraps, each
//! written once, so that a wrapper (a held force, a log of commands) writes only what it
//! changes.

/// Implements the listed methods of [`System`](crate::System) or
/// [`SampledSystem`](crate::SampledSystem) by calling the same method on the field `$field`
/// (inside the `impl` block of the wrapper). `read_only("what")` implements `set_param` as an
/// error naming the wrapper and `set_disturbance` as a no-op: a wrapper over a shared
/// reference cannot change the system.
///
/// ```
/// use nhpid_runtime::{System, forward_system, reference::HandUnicycle};
/// struct Renamed<'s>(&'s HandUnicycle);
/// impl System for Renamed<'_> {
///     forward_system!(0: layout, params, disturbance, rhs, rhs_at, observe, observe_at,
///         lyapunov, lyapunov_at, constraint_apply, potential_energy, reference,
///         actuator_commands, actuator_commands_at, read_only("the renamed system"));
///     fn name(&self) -> &str {
///         "renamed"
///     }
/// }
/// let sys = HandUnicycle::default();
/// let mut r = Renamed(&sys);
/// assert_eq!((r.name(), r.params()), ("renamed", sys.params()));
/// assert!(r.set_param("kp", 1.0).unwrap_err().to_string().contains("the renamed system"));
/// ```
#[macro_export]
macro_rules! forward_system {
    ($field:tt: $($method:ident $(($what:expr))?),+ $(,)?) => {
        $($crate::forward_system!(@ $field $method $(($what))?);)+
    };
    (@ $f:tt name) => {
        fn name(&self) -> &str {
            self.$f.name()
        }
    };
    (@ $f:tt layout) => {
        fn layout(&self) -> &$crate::Layout {
            self.$f.layout()
        }
    };
    (@ $f:tt params) => {
        fn params(&self) -> ::std::vec::Vec<(::std::string::String, f64)> {
            self.$f.params()
        }
    };
    (@ $f:tt read_only($what:expr)) => {
        fn set_param(&mut self, name: &str, _value: f64) -> ::core::result::Result<(), $crate::SystemError> {
            ::core::result::Result::Err($crate::SystemError::UnknownParam {
                name: name.into(),
                known: ::std::format!("none ({} is read-only)", $what),
            })
        }
        fn set_disturbance(&mut self, _frame_index: usize, _value: f64) {}
    };
    (@ $f:tt disturbance) => {
        fn disturbance(&self) -> ::std::vec::Vec<f64> {
            self.$f.disturbance()
        }
    };
    (@ $f:tt rhs) => {
        fn rhs(
            &self,
            q: &[f64],
            v: &[f64],
            z: &[f64],
            v_dot: &mut [f64],
            z_dot: &mut [f64],
        ) -> ::core::result::Result<(), $crate::SystemError> {
            self.$f.rhs(q, v, z, v_dot, z_dot)
        }
    };
    (@ $f:tt rhs_at) => {
        fn rhs_at(
            &self,
            t: f64,
            q: &[f64],
            v: &[f64],
            z: &[f64],
            v_dot: &mut [f64],
            z_dot: &mut [f64],
        ) -> ::core::result::Result<(), $crate::SystemError> {
            self.$f.rhs_at(t, q, v, z, v_dot, z_dot)
        }
    };
    (@ $f:tt observe) => {
        fn observe(
            &self,
            q: &[f64],
            v: &[f64],
            z: &[f64],
        ) -> ::core::result::Result<$crate::Observation, $crate::SystemError> {
            self.$f.observe(q, v, z)
        }
    };
    (@ $f:tt observe_at) => {
        fn observe_at(
            &self,
            t: f64,
            q: &[f64],
            v: &[f64],
            z: &[f64],
        ) -> ::core::result::Result<$crate::Observation, $crate::SystemError> {
            self.$f.observe_at(t, q, v, z)
        }
    };
    (@ $f:tt lyapunov) => {
        fn lyapunov(
            &self,
            q: &[f64],
            v: &[f64],
            z: &[f64],
            c: &$crate::LyapunovConstants,
        ) -> ::core::result::Result<f64, $crate::SystemError> {
            self.$f.lyapunov(q, v, z, c)
        }
    };
    (@ $f:tt lyapunov_at) => {
        fn lyapunov_at(
            &self,
            t: f64,
            q: &[f64],
            v: &[f64],
            z: &[f64],
            c: &$crate::LyapunovConstants,
        ) -> ::core::result::Result<f64, $crate::SystemError> {
            self.$f.lyapunov_at(t, q, v, z, c)
        }
    };
    (@ $f:tt constraint_apply) => {
        fn constraint_apply(&self, q: &[f64], w: &[f64], out: &mut [f64]) {
            self.$f.constraint_apply(q, w, out)
        }
    };
    (@ $f:tt potential_energy) => {
        fn potential_energy(&self, q: &[f64]) -> ::core::result::Result<f64, $crate::SystemError> {
            self.$f.potential_energy(q)
        }
    };
    (@ $f:tt reference) => {
        fn reference(
            &self,
            t: f64,
        ) -> ::core::option::Option<::core::result::Result<::std::vec::Vec<f64>, $crate::SystemError>> {
            self.$f.reference(t)
        }
    };
    (@ $f:tt actuator_commands) => {
        fn actuator_commands(
            &self,
            q: &[f64],
            v: &[f64],
            z: &[f64],
        ) -> ::core::result::Result<::std::vec::Vec<f64>, $crate::SystemError> {
            self.$f.actuator_commands(q, v, z)
        }
    };
    (@ $f:tt actuator_commands_at) => {
        fn actuator_commands_at(
            &self,
            t: f64,
            q: &[f64],
            v: &[f64],
            z: &[f64],
        ) -> ::core::result::Result<::std::vec::Vec<f64>, $crate::SystemError> {
            self.$f.actuator_commands_at(t, q, v, z)
        }
    };
    (@ $f:tt input_names) => {
        fn input_names(&self) -> ::std::vec::Vec<::std::string::String> {
            self.$f.input_names()
        }
    };
    (@ $f:tt plant) => {
        fn plant(
            &self,
            q: &[f64],
            v: &[f64],
            gamma: &[f64],
            u: &[f64],
            v_dot: &mut [f64],
        ) -> ::core::result::Result<(), $crate::SystemError> {
            self.$f.plant(q, v, gamma, u, v_dot)
        }
    };
}
