//! `--set NAME=VALUE` and `--disturbance NAME=VALUE`: run-time overrides of a spec's values.

use nhpid_runtime::{FactorKind, State, System, so3};

/// One parsed `NAME=VALUE`; the value is a number or `rotvec(a, b, c)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    pub name: String,
    pub value: OverrideValue,
}

#[derive(Clone, Debug, PartialEq)]
pub enum OverrideValue {
    Number(f64),
    Rotvec([f64; 3]),
}

/// Parse `NAME=VALUE` (the value a number or `rotvec(a,b,c)`).
pub fn parse_override(s: &str) -> Result<Override, String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected NAME=VALUE"))?;
    let name = name.trim().to_string();
    let value = value.trim();
    if name.is_empty() {
        return Err(format!("`{s}`: missing name before `=`"));
    }
    if let Some(args) = value
        .strip_prefix("rotvec(")
        .and_then(|r| r.strip_suffix(')'))
    {
        let parts: Vec<&str> = args.split(',').map(str::trim).collect();
        let nums: Result<Vec<f64>, _> = parts.iter().map(|p| p.parse::<f64>()).collect();
        return match nums {
            Ok(v) if v.len() == 3 => Ok(Override {
                name,
                value: OverrideValue::Rotvec([v[0], v[1], v[2]]),
            }),
            _ => Err(format!(
                "`{s}`: rotvec takes three numbers, e.g. rotvec(0.1, 0, -0.2)"
            )),
        };
    }
    let x: f64 = value
        .parse()
        .map_err(|_| format!("`{s}`: `{value}` is not a number (or rotvec(a, b, c))"))?;
    if !x.is_finite() {
        return Err(format!("`{s}`: the value must be finite"));
    }
    Ok(Override {
        name,
        value: OverrideValue::Number(x),
    })
}

/// Apply overrides to a system (parameters, gains) and an initial state (coordinates,
/// rotations, frame velocities). Unknown names are an error listing what exists.
pub fn apply_overrides<S: System + ?Sized>(
    sys: &mut S,
    state: &mut State,
    sets: &[Override],
) -> Result<(), String> {
    for o in sets {
        let layout = sys.layout().clone();
        let mut known: Vec<String> = sys.params().into_iter().map(|(n, _)| n).collect();
        let mut done = false;
        for (c, f, fac) in layout.offsets() {
            known.push(fac.name.clone());
            known.extend(fac.velocities.iter().cloned());
            if fac.name == o.name {
                match (fac.kind, &o.value) {
                    (FactorKind::SO3, OverrideValue::Rotvec(w)) => {
                        let r = so3::rotvec(w[0], w[1], w[2]);
                        so3::write_row_major(&r, &mut state.q[c..c + 9]);
                    }
                    (FactorKind::SO3, OverrideValue::Number(_)) => {
                        return Err(format!(
                            "`{}` is a rotation: set it with {}=rotvec(a, b, c)",
                            o.name, o.name
                        ));
                    }
                    (_, OverrideValue::Number(x)) => state.q[c] = *x,
                    (_, OverrideValue::Rotvec(_)) => {
                        return Err(format!(
                            "`{}` is a scalar coordinate: give a number",
                            o.name
                        ));
                    }
                }
                done = true;
            } else if let Some(k) = fac.velocities.iter().position(|v| *v == o.name) {
                match o.value {
                    OverrideValue::Number(x) => state.v[f + k] = x,
                    OverrideValue::Rotvec(_) => {
                        return Err(format!("`{}` is a velocity: give a number", o.name));
                    }
                }
                done = true;
            }
        }
        if done {
            continue;
        }
        match o.value {
            OverrideValue::Number(x) if sys.params().iter().any(|(n, _)| *n == o.name) => {
                sys.set_param(&o.name, x).map_err(|e| e.to_string())?;
            }
            _ => {
                return Err(format!(
                    "unknown name `{}` in --set{}; the spec has: {}",
                    o.name,
                    suggestion(&o.name, &known),
                    known.join(", ")
                ));
            }
        }
    }
    Ok(())
}

/// Apply `--disturbance NAME=VALUE` by frame velocity name.
pub fn apply_disturbances<S: System + ?Sized>(
    sys: &mut S,
    sets: &[Override],
) -> Result<(), String> {
    let names: Vec<String> = sys
        .layout()
        .frame_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    for o in sets {
        let Some(k) = names.iter().position(|n| *n == o.name) else {
            return Err(format!(
                "unknown frame velocity `{}` in --disturbance{}; the frame is: {}",
                o.name,
                suggestion(&o.name, &names),
                names.join(", ")
            ));
        };
        match o.value {
            OverrideValue::Number(x) => sys.set_disturbance(k, x),
            OverrideValue::Rotvec(_) => {
                return Err(format!("--disturbance {}: give a number", o.name));
            }
        }
    }
    Ok(())
}

fn suggestion(name: &str, known: &[String]) -> String {
    known
        .iter()
        .map(|k| (edit_distance(name, k), k))
        .filter(|(d, k)| *d <= 2.max(k.len() / 3))
        .min()
        .map(|(_, k)| format!(" (did you mean `{k}`?)"))
        .unwrap_or_default()
}

fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            cur.push(
                (prev[j] + usize::from(ca != cb))
                    .min(prev[j + 1] + 1)
                    .min(cur[j] + 1),
            );
        }
        prev = cur;
    }
    prev[b.len()]
}
