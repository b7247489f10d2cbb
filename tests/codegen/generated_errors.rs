//! Error values of the generated code and the interpreter. A straight-line solve keeps the
//! failure semantics of the numeric LU it replaced: a singular system is an error value, never
//! NaN — in the generated code (inherent methods and the `System` adapter) and in the
//! tape-backed interpreter. A state slice of the wrong length is a shape error.

mod sphere {
    nhpid_macros::system!("specs/spherical_robot.nhpid");
}

use nhpid::runtime::{System, SystemError};

/// Zero inertias and mass: the reduced metric `EᵀGE` (solved straight-line) vanishes.
fn massless() -> sphere::SphericalRobot {
    sphere::SphericalRobot::default()
        .with_j0(0.0)
        .with_j1(0.0)
        .with_j2(0.0)
        .with_m(0.0)
}

fn state() -> ([f64; 11], [f64; 5], [f64; 5]) {
    let s = sphere::SphericalRobot::initial_state();
    let q: [f64; 11] = s.q.as_slice().try_into().unwrap();
    (q, [0.1, -0.2, 0.3, 0.01, 0.02], [0.0; 5])
}

#[test]
fn a_vanishing_pivot_is_an_error_in_generated_code() {
    let (q, v, z) = state();
    let sys = massless();
    // The inherent method returns a `Result`, as it did with the numeric LU.
    assert!(matches!(
        sys.rhs(&q, &v, &z),
        Err(SystemError::NonFinite { .. })
    ));
    let (mut vd, mut zd) = ([0.0; 5], [0.0; 5]);
    let err = System::rhs(&sys, &q, &v, &z, &mut vd, &mut zd);
    assert!(matches!(err, Err(SystemError::NonFinite { .. })), "{err:?}");
    assert!(matches!(
        sys.pid(&q, &v, &z),
        Err(SystemError::NonFinite { .. })
    ));
    // With the default parameters the same state is fine.
    assert!(sphere::SphericalRobot::default().rhs(&q, &v, &z).is_ok());
}

#[test]
fn a_vanishing_pivot_is_an_error_in_the_interpreter() {
    let src = std::fs::read_to_string("specs/spherical_robot.nhpid").unwrap();
    let sys = nhpid_spec::load(&src).unwrap().system;
    let model = nhpid_model::Model::new(&sys, &Default::default()).unwrap();
    let mut tapes = nhpid::interp::TapeSystem::new(&model).unwrap();
    for name in ["J0", "J1", "J2", "m"] {
        tapes.set_param(name, 0.0).unwrap();
    }
    let (q, v, z) = state();
    let (mut vd, mut zd) = ([0.0; 5], [0.0; 5]);
    let err = tapes.rhs(&q, &v, &z, &mut vd, &mut zd);
    assert!(matches!(err, Err(SystemError::NonFinite { .. })), "{err:?}");
}

#[test]
fn a_wrong_slice_length_is_a_shape_error() {
    let (q, v, z) = state();
    let (mut vd, mut zd) = ([0.0; 5], [0.0; 5]);
    let sys = sphere::SphericalRobot::default();
    let err = System::rhs(&sys, &q[..10], &v, &z, &mut vd, &mut zd);
    assert!(
        matches!(
            err,
            Err(SystemError::Shape {
                expected: 11,
                got: 10
            })
        ),
        "{err:?}"
    );
    let src = std::fs::read_to_string("specs/spherical_robot.nhpid").unwrap();
    let spec = nhpid_spec::load(&src).unwrap().system;
    let model = nhpid_model::Model::new(&spec, &Default::default()).unwrap();
    let tapes = nhpid::interp::TapeSystem::new(&model).unwrap();
    let err = tapes.rhs(&q, &v[..4], &z, &mut vd, &mut zd);
    assert!(
        matches!(
            err,
            Err(SystemError::Shape {
                expected: 5,
                got: 4
            })
        ),
        "{err:?}"
    );
}
