//! `option parameters = fixed;` (and `nhpid generate --fixed-params`): the spec's parameters
//! compiled in as constants. The fixed system computes what the default one computes with the
//! spec's values; setting a fixed parameter is a clear error (generated code, interpreter and
//! `nhpid simulate --set` alike); gains stay settable.
//!
//! The fixed specs in `tests/data/` are the shipped specs plus the option line (checked below,
//! so they cannot drift); `nhpid::system!` compiles them here.

mod fixed_unicycle {
    #![allow(dead_code)]
    nhpid::system!("tests/data/unicycle_fixed.nhpid");
}
mod unicycle {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/unicycle.rs");
}
mod fixed_ntrailer_3 {
    #![allow(dead_code)]
    nhpid::system!("tests/data/ntrailer_3_fixed.nhpid");
}
mod ntrailer_3 {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/ntrailer_3.rs");
}

mod fixed_controller {
    nhpid::controller!("tests/data/unicycle_fixed.nhpid");
}
mod controller {
    nhpid::controller!("specs/unicycle.nhpid");
}

use crate::support::nhpid;
use nhpid::runtime::{LyapunovConstants, System, SystemError};
use std::path::Path;

const OPTION_LINE: &str = "    option parameters = fixed;\n";

fn root(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

#[test]
fn the_fixed_specs_are_the_shipped_ones_plus_the_option() {
    for (shipped, fixed) in [
        ("specs/unicycle.nhpid", "tests/data/unicycle_fixed.nhpid"),
        (
            "specs/ntrailer/ntrailer_3.nhpid",
            "tests/data/ntrailer_3_fixed.nhpid",
        ),
    ] {
        let s = read(shipped);
        let at = s.rfind('}').expect("closing brace");
        let expected = format!("{}{OPTION_LINE}{}", &s[..at], &s[at..]);
        assert_eq!(read(fixed), expected, "{fixed}");
    }
}

struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// `rhs`, `observe` and `lyapunov` of two systems at random states around `x0`, to `1e-12`
/// relative (folding a constant may round differently from computing with it).
#[track_caller]
fn agree(a: &dyn System, b: &dyn System, x0: &nhpid::runtime::State) {
    let mut r = Lcg(0x5eed);
    let n = x0.v.len();
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * (1.0 + x.abs().max(y.abs()));
    let c = LyapunovConstants {
        alpha: 0.1,
        beta: 0.05,
        gamma: 0.2,
        sigma: 0.01,
    };
    for _ in 0..200 {
        let q: Vec<f64> = x0.q.iter().map(|x| x + 0.3 * r.next()).collect();
        let v: Vec<f64> = (0..n).map(|_| r.next()).collect();
        let z: Vec<f64> = (0..n).map(|_| 0.1 * r.next()).collect();
        let (mut va, mut za, mut vb, mut zb) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        a.rhs(&q, &v, &z, &mut va, &mut za).unwrap();
        b.rhs(&q, &v, &z, &mut vb, &mut zb).unwrap();
        for (x, y) in va.iter().chain(&za).zip(vb.iter().chain(&zb)) {
            assert!(close(*x, *y), "rhs {x} vs {y} at q = {q:?}");
        }
        let (oa, ob) = (
            a.observe(&q, &v, &z).unwrap(),
            b.observe(&q, &v, &z).unwrap(),
        );
        assert!(close(oa.morse, ob.morse) && close(oa.kinetic_energy, ob.kinetic_energy));
        for (x, y) in oa.control.iter().zip(&ob.control) {
            assert!(close(*x, *y), "control {x} vs {y}");
        }
        let (wa, wb) = (
            a.lyapunov(&q, &v, &z, &c).unwrap(),
            b.lyapunov(&q, &v, &z, &c).unwrap(),
        );
        assert!(close(wa, wb), "W {wa} vs {wb}");
    }
}

#[test]
fn a_fixed_system_agrees_with_the_default_one() {
    let x0 = unicycle::Unicycle::initial_state();
    agree(
        &fixed_unicycle::Unicycle::default(),
        &unicycle::Unicycle::default(),
        &x0,
    );
    let x0 = ntrailer_3::Ntrailer3::initial_state();
    agree(
        &fixed_ntrailer_3::Ntrailer3::default(),
        &ntrailer_3::Ntrailer3::default(),
        &x0,
    );
    // Gains stay settable, and agree once set on both.
    let mut a = fixed_ntrailer_3::Ntrailer3::default();
    let mut b = ntrailer_3::Ntrailer3::default();
    a.set_param("kp", 7.0).unwrap();
    b.set_param("kp", 7.0).unwrap();
    agree(&a, &b, &x0);
}

#[test]
fn setting_a_fixed_parameter_is_an_error() {
    let mut s = fixed_unicycle::Unicycle::default();
    assert_eq!(
        s.set_param("m", 2.0),
        Err(SystemError::FixedParam { name: "m".into() })
    );
    let message = s.set_param("J", 2.0).unwrap_err().to_string();
    assert!(message.contains("parameter `J` is fixed"), "{message}");
    assert!(message.contains("option parameters = fixed"), "{message}");
    // Nothing changed; the constants are still reported, next to the gains.
    assert_eq!(s, fixed_unicycle::Unicycle::default());
    let params = s.params();
    assert!(params.contains(&("m".to_string(), 1.0)), "{params:?}");
    assert!(params.contains(&("kp".to_string(), 20.0)), "{params:?}");
    assert_eq!(fixed_unicycle::Unicycle::FIXED_PARAMS, ["m", "J"]);
    // An unknown name is still unknown, listing what can be set.
    let e = s.set_param("mass", 2.0).unwrap_err().to_string();
    assert!(
        e.contains("unknown parameter `mass`; the system has: kp, kd, ki"),
        "{e}"
    );
}

#[test]
fn the_interpreter_refuses_a_fixed_parameter_too() {
    let loaded = nhpid::load::model_from_path(root("tests/data/unicycle_fixed.nhpid")).unwrap();
    let mut sys = nhpid::interp::TapeSystem::new(&loaded.model).unwrap();
    assert_eq!(
        sys.set_param("m", 2.0),
        Err(SystemError::FixedParam { name: "m".into() })
    );
    sys.set_param("kd", 3.0).unwrap();
}

#[test]
fn simulate_set_of_a_fixed_parameter_is_a_clear_error() {
    let out = nhpid(&[
        "simulate",
        "tests/data/unicycle_fixed.nhpid",
        "--t-end",
        "0.1",
        "--set",
        "m=2",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("parameter `m` is fixed"), "{err}");
    let out = nhpid(&[
        "simulate",
        "tests/data/unicycle_fixed.nhpid",
        "--t-end",
        "0.1",
        "--set",
        "kp=10",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_generate_flag_is_the_option() {
    let by_flag = nhpid(&["generate", "specs/unicycle.nhpid", "--fixed-params"]);
    let by_option = nhpid(&["generate", "tests/data/unicycle_fixed.nhpid"]);
    assert!(by_flag.status.success() && by_option.status.success());
    let flag = String::from_utf8(by_flag.stdout).unwrap();
    let option = String::from_utf8(by_option.stdout)
        .unwrap()
        .replace("tests/data/unicycle_fixed.nhpid", "specs/unicycle.nhpid");
    assert_eq!(flag, option);
    assert!(flag.contains("let m = 1.0;"));
    assert!(!flag.contains("self.m"));
    // The controller folds them too.
    let c = nhpid(&[
        "generate",
        "specs/unicycle.nhpid",
        "--controller",
        "--fixed-params",
    ]);
    let c = String::from_utf8(c.stdout).unwrap();
    assert!(
        c.contains("let m = 1.0;") && !c.contains("pub m: f64"),
        "{c}"
    );
}

#[test]
fn fixing_nothing_is_a_warning() {
    let src = "system S { space x: R; metric diag(1); morse 0.5 * x^2; \
               gains kp = 1, kd = 1, ki = 0; option parameters = fixed; }";
    let checked = nhpid_spec::load(src).unwrap();
    let codes: Vec<&str> = checked.warnings.iter().map(|d| d.code).collect();
    assert_eq!(codes, [nhpid_spec::codes::NOTHING_TO_FIX]);
    let with_param = "system S { space x: R; param k = 2; metric diag(k); morse 0.5 * x^2; \
                      gains kp = 1, kd = 1, ki = 0; option parameters = fixed; }";
    assert!(nhpid_spec::load(with_param).unwrap().warnings.is_empty());
}

#[test]
fn a_fixed_controller_agrees_with_the_default_one() {
    let mut a = fixed_controller::UnicycleController::new();
    let mut b = controller::UnicycleController::new();
    assert_eq!(
        fixed_controller::UnicycleController::PARAMS,
        ["kp", "kd", "ki"]
    );
    assert_eq!(a.param("m"), Some(1.0));
    assert_eq!(
        a.set_param("m", 2.0),
        Err(fixed_controller::ControlError::UnknownParam)
    );
    let mut r = Lcg(7);
    for _ in 0..50 {
        let q = [r.next(), r.next(), 3.0 * r.next()];
        let v = [r.next(), r.next(), r.next()];
        let (ya, yb) = (
            a.update(&q, &v, 0.01).unwrap(),
            b.update(&q, &v, 0.01).unwrap(),
        );
        for (x, y) in ya.gamma.iter().zip(&yb.gamma) {
            assert!((x - y).abs() <= 1e-12 * (1.0 + x.abs()), "{x} vs {y}");
        }
    }
}
