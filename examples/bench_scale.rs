//! How `nhpid check`, `nhpid generate` and the tape-backed `nhpid simulate` scale with the
//! N-trailer's N, for one or more builds of the command (before/after a change).
//!
//! ```sh
//! cp target/release/nhpid /tmp/nhpid_before          # on the commit before the change
//! cargo build --release                              # on the commit after it
//! cargo run --example bench_scale -- \
//!     --bin before@COMMIT=/tmp/nhpid_before --bin after@COMMIT=target/release/nhpid \
//!     --n 16,24,32,48,64 --rounds 3 --callgrind 16 --markdown docs/perf/scale.md
//! ```
//!
//! `--bin NAME@COMMIT=PATH` names a build by what it is and the commit it was built from (the
//! page says `NAME (commit COMMIT)`); the driver itself only starts processes and parses their
//! output, so its own profile does not matter (the page states it, and the command it was run
//! with).
//!
//! Each round runs every build once per command and N, interleaved (so a load change on the
//! machine hits every build alike); the table gives medians over the rounds of the wall time and
//! the peak resident set size that `/usr/bin/time -v` reports, the simulator's own time per
//! closed-loop rhs evaluation (the run's simulation time over its rhs count, as `simulate`
//! prints them), and, for the N listed after `--callgrind`, callgrind's instruction count of
//! `check`.

use std::path::{Path, PathBuf};
use std::process::Command;

struct Args {
    bins: Vec<(String, PathBuf)>,
    ns: Vec<usize>,
    rounds: usize,
    callgrind: Vec<usize>,
    markdown: Option<PathBuf>,
    t_end: f64,
}

fn parse_list(s: &str) -> Vec<usize> {
    s.split(',').filter_map(|x| x.trim().parse().ok()).collect()
}

fn args() -> Result<Args, String> {
    let mut a = Args {
        bins: Vec::new(),
        ns: vec![16, 24, 32, 48, 64],
        rounds: 3,
        callgrind: Vec::new(),
        markdown: None,
        t_end: 0.5,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("`{flag}` needs a value"));
        match flag.as_str() {
            "--bin" => {
                let v = value()?;
                let (name, path) = v.split_once('=').ok_or("`--bin NAME@COMMIT=PATH`")?;
                let name = match name.split_once('@') {
                    Some((name, commit)) => format!("{name} (commit {commit})"),
                    None => name.to_string(),
                };
                a.bins.push((name, PathBuf::from(path)));
            }
            "--n" => a.ns = parse_list(&value()?),
            "--rounds" => a.rounds = value()?.parse().map_err(|_| "`--rounds` needs a count")?,
            "--callgrind" => a.callgrind = parse_list(&value()?),
            "--markdown" => a.markdown = Some(PathBuf::from(value()?)),
            "--t-end" => a.t_end = value()?.parse().map_err(|_| "`--t-end` needs seconds")?,
            _ => return Err(format!("unknown argument `{flag}`")),
        }
    }
    if a.bins.is_empty() {
        a.bins
            .push(("current".into(), PathBuf::from("target/release/nhpid")));
    }
    Ok(a)
}

/// Wall seconds and peak RSS (MB) of one run under `/usr/bin/time -v`, and its stdout.
fn timed(bin: &Path, args: &[&str]) -> Result<(f64, f64, String), String> {
    let out = Command::new("/usr/bin/time")
        .arg("-v")
        .arg(bin)
        .args(args)
        .output()
        .map_err(|e| format!("/usr/bin/time: {e}"))?;
    let err = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        return Err(format!("{} {}: {err}", bin.display(), args.join(" ")));
    }
    let field = |name: &str| {
        err.lines()
            .find_map(|l| l.trim().strip_prefix(name))
            .map(str::trim)
            .ok_or(format!("no `{name}` in /usr/bin/time's output"))
    };
    let wall = field("Elapsed (wall clock) time (h:mm:ss or m:ss):")?;
    let secs = wall
        .split(':')
        .try_fold(0.0, |acc, p| p.parse::<f64>().map(|x| acc * 60.0 + x))
        .map_err(|_| format!("wall time `{wall}`"))?;
    let kb: f64 = field("Maximum resident set size (kbytes):")?
        .parse()
        .map_err(|_| "peak RSS".to_string())?;
    Ok((
        secs,
        kb / 1024.0,
        String::from_utf8_lossy(&out.stdout).into(),
    ))
}

/// Milliseconds per rhs evaluation from `simulate`'s summary line
/// (`… after S steps, R rhs evaluations (T ms)`).
fn per_rhs_ms(stdout: &str) -> Option<f64> {
    let line = stdout.lines().find(|l| l.contains("rhs evaluations ("))?;
    let (head, tail) = line.split_once(" rhs evaluations (")?;
    let count: f64 = head.rsplit(' ').next()?.parse().ok()?;
    let ms: f64 = tail.split(' ').next()?.parse().ok()?;
    Some(ms / count)
}

