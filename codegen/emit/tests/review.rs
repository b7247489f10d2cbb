//! Diff review: generation is deterministic (same spec, same bytes) and local (a one-number
//! edit of a spec touches a small, stated fraction of the generated file's lines).

fn spec(rel: &str) -> String {
    std::fs::read_to_string(format!("{}/../../specs/{rel}", env!("CARGO_MANIFEST_DIR")))
        .expect("shipped spec")
}

#[track_caller]
fn generate(src: &str, label: &str) -> String {
    match nhpid_emit::generate(src, label) {
        Ok(g) => g.code,
        Err(d) => panic!("{}", nhpid_spec::render(&d, label, src)),
    }
}

#[test]
fn same_spec_same_bytes() {
    let (u, s) = (spec("unicycle.nhpid"), spec("spherical_robot.nhpid"));
    let first = [generate(&u, "u"), generate(&s, "s")];
    // Interleaved, in fresh contexts, in the other order.
    let second = [generate(&s, "s"), generate(&u, "u")];
    assert_eq!(first[0], second[1]);
    assert_eq!(first[1], second[0]);
    let t = nhpid_spec::ntrailer::spec(2);
    assert_eq!(generate(&t, "t"), generate(&t, "t"));
}

#[test]
fn one_thread_and_many_give_the_same_bytes() {
    // Blocks are printed in parallel; the proc-macro path prints them on its own thread.
    for src in [spec("unicycle.nhpid"), nhpid_spec::ntrailer::spec(3)] {
        let serial = nhpid_emit::generate_in_proc_macro(&src, "x").unwrap().code;
        assert_eq!(generate(&src, "x"), serial);
    }
}

/// Lines of `a` and `b` not in their longest common subsequence: `(removed, added)`.
fn line_diff(a: &str, b: &str) -> (usize, usize) {
    let (a, b): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    let (n, m) = (a.len(), b.len());
    let mut prev = vec![0u32; m + 1];
    let mut cur = vec![0u32; m + 1];
    for i in 1..=n {
        for j in 1..=m {
            cur[j] = if a[i - 1] == b[j - 1] {
                prev[j - 1] + 1
            } else {
                cur[j - 1].max(prev[j])
            };
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    let lcs = prev[m] as usize;
    (n - lcs, m - lcs)
}

#[track_caller]
fn edit(src: &str, from: &str, to: &str) -> String {
    assert!(src.contains(from), "`{from}` not in the spec");
    src.replacen(from, to, 1)
}

/// Asserts that changing `from` to `to` in `rel` changes at most `max_fraction` of the lines.
#[track_caller]
fn local(rel: &str, from: &str, to: &str, max_fraction: f64) {
    let src = spec(rel);
    let before = generate(&src, rel);
    let after = generate(&edit(&src, from, to), rel);
    let (removed, added) = line_diff(&before, &after);
    let lines = before.lines().count();
    let fraction = (removed + added) as f64 / (2 * lines) as f64;
    eprintln!("{rel}: `{from}` → `{to}`: -{removed} +{added} of {lines} lines ({fraction:.3})");
    assert!(removed + added > 0, "the edit changed nothing");
    assert!(
        fraction <= max_fraction,
        "{rel}: `{from}` → `{to}` touched {fraction:.3} of the lines (limit {max_fraction})"
    );
}

#[test]
fn a_parameter_default_changes_two_lines() {
    // Default and the field's doc comment.
    local("spherical_robot.nhpid", "r = 0.1", "r = 0.12", 0.002);
    local("unicycle.nhpid", "J = 1", "J = 2", 0.005);
}

#[test]
fn a_constraint_coefficient_changes_few_lines() {
    local(
        "unicycle.nhpid",
        "sin(theta) * dx",
        "2 * sin(theta) * dx",
        0.35,
    );
    local(
        "spherical_robot.nhpid",
        "dy + r * (Q[0,0]*w0",
        "dy + r * (2*Q[0,0]*w0",
        0.35,
    );
}

#[test]
fn a_system_named_like_a_type_the_code_uses_is_a_clear_error() {
    let src = "system System {\n    space x: R;\n    metric diag(1);\n    morse 0.5 * x^2;\n    gains kp = 1, kd = 1, ki = 0;\n}\n";
    let err = nhpid_emit::generate(src, "s.nhpid").expect_err("rejected");
    let text = nhpid_spec::render(&err, "s.nhpid", src);
    assert!(
        text.contains("clashes with a name the generated Rust uses"),
        "{text}"
    );
    assert!(text.contains("s.nhpid:1:8"), "{text}");
}

/// Sums read in the order of the names they hold (`q`, `v`, `z`, parameters, gains), not in
/// the content order the common-subexpression elimination keys on.
#[test]
fn sum_terms_print_in_reading_order() {
    let d = generate(&spec("diffdrive.nhpid"), "d");
    for sum in [
        "m * (dx * dx + dy * dy)",
        "m * (kd * dx + ki * z_dx)",
        "p_dstar_d_v[0] * dx + p_dstar_d_v[1] * dy",
    ] {
        assert!(d.contains(sum), "no `{sum}`");
    }
    assert!(!d.contains("dy * dy + dx * dx"));
}

/// A value bound only for its repeated use takes the name of the auxiliary it is, and an
/// auxiliary equal to an input is read as that input: no `let a = b;` copies.
#[test]
fn no_identity_copies() {
    for (label, src) in [
        ("diffdrive", spec("diffdrive.nhpid")),
        ("ntrailer_3", nhpid_spec::ntrailer::spec(3)),
    ] {
        let code = generate(&src, label);
        for line in code.lines() {
            let Some(rest) = line.trim().strip_prefix("let ") else {
                continue;
            };
            let Some((name, value)) = rest.strip_suffix(';').and_then(|r| r.split_once(" = "))
            else {
                continue;
            };
            let copy = value.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                && value.starts_with(|c: char| c.is_ascii_alphabetic())
                && !["h", "t"].contains(&value);
            assert!(
                !copy || name.starts_with('_'),
                "{label}: identity copy `{}`",
                line.trim()
            );
        }
    }
}

/// A method's locals may take another method's parameter names: `controller_step` and `pid`
/// return their control as `gamma` and the actuation as `u`, not `gamma_2` or `u_2` (a counter
/// suffix that reads like a component index).
#[test]
fn outputs_keep_their_names_where_only_other_methods_use_them() {
    let d = generate(&spec("diffdrive.nhpid"), "d");
    assert!(d.contains("let gamma = SVector::from([gamma_0, gamma_1, gamma_2]);"));
    assert!(d.contains("Ok((gamma, u, z_next))"), "controller_step");
    assert!(!d.contains("gamma_3") && !d.contains("u_2"));
}
