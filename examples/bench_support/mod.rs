//! What the benchmarks that write their tables (docs/perf/bench_simulate.md, docs/perf/bench_sweep.md) share:
//! medians, callgrind counts of the benchmark's own inner modes, the machine and date lines, and the
//! `--markdown` writer.
#![allow(dead_code)]

use std::time::{SystemTime, UNIX_EPOCH};

pub fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

/// Instructions callgrind counts for this executable run with `args` (`None` without valgrind).
pub fn callgrind_instructions(args: &[String]) -> Option<u64> {
    callgrind_instructions_of(&std::env::current_exe().ok()?, args)
}

/// Instructions callgrind counts inside the function `toggle` (and what it calls) when this
/// executable runs with `args`: what the rest of the run does (building a model, whose hash
/// maps iterate in a different order on every run) does not blur the count.
pub fn callgrind_instructions_in(toggle: &str, args: &[String]) -> Option<u64> {
    callgrind_run(
        &std::env::current_exe().ok()?,
        &[format!("--toggle-collect={toggle}")],
        args,
    )
}

/// Instructions callgrind counts for `exe` run with `args` (`None` without valgrind).
pub fn callgrind_instructions_of(exe: &std::path::Path, args: &[String]) -> Option<u64> {
    callgrind_run(exe, &[], args)
}

fn callgrind_run(exe: &std::path::Path, options: &[String], args: &[String]) -> Option<u64> {
    let out = std::process::Command::new("valgrind")
        .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
        .args(options)
        .arg(exe)
        .args(args)
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err.lines().find(|l| l.contains("Collected :"))?;
    line.rsplit(':').next()?.trim().parse().ok()
}

/// The CPU model and core count, from `/proc/cpuinfo`.
pub fn machine() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = info
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .map(str::trim)
        .unwrap_or("unknown CPU")
        .to_string();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!(
        "{model}, {cores} cores available, {}",
        std::env::consts::ARCH
    )
}

/// Today's date (UTC), `YYYY-MM-DD`.
pub fn today() -> String {
    let days = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() / 86_400) as i64;
    // Civil from days (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The value after `--markdown` on the command line, if any.
pub fn markdown_path() -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    let at = args.iter().position(|a| a == "--markdown")?;
    args.get(at + 1).cloned()
}

/// Collects the printed report; writes it as a whole file when `--markdown PATH` was given.
pub struct Report {
    text: String,
}

impl Report {
    pub fn new(title: &str, method: &str) -> Report {
        let mut r = Report {
            text: String::new(),
        };
        r.line(&format!("# {title}"));
        r.line("");
        r.line(&format!(
            "Written by its benchmark (do not edit by hand). Machine: {}. Date: {}.",
            machine(),
            today()
        ));
        r.line("");
        r.line(&format!("Method: {method}"));
        r.line("");
        r
    }

    /// Prints `s` and keeps it for the file.
    pub fn line(&mut self, s: &str) {
        println!("{s}");
        self.text.push_str(s);
        self.text.push('\n');
    }

    pub fn finish(self) {
        if let Some(path) = markdown_path() {
            std::fs::write(&path, &self.text).unwrap_or_else(|e| panic!("write {path}: {e}"));
            eprintln!("wrote {path}");
        }
    }
}
