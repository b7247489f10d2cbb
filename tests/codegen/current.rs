//! The committed generated files (`nhpid_emit::SHIPPED`) are the one golden of the generated
//! artefact: each holds exactly, byte for byte, what the generator prints for its spec now.
//! Where rustfmt is installed, rustfmt leaves everything the generator prints (every spec in
//! `specs/`, the standalone controllers in f64 and f32) byte for byte as it is: the layout is
//! prettyplease's, and the emitted module carries `#[rustfmt::skip]`, so a user's `cargo fmt`
//! never fights `nhpid generate --check`.

const REGENERATE: &str = "cargo run -p nhpid-emit --example regenerate";

use nhpid_emit::SHIPPED;
use std::io::Write as _;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn root(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

#[track_caller]
fn generated(index: usize) -> String {
    let (spec, _) = SHIPPED[index];
    let src = std::fs::read_to_string(root(spec)).expect("spec");
    nhpid_emit::generate(&src, spec)
        .unwrap_or_else(|d| panic!("{}", nhpid_spec::render(&d, spec, &src)))
        .code
}

/// The index in `SHIPPED` of the file generated from `spec`.
#[track_caller]
fn index_of(spec: &str) -> usize {
    SHIPPED
        .iter()
        .position(|(s, _)| *s == spec)
        .unwrap_or_else(|| panic!("{spec} is not in SHIPPED"))
}

#[track_caller]
fn current(spec: &str) {
    let index = index_of(spec);
    let file = SHIPPED[index].1;
    assert!(
        nhpid_emit::is_current(root(file), &generated(index)).expect("read"),
        "stale generated file {file}: regenerate with `{REGENERATE}`"
    );
}

// One test per file, so the test harness runs them in parallel.
#[test]
fn unicycle_is_current() {
    current("specs/unicycle.nhpid");
}
#[test]
fn diffdrive_is_current() {
    current("specs/diffdrive.nhpid");
}
#[test]
fn spherical_robot_is_current() {
    current("specs/spherical_robot.nhpid");
}
#[test]
fn ntrailer_1_3_are_current() {
    current("specs/ntrailer/ntrailer_1.nhpid");
    current("specs/ntrailer/ntrailer_3.nhpid");
}

#[test]
fn only_the_listed_files_are_committed() {
    let mut on_disk: Vec<String> = std::fs::read_dir(root("examples/generated"))
        .expect("examples/generated")
        .map(|e| {
            format!(
                "examples/generated/{}",
                e.unwrap().file_name().to_string_lossy()
            )
        })
        .collect();
    on_disk.sort();
    // The standalone controllers are checked in tests/codegen/controller.rs.
    let mut listed: Vec<String> = SHIPPED
        .iter()
        .chain(nhpid_emit::SHIPPED_CONTROLLERS)
        .map(|(_, f)| f.to_string())
        .collect();
    listed.sort();
    assert_eq!(
        on_disk, listed,
        "examples/generated/ vs nhpid_emit::SHIPPED"
    );
}

/// `rustfmt --edition 2024` of `code`, or `None` when rustfmt is not installed. A run past
/// `deadline` is killed and reaped (no orphan) and reported as an error.
fn rustfmt(code: &str, deadline: Duration) -> Option<Result<String, String>> {
    let mut child = Command::new("rustfmt")
        .args(["--edition", "2024", "--emit", "stdout", "--quiet"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let mut stdin = child.stdin.take().expect("piped stdin");
    let input = code.to_string();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let mut stdout = child.stdout.take().expect("piped stdout");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut s).map(|_| s)
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait on rustfmt") {
            break status;
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return Some(Err(format!("rustfmt ran past {deadline:?}: killed")));
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let _ = writer.join();
    let out = reader.join().expect("reader").map_err(|e| e.to_string());
    Some(out.and_then(|s| {
        if status.success() {
            Ok(s)
        } else {
            Err(format!("rustfmt failed: {status}"))
        }
    }))
}

/// Every spec in `specs/` (name, text), sorted.
fn shipped_specs() -> Vec<(String, String)> {
    let mut specs: Vec<(String, String)> = std::fs::read_dir(root("specs"))
        .expect("specs/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "nhpid"))
        .map(|p| {
            let name = format!("specs/{}", p.file_name().unwrap().to_string_lossy());
            (name, std::fs::read_to_string(&p).expect("spec"))
        })
        .collect();
    specs.sort();
    specs
}

/// What the generator prints for `src`: the simulation module and the standalone controller in
/// f64 and f32, each with a name for messages.
fn outputs(label: &str, src: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let g = nhpid_emit::generate(src, label)
        .unwrap_or_else(|d| panic!("{}", nhpid_spec::render(&d, label, src)));
    out.push((label.to_string(), g.code));
    for float in [nhpid_emit::Float::F64, nhpid_emit::Float::F32] {
        let options = nhpid_emit::ControllerOptions {
            float,
            ..Default::default()
        };
        let g = nhpid_emit::generate_controller(src, label, &options)
            .unwrap_or_else(|d| panic!("{}", nhpid_spec::render(&d, label, src)));
        out.push((format!("{label} (controller, {float:?})"), g.code));
    }
    out
}

/// Asserts rustfmt leaves every output of `specs` unchanged, byte for byte; the first differing
/// line is reported. Skips (with a note) where rustfmt is not installed.
fn assert_rustfmt_leaves_alone(specs: &[(String, String)]) {
    for (label, src) in specs {
        for (name, code) in outputs(label, src) {
            let Some(formatted) = rustfmt(&code, Duration::from_secs(300)) else {
                eprintln!(
                    "rustfmt is not installed: skipped (install it with `rustup component add rustfmt`)"
                );
                return;
            };
            let formatted = formatted.unwrap_or_else(|e| panic!("{name}: {e}"));
            if let Some(line) = first_difference(&code, &formatted) {
                panic!(
                    "{name}: rustfmt would change the file from line {}:\n  printed: {:?}\n  rustfmt: {:?}",
                    line + 1,
                    code.lines().nth(line),
                    formatted.lines().nth(line)
                );
            }
        }
    }
}

/// The index of the first line where `a` and `b` differ, if they differ.
fn first_difference(a: &str, b: &str) -> Option<usize> {
    (a != b).then(|| {
        a.lines()
            .zip(b.lines())
            .position(|(x, y)| x != y)
            .unwrap_or(a.lines().count().min(b.lines().count()))
    })
}

#[test]
fn rustfmt_leaves_every_spec_and_controller_alone() {
    assert_rustfmt_leaves_alone(&shipped_specs());
}

/// The attribute is what keeps rustfmt out: without it, rustfmt relayouts the module
/// (prettyplease and rustfmt break long lines differently).
#[test]
fn without_the_skip_attribute_rustfmt_would_relayout() {
    let code = generated(index_of("specs/unicycle.nhpid"));
    assert_eq!(code.matches("#[rustfmt::skip]\n").count(), 2, "{code}");
    let bare = code.replace("#[rustfmt::skip]\n", "");
    let Some(formatted) = rustfmt(&bare, Duration::from_secs(300)) else {
        eprintln!("rustfmt is not installed: skipped");
        return;
    };
    let formatted = formatted.expect("rustfmt");
    assert!(first_difference(&bare, &formatted).is_some());
    assert!(nhpid_emit::same_code(&bare, &formatted));
}
