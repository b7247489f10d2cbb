//! Smoke tests of `nhpid certify`, `nhpid critical` and `nhpid sweep` through the binary.

use crate::support::{command, status_and_text};
use std::path::PathBuf;

fn nhpid(args: &[&str]) -> (i32, String, String) {
    status_and_text(&command(args).env("CI", "1").output().expect("runs"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nhpid-analysis-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn certify_text_and_json() {
    let quick = [
        "--samples",
        "60",
        "--refine",
        "1",
        "--direct-samples",
        "10",
        "--runs",
        "1",
        "--t-end",
        "1",
    ];
    let (code, out, err) = nhpid(
        &[
            &["certify", "specs/unicycle.nhpid", "--compare", "4,1"][..],
            &[
                "--box",
                "x=-1:1",
                "--box",
                "y=-1:1",
                "--box",
                "theta=-0.7:0.7",
            ][..],
            &quick[..],
        ]
        .concat(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("λ = sup") && out.contains("=> PASS"), "{out}");
    assert!(
        out.lines()
            .last()
            .unwrap()
            .starts_with("verdict: CERTIFIED (exit 0)"),
        "{out}"
    );
    // The default box holds the saddle θ = π of C: a confirmed counterexample, exit 1.
    let (code, out, _) = nhpid(&[&["certify", "specs/unicycle.nhpid"], &quick[..]].concat());
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("verdict: VIOLATION") && out.contains("CONFIRMED"),
        "{out}"
    );
    let (code, out, _) = nhpid(
        &[
            &[
                "certify",
                "specs/unicycle.nhpid",
                "--json",
                "--set",
                "kp=0.1",
            ],
            &quick[..],
        ]
        .concat(),
    );
    assert_eq!(code, 1, "failing gains exit with 1");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["verdict"], "violation");
    assert_eq!(v["check"]["pass"], false);
    assert_eq!(v["proposal"]["pass"], true);
    let (code, _, err) = nhpid(&["certify", "specs/unicycle.nhpid", "--box", "nope=0:1"]);
    assert_eq!(code, 1);
    assert!(err.contains("nope"), "{err}");
}

#[test]
fn critical_json() {
    let (code, out, err) = nhpid(&[
        "critical",
        "specs/unicycle.nhpid",
        "--starts",
        "8",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["dimensions"][0][0], 1);
}

#[test]
fn sweep_shards_and_merge() {
    let common = [
        "sweep",
        "specs/unicycle.nhpid",
        "--samples",
        "6",
        "--t-end",
        "1",
        "--seed",
        "3",
    ];
    let files: Vec<PathBuf> = (0..2).map(|i| tmp(&format!("shard{i}.json"))).collect();
    for (i, f) in files.iter().enumerate() {
        let shard = format!("{i}/2");
        let (code, _, err) = nhpid(
            &[
                &common[..],
                &["--shard", &shard, "--json", f.to_str().unwrap()],
            ]
            .concat(),
        );
        assert_eq!(code, 0, "{err}");
    }
    let whole = tmp("whole.json");
    let svg = tmp("whole.svg");
    let (code, out, err) = nhpid(
        &[
            &common[..],
            &[
                "--json",
                whole.to_str().unwrap(),
                "--svg",
                svg.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("converged"), "{out}");
    let merged = tmp("merged.json");
    let (code, _, err) = nhpid(&[
        "sweep",
        "--merge",
        files[0].to_str().unwrap(),
        files[1].to_str().unwrap(),
        "--json",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read_to_string(&merged).unwrap(),
        std::fs::read_to_string(&whole).unwrap()
    );
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<circle"));
}

#[test]
fn certify_refuses_undefined_constants_and_flags_a_loop_outside_the_theorem() {
    let bin = env!("CARGO_BIN_EXE_nhpid");
    let root = env!("CARGO_MANIFEST_DIR");
    let run = |args: &[&str]| {
        std::process::Command::new(bin)
            .args(args)
            .current_dir(root)
            .output()
            .unwrap()
    };
    // χ₀ = the set point alone: λ is 0/0 everywhere.
    let o = run(&[
        "certify",
        "specs/unicycle.nhpid",
        "--box",
        "x=0:0",
        "--box",
        "y=0:0",
        "--box",
        "theta=0:0",
        "--samples",
        "20",
        "--refine",
        "1",
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("undefined on this χ₀"));
    // A constant disturbance is outside the theorem: not certified, and said so.
    let spec = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("disturbed.nhpid");
    let src = std::fs::read_to_string(format!("{root}/specs/unicycle.nhpid")).unwrap();
    std::fs::write(
        &spec,
        src.replace("initial x", "disturbance dx = 0.3;\n    initial x"),
    )
    .unwrap();
    let o = run(&[
        "certify",
        spec.to_str().unwrap(),
        "--samples",
        "20",
        "--refine",
        "1",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    if o.status.code() == Some(2) && out.contains("does not apply") {
        return;
    }
    panic!(
        "status {:?}: {out}{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A rotation's range is a ball about the identity: `Q=0:ANGLE`. A nonzero lower end used to be
/// dropped without a word (`Q=1:2` sampled the 2-rad ball); now it is refused.
#[test]
fn a_rotation_range_must_start_at_zero() {
    let (code, _, err) = nhpid(&["critical", "specs/spherical_robot.nhpid", "--box", "Q=1:2"]);
    assert_ne!(code, 0);
    assert!(err.contains("Q=0:ANGLE"), "{err}");
}
