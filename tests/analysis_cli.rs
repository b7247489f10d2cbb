//! Smoke tests of `nhpid certify`, `nhpid critical` and `nhpid sweep` through the binary.

use std::path::PathBuf;
use std::process::Command;

fn nhpid(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_nhpid"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("CI", "1")
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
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
            &["certify", "specs/unicycle.nhpid", "--compare", "4,1"],
            &quick[..],
        ]
        .concat(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("λ = sup") && out.contains("=> PASS"), "{out}");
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
    assert_eq!(code, 2, "failing gains exit with 2");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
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
