//! `nhpid critical` as a library: the D-critical set of the paper's unicycle is the line
//! `x = 0, θ ∈ {0, π}`, of dimension 1.

use nhpid::analysis::critical::{CriticalOptions, critical_set, report};
use nhpid::analysis::{Domain, Probe};
use nhpid::runtime::System;

fn probe(rel: &str) -> Probe {
    let path = format!("{}/specs/{rel}", env!("CARGO_MANIFEST_DIR"));
    let loaded = nhpid::load::model_from_path(path).expect("spec");
    Probe::new(&loaded.model).expect("tapes")
}

#[test]
fn unicycle_critical_set_is_the_line() {
    let p = probe("unicycle.nhpid");
    let mut o = CriticalOptions::new(Domain::default_for(p.system().layout()));
    o.starts = 24;
    let c = critical_set(&p, &o).unwrap();
    assert!(c.points.len() >= 10, "{}", report(&c));
    for pt in &c.points {
        let (x, th) = (pt.q[0], pt.q[2]);
        assert!(
            x.abs() < 1e-8 && th.sin().abs() < 1e-8,
            "off the line: {pt:?}"
        );
        assert_eq!(pt.dimension, 1);
    }
    assert_eq!(c.dimensions, vec![(1, c.points.len())]);
    // Minima of V on C: (0, 0, 0) with V = 0 (global) and (0, 0, π) with V = 2.
    let minima: Vec<_> = c.points.iter().filter(|p| p.local_min).collect();
    assert_eq!(minima.len(), 2, "{}", report(&c));
    assert!(minima.iter().any(|p| p.global_min && p.morse.abs() < 1e-8));
    assert!(minima.iter().any(|p| (p.morse - 2.0).abs() < 1e-6));
    let text = report(&c);
    assert!(
        text.contains("x ∈ {0}") && text.contains("theta ∈ {0, π}"),
        "{text}"
    );
}

#[test]
fn spherical_robot_critical_set_is_the_rotation_group() {
    let p = probe("spherical_robot.nhpid");
    let mut o = CriticalOptions::new(Domain::default_for(p.system().layout()));
    o.starts = 4;
    let c = critical_set(&p, &o).unwrap();
    assert!(!c.points.is_empty());
    for pt in &c.points {
        assert_eq!(pt.dimension, 3, "{pt:?}");
        assert!(pt.q[9].abs() < 1e-8 && pt.q[10].abs() < 1e-8);
    }
}
