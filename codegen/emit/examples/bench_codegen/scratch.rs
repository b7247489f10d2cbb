//! Compile one generated file on its own and time its closed-loop RHS.
//!
//! A scratch workspace under the target directory holds a binary crate whose `src/sys.rs` is the
//! generated file and a minimal `nhpid` crate re-exporting `nhpid-runtime` as `runtime` (all that
//! generated code names), so a build compiles the generated code and nothing of the generator.
//! The first build compiles the dependencies; every timed build after it recompiles only `sys.rs`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

pub struct Scratch {
    dir: PathBuf,
}

pub struct Measured {
    pub build_s: f64,
    pub ns_per_rhs: f64,
    /// Instructions per `rhs` call (callgrind), when valgrind is installed.
    pub instr_per_rhs: Option<f64>,
    /// The same for the hand-written reference of this system, when there is one.
    pub hand_instr_per_rhs: Option<f64>,
}

/// The timing program: 64 states around the spec's initial state (coordinates and velocities
/// perturbed by a fixed LCG), median over 31 rounds of 200 passes.
const MAIN: &str = r#"mod sys {
    #![allow(dead_code)]
    include!("sys.rs");
}
use nhpid::runtime::System;
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let concrete = sys::TYPE::default();
    // `bench calls K [hand]`: K passes over the states and no timing, for callgrind; `hand`
    // runs the hand-written reference of the same system instead.
    let args: Vec<String> = std::env::args().collect();
    let hand: Option<Box<dyn System>> = HAND;
    // Through the trait object, as simulations and the hand-written comparison call it.
    let sys: &dyn System = match (args.get(3).map(String::as_str), &hand) {
        (Some("hand"), Some(h)) => h.as_ref(),
        _ => &concrete,
    };
    let s0 = sys::TYPE::initial_state();
    let mut seed = 0x1234_5678u64;
    let mut r = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let states: Vec<_> = (0..64)
        .map(|_| {
            let q: Vec<f64> = s0.q.iter().map(|x| x + 0.1 * r()).collect();
            let v: Vec<f64> = s0.v.iter().map(|_| r()).collect();
            let z: Vec<f64> = s0.z.iter().map(|_| 0.1 * r()).collect();
            (q, v, z)
        })
        .collect();
    let n = s0.v.len();
    let (mut vd, mut zd) = (vec![0.0; n], vec![0.0; n]);
    // `bench values`: the rhs at the first eight states, one line each (`q | v | z | v̇ | ż`),
    // for the differential check against the model's tapes.
    if args.get(1).map(String::as_str) == Some("values") {
        let show = |x: &[f64]| x.iter().map(|a| format!("{a:?}")).collect::<Vec<_>>().join(" ");
        for (q, v, z) in &states[..8] {
            sys.rhs(q, v, z, &mut vd, &mut zd).expect("rhs at a benchmark state");
            println!("{} | {} | {} | {} | {}", show(q), show(v), show(z), show(&vd), show(&zd));
        }
        return;
    }
    if args.get(1).map(String::as_str) == Some("calls") {
        let k: usize = args[2].parse().expect("a pass count");
        for _ in 0..k {
            for (q, v, z) in &states {
                sys.rhs(black_box(q), black_box(v), black_box(z), &mut vd, &mut zd)
                    .expect("rhs at a benchmark state");
                black_box(&vd);
            }
        }
        return;
    }
    let mut samples = Vec::new();
    for _ in 0..31 {
        let t = Instant::now();
        for _ in 0..200 {
            for (q, v, z) in &states {
                sys.rhs(black_box(q), black_box(v), black_box(z), &mut vd, &mut zd)
                    .expect("rhs at a benchmark state");
                black_box(&vd);
            }
        }
        samples.push(t.elapsed().as_nanos() as f64 / (200 * states.len()) as f64);
    }
    samples.sort_by(f64::total_cmp);
    println!("{}", samples[samples.len() / 2]);
}
"#;

