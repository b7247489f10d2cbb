//! Every shipped spec parses, checks, and summarises as expected; printing round-trips.

use nhpid_spec::{InitialValue, load, parse, print};
use std::path::{Path, PathBuf};

fn specs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../specs")
}

fn read(rel: &str) -> String {
    let p = specs_dir().join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[track_caller]
fn load_ok(name: &str, src: &str) -> nhpid_spec::Checked {
    match load(src) {
        Ok(c) => c,
        Err(d) => panic!("{}", nhpid_spec::render(&d, name, src)),
    }
}

fn all_shipped() -> Vec<(String, String)> {
    let mut v: Vec<String> = [
        "unicycle.nhpid",
        "spherical_robot.nhpid",
        "unicycle_se2.nhpid",
        "spherical_robot_se3.nhpid",
        "chaplygin_sleigh.nhpid",
        "spherical_pendulum.nhpid",
        "segway.nhpid",
    ]
    .map(String::from)
    .to_vec();
    v.extend(
        nhpid_spec::ntrailer::SHIPPED
            .iter()
            .map(|n| format!("ntrailer/ntrailer_{n}.nhpid")),
    );
    v.into_iter().map(|p| (p.clone(), read(&p))).collect()
}

#[test]
fn unicycle_summary() {
    let c = load_ok("unicycle", &read("unicycle.nhpid"));
    let s = &c.system;
    assert_eq!(s.name, "Unicycle");
    assert_eq!((s.dim(), s.constraint_count()), (3, 1));
    assert_eq!(s.frame_names(), ["dx", "dy", "dtheta"]);
    assert_eq!(
        s.initial.config,
        [
            InitialValue::Scalar(1.0),
            InitialValue::Scalar(-0.1),
            InitialValue::Scalar(0.6)
        ]
    );
    assert_eq!(s.gains.ki.to_string(), "0.5");
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
}

#[test]
fn spherical_robot_summary() {
    let c = load_ok("sphere", &read("spherical_robot.nhpid"));
    let s = &c.system;
    assert_eq!((s.dim(), s.constraint_count()), (5, 2));
    assert_eq!(s.frame_names(), ["w0", "w1", "w2", "dx", "dy"]);
    let InitialValue::Group(q) = &s.initial.config[0] else {
        panic!("Q is a rotation")
    };
    let r = |i: usize, j: usize| q[3 * i + j];
    let r: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| r(i, j)));
    let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    assert!((det - 1.0).abs() < 1e-12);
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
}

#[test]
fn ntrailer_summaries() {
    for &n in nhpid_spec::ntrailer::SHIPPED {
        let c = load_ok("ntrailer", &read(&format!("ntrailer/ntrailer_{n}.nhpid")));
        let s = &c.system;
        assert_eq!(s.name, format!("Ntrailer{n}"));
        assert_eq!((s.dim(), s.constraint_count()), (n + 3, n + 1), "N = {n}");
        assert!(c.warnings.is_empty(), "N = {n}: {:?}", c.warnings);
    }
}

#[test]
fn ntrailer_files_match_generator() {
    for &n in nhpid_spec::ntrailer::SHIPPED {
        let path = format!("ntrailer/ntrailer_{n}.nhpid");
        assert!(
            read(&path) == nhpid_spec::ntrailer::spec(n),
            "specs/{path} differs from nhpid_spec::ntrailer::spec({n}); regenerate with \
             `cargo run -p nhpid-spec --example write_ntrailer_specs`"
        );
    }
}

#[test]
fn printer_round_trips_shipped_specs() {
    for (name, src) in all_shipped() {
        let f = parse(&src).unwrap();
        let text = print(&f);
        let g = parse(&text).unwrap_or_else(|d| {
            panic!(
                "{name}: reprint does not parse:\n{}",
                nhpid_spec::render(&d, &name, &text)
            )
        });
        assert_eq!(g.without_spans(), f.without_spans(), "{name}");
        // printing is idempotent
        assert_eq!(print(&g), text, "{name}");
        // and the reprint checks to the same system, modulo spans
        let (a, b) = (load_ok(&name, &src).system, load_ok(&name, &text).system);
        let values = |s: &nhpid_spec::System| {
            s.constraints
                .iter()
                .map(|c| c.value.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(values(&a), values(&b), "{name}");
        assert_eq!(a.morse.value, b.morse.value, "{name}");
        assert_eq!(
            (a.frame_names(), &a.initial, a.gains.kp),
            (b.frame_names(), &b.initial, b.gains.kp),
            "{name}"
        );
    }
}
