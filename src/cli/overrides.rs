//! `--set NAME=VALUE` and `--disturbance NAME=VALUE`: run-time overrides of a spec's values.

use crate::load::Loaded;
use nhpid_runtime::{State, System};

/// One parsed `NAME=VALUE`; the value is a number or a factor kind's form (`rotvec(a, b, c)`,
/// `se2(x, y, theta)`, `se3(a, b, c, px, py, pz)`).
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    pub name: String,
    pub value: OverrideValue,
}

#[derive(Clone, Debug, PartialEq)]
pub enum OverrideValue {
    Number(f64),
    /// `FORM(args…)`, the initial-value form of the spec factor kind `kind`.
    Form {
        kind: nhpid_spec::FactorKind,
        args: Vec<f64>,
    },
}

/// Parse `NAME=VALUE`: the value a constant expression of the spec grammar (`0.3`, `cos(0.6)`,
/// `-2^-3`) or `rotvec(a, b, c)` of three of them.
pub fn parse_override(s: &str) -> Result<Override, String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected NAME=VALUE"))?;
    let name = name.trim().to_string();
    let value = value.trim();
    if name.is_empty() {
        return Err(format!("`{s}`: missing name before `=`"));
    }
    let label = format!("the value of {name}");
    let constant = |text: &str| -> Result<f64, String> {
        if let Ok(x) = text.parse::<f64>() {
            return if x.is_finite() {
                Ok(x)
            } else {
                Err(format!("`{s}`: the value must be finite"))
            };
        }
        nhpid_spec::eval_constant(text, &label, &[]).map_err(|e| {
            format!(
                "`{s}`: `{text}` is not a number (or a form such as rotvec(a, b, c)):\n{}",
                e.trim_end()
            )
        })
    };
    let call = value
        .split_once('(')
        .and_then(|(f, rest)| Some((f.trim(), rest.strip_suffix(')')?)));
    if let Some((f, args)) = call
        && let Some(kind) = nhpid_spec::FactorKind::from_form(f)
    {
        let form = kind
            .desc()
            .form()
            .expect("a kind found by its form has one");
        let parts: Vec<&str> = args.split(',').map(str::trim).collect();
        if parts.len() != form.args.len() {
            return Err(format!(
                "`{s}`: {} takes {} numbers ({}), e.g. {}",
                form.name,
                form.args.len(),
                form.args.join(", "),
                form.example
            ));
        }
        let args = parts
            .iter()
            .map(|p| constant(p))
            .collect::<Result<_, _>>()?;
        return Ok(Override {
            name,
            value: OverrideValue::Form { kind, args },
        });
    }
    Ok(Override {
        name,
        value: OverrideValue::Number(constant(value)?),
    })
}

/// The spec's numeric checks (metric positive definite on `D`, constraints of full rank) with
/// the run-time parameter values of `sys`: a value the checker would refuse in the spec is
/// refused here, with the same diagnostic on the spec's text. Skipped when nothing changed.
pub fn check_run_values<S: System + ?Sized>(loaded: &Loaded, sys: &S) -> Result<(), String> {
    check_param_values(loaded, &sys.params())
}

/// `sweep --gain-box NAME=LO:HI`: each gain's range within the gain rule (both ends), and the
/// numeric checks at every corner of the box of sampled parameters (at most 2⁸ corners; beyond
/// that the all-low and all-high corners), on top of the current values of `sys`.
pub fn check_gain_box<S: System + ?Sized>(
    loaded: &Loaded,
    sys: &S,
    boxes: &[(String, crate::analysis::domain::Range)],
) -> Result<(), String> {
    for (name, r) in boxes {
        for x in [r.lo, r.hi] {
            nhpid_spec::rules::check_gain(name, x).map_err(|e| {
                e.replacen(
                    '\n',
                    &format!(" (--gain-box {name}={}:{})\n", r.lo, r.hi),
                    1,
                )
            })?;
        }
    }
    let params: Vec<_> = boxes
        .iter()
        .filter(|(n, _)| nhpid_spec::rules::gain_bound(n).is_none())
        .collect();
    let corners: Vec<u32> = if params.len() <= 8 {
        (0..1u32 << params.len()).collect()
    } else {
        vec![0, u32::MAX]
    };
    for c in corners {
        let mut values = sys.params();
        for (k, (name, r)) in params.iter().enumerate() {
            let x = if (c >> k.min(31)) & 1 == 1 {
                r.hi
            } else {
                r.lo
            };
            if let Some(v) = values.iter_mut().find(|(n, _)| n == name) {
                v.1 = x;
            }
        }
        check_param_values(loaded, &values)?;
    }
    Ok(())
}

fn check_param_values(loaded: &Loaded, current: &[(String, f64)]) -> Result<(), String> {
    let spec = &loaded.model.system().params;
    let values: Vec<f64> = spec
        .iter()
        .map(|p| {
            current
                .iter()
                .find(|(n, _)| *n == p.name)
                .map_or(p.default.to_f64(), |(_, x)| *x)
        })
        .collect();
    let changed: Vec<String> = spec
        .iter()
        .zip(&values)
        .filter(|(p, x)| p.default.to_f64() != **x)
        .map(|(p, x)| format!("{} = {x}", p.name))
        .collect();
    if changed.is_empty() {
        return Ok(());
    }
    loaded.model.check_parameters(&values).map_err(|diags| {
        let diags: Vec<_> = diags
            .into_iter()
            .map(|d| d.with_note(&format!("with the run-time values {}", changed.join(", "))))
            .collect();
        nhpid_spec::render(&diags, &loaded.label, &loaded.source)
            .trim_end()
            .to_string()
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
                let spec_kind = nhpid_spec::FactorKind::from_keyword(fac.kind.ops().keyword());
                let form = spec_kind.and_then(|k| k.desc().form());
                let nq = fac.kind.config_len();
                match (&o.value, form) {
                    (OverrideValue::Form { kind, args }, Some(_)) if Some(*kind) == spec_kind => {
                        state.q[c..c + nq].copy_from_slice(&kind.desc().form_slots(args));
                    }
                    (OverrideValue::Number(x), None) => state.q[c] = *x,
                    (_, Some(form)) => {
                        return Err(format!(
                            "`{}` is a {}: set it with {}={}({})",
                            o.name,
                            form.noun,
                            o.name,
                            form.name,
                            form.args.join(", ")
                        ));
                    }
                    (OverrideValue::Form { .. }, None) => {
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
                    OverrideValue::Form { .. } => {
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
                nhpid_spec::rules::check_gain(&o.name, x)
                    .map_err(|e| e.replacen('\n', &format!(" (--set {}={x})\n", o.name), 1))?;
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
            OverrideValue::Form { .. } => {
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
