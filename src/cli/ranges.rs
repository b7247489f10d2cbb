//! Value parsers for numeric flags: a value outside its range is a usage error naming the
//! range, before anything runs. Negative numbers are values (`--t-end -1` reaches these parsers
//! and gets "must be positive", not clap's "unexpected argument").

/// A finite number `> 0`.
pub fn positive(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(format!("must be a positive number, got {x}"))
    }
}

/// A finite number `≥ 0`.
pub fn non_negative(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(format!("must be zero or positive, got {x}"))
    }
}

/// A count `≥ 1`.
pub fn count(s: &str) -> Result<usize, String> {
    match s.trim().parse::<i128>() {
        Ok(n) if n >= 1 && n <= usize::MAX as i128 => Ok(n as usize),
        Ok(n) => Err(format!("must be at least 1, got {n}")),
        Err(_) => Err(format!("`{s}` is not a whole number")),
    }
}

fn number(s: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("must be finite, got {x}"))
    }
}

/// One item of `--at`: a time, or `START:STEP:END` (every `STEP` from `START` up to `END`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum At {
    Time(f64),
    Grid { start: f64, step: f64, end: f64 },
}

/// At most this many report times (a typo such as `0:1e-9:30` is an error, not 30 GB).
pub const MAX_REPORT_TIMES: usize = 10_000_000;

/// Parses one comma-separated item of `--at`.
pub fn at(s: &str) -> Result<At, String> {
    let parts: Vec<&str> = s.split(':').collect();
    match parts[..] {
        [t] => non_negative(t).map(At::Time),
        [start, step, end] => {
            let (start, step, end) = (non_negative(start)?, positive(step)?, non_negative(end)?);
            if end < start {
                return Err(format!(
                    "START:STEP:END needs START ≤ END, got {start} > {end}"
                ));
            }
            if (end - start) / step > MAX_REPORT_TIMES as f64 {
                return Err(format!(
                    "{s} gives more than {MAX_REPORT_TIMES} report times; take a larger step"
                ));
            }
            Ok(At::Grid { start, step, end })
        }
        _ => Err(format!(
            "`{s}`: give a time or START:STEP:END, e.g. 0:0.1:30"
        )),
    }
}

/// The report times of `--at` items, in increasing order without repeats. A grid's points are
/// `START + k·STEP` (computed by multiplication, so no drift), with `END` itself when it lies on
/// the grid within a millionth of a step.
pub fn report_times(items: &[At]) -> Vec<f64> {
    let mut out = Vec::new();
    for item in items {
        match *item {
            At::Time(t) => out.push(t),
            At::Grid { start, step, end } => {
                let n = ((end - start) / step + 1e-6).floor() as usize;
                out.extend((0..=n).map(|k| (start + k as f64 * step).min(end)));
            }
        }
    }
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_refuse_and_accept_at_the_edges() {
        assert!(positive("-1").is_err() && positive("0").is_err() && positive("nan").is_err());
        assert_eq!(positive("1e-3"), Ok(1e-3));
        assert!(non_negative("-0.5").is_err());
        assert_eq!(non_negative("0"), Ok(0.0));
        assert!(count("0").is_err() && count("-3").is_err() && count("x").is_err());
        assert_eq!(count("5"), Ok(5));
    }

    #[test]
    fn start_step_end_gives_the_grid_people_type() {
        let t = report_times(&[at("0:0.1:30").unwrap()]);
        assert_eq!(t.len(), 301);
        assert_eq!(t[0], 0.0);
        assert_eq!(t[300], 30.0);
        assert!((t[7] - 0.7).abs() < 1e-15);
        let t = report_times(&[at("1").unwrap(), at("0:0.5:1").unwrap()]);
        assert_eq!(t, vec![0.0, 0.5, 1.0]);
        assert!(at("3:0.1:1").is_err() && at("0:0:1").is_err() && at("0:1").is_err());
        assert!(at("0:1e-9:30").is_err());
    }
}
