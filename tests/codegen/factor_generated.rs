//! `nhpid::system!` on the new factor kinds: the generated code for specs on `SE2` and `SE3`
//! compiles, starts where the spec says, and runs the closed loop as the tape interpreter does.

mod se2 {
    nhpid_macros::system!("specs/unicycle_se2.nhpid");
}
mod se3 {
    nhpid_macros::system!("specs/spherical_robot_se3.nhpid");
}

use nhpid::interp::{TapeSystem, initial_state};
use nhpid::runtime::{Method, SimOptions, State, System, Trajectory, simulate};

fn tape(rel: &str) -> (TapeSystem, State) {
    let loaded =
        nhpid::load::model_from_path(format!("{}/specs/{rel}", env!("CARGO_MANIFEST_DIR")))
            .expect("spec");
    (
        TapeSystem::new(&loaded.model).expect("tapes"),
        initial_state(loaded.model.system()),
    )
}

#[track_caller]
fn assert_agree(a: &Trajectory, b: &Trajectory) {
    crate::support::assert_trajectories_agree(a, b, 1e-9);
}

#[test]
fn generated_se2_and_se3_systems_run_as_the_tapes_do() {
    let opts = SimOptions::new(5.0)
        .with_method(Method::Lie4)
        .with_dt(1e-3)
        .with_samples(21);
    let (t2, x2) = tape("unicycle_se2.nhpid");
    let g2 = se2::UnicycleSE2::default();
    assert_eq!(se2::UnicycleSE2::initial_state(), x2);
    assert_eq!(g2.layout(), t2.layout());
    assert_agree(
        &simulate(&g2, &x2, &opts).unwrap(),
        &simulate(&t2, &x2, &opts).unwrap(),
    );

    let (t3, x3) = tape("spherical_robot_se3.nhpid");
    let g3 = se3::SphericalRobotSE3::default();
    assert_eq!(se3::SphericalRobotSE3::initial_state(), x3);
    assert_eq!(g3.layout().config_len(), 12);
    let (a, b) = (
        simulate(&g3, &x3, &opts).unwrap(),
        simulate(&t3, &x3, &opts).unwrap(),
    );
    assert_agree(&a, &b);
    assert!(a.max_orthogonality_error() < 1e-12);
}