fn callgrind(bin: &Path, args: &[&str]) -> Option<u64> {
    let out_file = std::env::temp_dir().join(format!("bench_scale.{}.cg", std::process::id()));
    let out = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out_file.display()))
        .arg(bin)
        .args(args)
        .output()
        .ok()?;
    let _ = std::fs::remove_file(&out_file);
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err.lines().find(|l| l.contains("Collected :"))?;
    line.rsplit(' ').next()?.trim().parse().ok()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[derive(Default, Clone)]
struct Cell {
    check: Vec<(f64, f64)>,
    generate: Vec<(f64, f64)>,
    rhs_ms: Vec<f64>,
    instructions: Option<u64>,
}

fn main() {
    let args = match args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let dir = std::env::temp_dir().join(format!("bench_scale.{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let specs: Vec<PathBuf> = args
        .ns
        .iter()
        .map(|&n| {
            let p = dir.join(format!("ntrailer_{n}.nhpid"));
            std::fs::write(&p, nhpid_spec::ntrailer::spec(n)).expect("write the spec");
            p
        })
        .collect();
    let out_rs = dir.join("generated.rs");
    let out_rs = out_rs.to_str().expect("a UTF-8 path");
    let t_end = args.t_end.to_string();
    let mut cells = vec![vec![Cell::default(); args.bins.len()]; args.ns.len()];
    for round in 0..args.rounds {
        for (i, spec) in specs.iter().enumerate() {
            let spec = spec.to_str().expect("a UTF-8 path");
            for (b, (name, bin)) in args.bins.iter().enumerate() {
                eprintln!("round {round}: N = {} with {name}", args.ns[i]);
                let run = |a: &[&str]| {
                    timed(bin, a).unwrap_or_else(|e| {
                        eprintln!("error: {e}");
                        std::process::exit(1)
                    })
                };
                let (s, mb, _) = run(&["check", spec]);
                cells[i][b].check.push((s, mb));
                let (s, mb, _) = run(&["generate", spec, "-o", out_rs]);
                cells[i][b].generate.push((s, mb));
                let (_, _, out) = run(&["simulate", spec, "--t-end", &t_end]);
                if let Some(ms) = per_rhs_ms(&out) {
                    cells[i][b].rhs_ms.push(ms);
                }
            }
        }
    }
    for (i, spec) in specs.iter().enumerate() {
        if args.callgrind.contains(&args.ns[i]) {
            let spec = spec.to_str().expect("a UTF-8 path");
            for (b, (_, bin)) in args.bins.iter().enumerate() {
                cells[i][b].instructions = callgrind(bin, &["check", spec]);
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    let mut md = String::from("# Scale: check, generate and simulate on the N-trailer\n\n");
    md.push_str(&format!(
        "Written by `{}` (the driver built in {}; it times the builds below). Wall time and peak \
         RSS from `/usr/bin/time -v`, medians over interleaved rounds; ms/rhs is `simulate`'s own \
         time over its rhs count; instructions are callgrind's for `check`.\n\n",
        command_line(),
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
    ));
    let builds: Vec<String> = args
        .bins
        .iter()
        .map(|(n, p)| format!("{n} = `{}`", p.display()))
        .collect();
    md.push_str(&format!(
        "Builds: {}. Rounds: {}. Simulated time per run: {} s. Machine: {}. Date: {}.\n\n",
        builds.join(", "),
        args.rounds,
        args.t_end,
        machine(),
        date()
    ));
    md.push_str("| N | build | check s | check MB | generate s | generate MB | simulate ms/rhs | check instructions |\n");
    md.push_str("|---|---|---|---|---|---|---|---|\n");
    for (i, n) in args.ns.iter().enumerate() {
        for (b, (name, _)) in args.bins.iter().enumerate() {
            let c = &cells[i][b];
            let med = |v: &[(f64, f64)], k: usize| {
                median(v.iter().map(|x| if k == 0 { x.0 } else { x.1 }).collect())
            };
            let rhs = if c.rhs_ms.is_empty() {
                "–".to_string()
            } else {
                format!("{:.3}", median(c.rhs_ms.clone()))
            };
            let ins = c
                .instructions
                .map_or("–".to_string(), |x| format!("{:.3} G", x as f64 / 1e9));
            md.push_str(&format!(
                "| {n} | {name} | {:.2} | {:.0} | {:.2} | {:.0} | {rhs} | {ins} |\n",
                med(&c.check, 0),
                med(&c.check, 1),
                med(&c.generate, 0),
                med(&c.generate, 1),
            ));
        }
    }
    print!("{md}");
    if let Some(path) = args.markdown {
        std::fs::write(&path, &md).expect("write the markdown");
        eprintln!("wrote {}", path.display());
    }
}

/// The command this run was started with, as `cargo run` takes it.
fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let profile = if cfg!(debug_assertions) {
        ""
    } else {
        " --release"
    };
    format!(
        "cargo run{profile} --example bench_scale -- {}",
        args.join(" ")
    )
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {cores} cores")
}

fn date() -> String {
    Command::new("date")
        .args(["-u", "+%Y-%m-%d"])
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default()
}