impl Scratch {
    /// Creates the scratch workspace and builds its dependencies once.
    pub fn new() -> Scratch {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let target = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| root.join("target"));
        let dir = target.join("bench-codegen-scratch");
        let runtime = root.join("runtime").canonicalize().expect("runtime crate");
        let w = |p: &str, text: &str| {
            let p = dir.join(p);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        };
        w(
            "Cargo.toml",
            "[workspace]\nmembers = [\"bench\", \"nhpid\"]\nresolver = \"3\"\n\n\
             [profile.release]\ndebug = false\n",
        );
        w(
            "nhpid/Cargo.toml",
            &format!(
                "[package]\nname = \"nhpid\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n\
                 [dependencies]\nnhpid-runtime = {{ path = {:?} }}\n",
                runtime.display().to_string()
            ),
        );
        w("nhpid/src/lib.rs", "pub use nhpid_runtime as runtime;\n");
        w(
            "bench/Cargo.toml",
            "[package]\nname = \"bench\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n\
             [dependencies]\nnhpid = { path = \"../nhpid\" }\n",
        );
        let _ = std::fs::copy(root.join("Cargo.lock"), dir.join("Cargo.lock"));
        let s = Scratch { dir };
        // Dependencies, with a trivial system.
        let src = "system Warm { space x: R; metric diag(1); morse 0.5 * x^2; gains kp = 1, kd = 1, ki = 0; }";
        let g = nhpid_emit::generate(src, "warm.nhpid").unwrap();
        s.build(&g.code, "Warm", None);
        s
    }

    fn build(&self, code: &str, ty: &str, hand: Option<&str>) -> f64 {
        std::fs::create_dir_all(self.dir.join("bench/src")).unwrap();
        std::fs::write(self.dir.join("bench/src/sys.rs"), code).unwrap();
        let hand = match hand {
            Some(h) => format!("Some(Box::new(nhpid::runtime::reference::{h}::default()))"),
            None => "None".into(),
        };
        let main = MAIN.replace("TYPE", ty).replace("HAND", &hand);
        std::fs::write(self.dir.join("bench/src/main.rs"), main).unwrap();
        let t = Instant::now();
        let mut cargo = Command::new(env!("CARGO"));
        cargo
            .args(["build", "--release", "-q", "-p", "bench"])
            .current_dir(&self.dir)
            .env_remove("CARGO_TARGET_DIR");
        // `BENCH_RUSTFLAGS="-C target-cpu=x86-64-v3"` builds the scratch crate alone for a CPU
        // level (FMA fuses multiply–adds: fewer instructions), as the issue's C harness was.
        if let Some(flags) = std::env::var_os("BENCH_RUSTFLAGS") {
            cargo.env("RUSTFLAGS", flags);
        }
        let out = cargo.output().expect("cargo runs");
        assert!(
            out.status.success(),
            "scratch build failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        t.elapsed().as_secs_f64()
    }

    /// Builds `code` (whose system type is `ty`; `hand` names its hand-written reference in
    /// `nhpid_runtime::reference`, if any) and runs its timing program, then callgrind.
    pub fn run(&self, code: &str, ty: &str, hand: Option<&str>) -> Measured {
        let build_s = self.build(code, ty, hand);
        let bin = self.dir.join("target/release/bench");
        let out = Command::new(&bin)
            .output()
            .expect("the scratch binary runs");
        let ns_per_rhs = String::from_utf8_lossy(&out.stdout)
            .trim()
            .parse()
            .expect("the timing program prints ns per rhs");
        Measured {
            build_s,
            ns_per_rhs,
            instr_per_rhs: instructions_per_rhs(&bin, false),
            hand_instr_per_rhs: hand.and_then(|_| instructions_per_rhs(&bin, true)),
        }
    }
}

/// One line of the timing program's `values` mode: the state and the generated rhs there.
pub struct RhsValue {
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub z: Vec<f64>,
    pub v_dot: Vec<f64>,
    pub z_dot: Vec<f64>,
}

impl Scratch {
    /// The generated rhs of the last built system at the first eight benchmark states.
    pub fn values(&self) -> Vec<RhsValue> {
        let bin = self.dir.join("target/release/bench");
        let out = Command::new(&bin)
            .arg("values")
            .output()
            .expect("the scratch binary runs");
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(|l| {
                let parts: Vec<Vec<f64>> = l
                    .split('|')
                    .map(|p| {
                        p.split_whitespace()
                            .map(|x| x.parse().expect("a float"))
                            .collect()
                    })
                    .collect();
                let [q, v, z, v_dot, z_dot]: [Vec<f64>; 5] =
                    parts.try_into().expect("five parts per line");
                RhsValue {
                    q,
                    v,
                    z,
                    v_dot,
                    z_dot,
                }
            })
            .collect()
    }
}

/// Instructions per `rhs` call by callgrind: the difference between runs of 11 and 1 passes
/// over the 64 states, so start-up and state construction cancel. `None` without valgrind.
pub fn instructions_per_rhs(bin: &Path, hand: bool) -> Option<f64> {
    let collected = |passes: u32| -> Option<f64> {
        let mut c = Command::new("valgrind");
        c.args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
            .arg(bin)
            .args(["calls", &passes.to_string()]);
        if hand {
            c.arg("hand");
        }
        let out = c.output().ok()?;
        let err = String::from_utf8_lossy(&out.stderr);
        // `==PID== Collected : N`
        err.lines()
            .find_map(|l| {
                l.split_once("Collected :")
                    .map(|(_, n)| n.trim().to_string())
            })?
            .parse()
            .ok()
    };
    let (one, eleven) = (collected(1)?, collected(11)?);
    Some((eleven - one) / (10.0 * 64.0))
}
