//! Property tests of the sampled-run flags of `nhpid simulate` (`--sample-rate`, `--saturate`,
//! `--t-end`, with and without `--json -`): whatever the values, the command ends within a
//! deadline with exit 0, 1 or 2, never panics, prints no runaway number (no 20-digit run), and
//! a run that exits 0 has finite samples whose held integral state stayed near `D` and whose
//! energy did not run away — a diverging loop is an error, not a success.
//!
//! CI runs a small number of cases; set `NHPID_PROPTEST_CASES` for a longer local run.

use proptest::prelude::*;
use std::time::Duration;

fn cases(default: u32) -> u32 {
    std::env::var("NHPID_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

const SPECS: &[(&str, &[&str])] = &[
    ("specs/unicycle.nhpid", &["dx", "dy", "dtheta"]),
    ("specs/diffdrive.nhpid", &["tau_r", "tau_l"]),
    ("specs/unicycle_se2.nhpid", &["vx", "vy", "w"]),
];
const RATES: &[&str] = &[
    "0", "-1", "nan", "inf", "1e-300", "0.01", "0.5", "2", "3", "7.5", "20", "100", "1e4", "1e7",
    "1e300",
];
const T_ENDS: &[&str] = &["0.001", "0.5", "3"];
const LIMITS: &[&str] = &["0", "1e-300", "0.05", "0.3", "3", "1e300", "-1", "nan"];

use crate::support::deadline::nhpid_within;

fn longest_digit_run(s: &str) -> usize {
    s.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

fn norm(v: &serde_json::Value) -> f64 {
    v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_f64())
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt()
        })
        .unwrap_or(0.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(12)))]

    #[test]
    fn sampled_runs_end_clearly_and_never_succeed_diverged(
        spec in 0..SPECS.len(),
        rate in prop::sample::select(RATES),
        t_end in prop::sample::select(T_ENDS),
        limits in prop::collection::vec((0usize..3, prop::sample::select(LIMITS)), 0..3),
        json in any::<bool>(),
    ) {
        let (path, commands) = SPECS[spec];
        let mut args: Vec<String> = ["simulate", path, "--t-end", t_end, "--sample-rate", rate]
            .iter()
            .map(|s| s.to_string())
            .collect();
        for (i, l) in &limits {
            args.push("--saturate".into());
            args.push(format!("{}={l}", commands[i % commands.len()]));
        }
        if json {
            args.extend(["--json".to_string(), "-".to_string()]);
        }
        let o = nhpid_within(&args, Duration::from_secs(120))
            .unwrap_or_else(|| panic!("nhpid {args:?} did not end within 120 s"));
        let (out, err) = (
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        );
        let code = o.status.code();
        prop_assert!(matches!(code, Some(0..=2)), "{args:?}: exit {code:?}\n{err}");
        prop_assert!(!err.contains("panicked"), "{args:?}: {err}");
        prop_assert!(longest_digit_run(&err) < 20, "{args:?}: {err}");
        if code != Some(0) {
            prop_assert!(err.contains("error"), "{args:?}: exit {code:?} without an error: {err}");
            return Ok(());
        }
        prop_assert!(longest_digit_run(&out) < 20 || json, "{args:?}: {out}");
        if json {
            let v: serde_json::Value = serde_json::from_str(out.trim())
                .map_err(|e| TestCaseError::fail(format!("{args:?}: {e}\n{out}")))?;
            let samples = v["samples"].as_array().expect("samples");
            prop_assert!(!samples.is_empty());
            let first_kinetic = samples[0]["kinetic_energy"].as_f64().unwrap();
            for s in samples {
                for key in ["V", "kinetic_energy", "integral_residual", "constraint_residual"] {
                    let x = s[key].as_f64();
                    prop_assert!(x.is_some_and(f64::is_finite), "{args:?}: {key} = {:?}", s[key]);
                }
                let (r, z) = (s["integral_residual"].as_f64().unwrap(), norm(&s["z"]));
                prop_assert!(r <= 0.25 * (1.0 + z), "{args:?}: |A z| = {r} at t = {}", s["t"]);
                // the unicycles start at rest with V(0) < 1 and k_p = 20: an energy far above
                // that is a divergence the run must not report as a success
                let k = s["kinetic_energy"].as_f64().unwrap();
                prop_assert!(k <= 4.0 * (first_kinetic + 20.0), "{args:?}: kinetic energy {k}");
            }
        }
    }
}
