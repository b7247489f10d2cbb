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

/// Every spec under `specs/` (path relative to it, text), sorted.
fn every_shipped_spec() -> Vec<(String, String)> {
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("specs/") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|x| x == "nhpid") {
                out.push(path);
            }
        }
    }
    let root = std::path::PathBuf::from(format!("{}/../../specs", env!("CARGO_MANIFEST_DIR")));
    let mut paths = Vec::new();
    walk(&root, &mut paths);
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let rel = p
                .strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .into_owned();
            (rel, std::fs::read_to_string(&p).expect("spec"))
        })
        .collect()
}

/// A function's signature and body.
type Function = (syn::Signature, syn::Block);

/// The names a function binds: its parameters and the `let`s of its body.
fn bound_names((sig, block): &Function) -> Vec<String> {
    fn pat(p: &syn::Pat, out: &mut Vec<String>) {
        match p {
            syn::Pat::Ident(i) => out.push(i.ident.to_string()),
            syn::Pat::Tuple(t) => t.elems.iter().for_each(|e| pat(e, out)),
            syn::Pat::Type(t) => pat(&t.pat, out),
            _ => {}
        }
    }
    let mut out = Vec::new();
    for input in &sig.inputs {
        if let syn::FnArg::Typed(t) = input {
            pat(&t.pat, &mut out);
        }
    }
    for stmt in &block.stmts {
        if let syn::Stmt::Local(l) = stmt {
            pat(&l.pat, &mut out);
        }
    }
    out
}

/// The identifiers a function returns: its tail `x`, `(x, y)`, `Ok(x)` or `Ok((x, y))`.
fn returned_names((_, block): &Function) -> Vec<String> {
    fn expr(e: &syn::Expr, out: &mut Vec<String>) {
        match e {
            syn::Expr::Path(p) => out.extend(p.path.get_ident().map(|i| i.to_string())),
            syn::Expr::Tuple(t) => t.elems.iter().for_each(|e| expr(e, out)),
            syn::Expr::Call(c) if matches!(&*c.func, syn::Expr::Path(p) if p.path.is_ident("Ok")) => {
                c.args.iter().for_each(|e| expr(e, out))
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    if let Some(syn::Stmt::Expr(e, None)) = block.stmts.last() {
        expr(e, &mut out);
    }
    out
}

/// Every function of a file (free, in `impl`s, in modules).
fn functions(items: &[syn::Item], out: &mut Vec<Function>) {
    for item in items {
        match item {
            syn::Item::Fn(f) => out.push((f.sig.clone(), (*f.block).clone())),
            syn::Item::Mod(m) => functions(m.content.as_ref().map_or(&[][..], |c| &c.1), out),
            syn::Item::Impl(i) => out.extend(i.items.iter().filter_map(|it| match it {
                syn::ImplItem::Fn(f) => Some((f.sig.clone(), f.block.clone())),
                _ => None,
            })),
            _ => {}
        }
    }
}

/// Returned values named `NAME_k` where `NAME` is bound in the same function: the paper
/// quantity `NAME` took the name first and the output got a counter.
fn counter_named_outputs(code: &str) -> Vec<String> {
    let file = syn::parse_file(code).expect("the generated code parses");
    let mut fns = Vec::new();
    functions(&file.items, &mut fns);
    let mut found = Vec::new();
    for f in &fns {
        let bound = bound_names(f);
        for name in returned_names(f) {
            let Some((base, k)) = name.rsplit_once('_') else {
                continue;
            };
            if k.chars().all(|c| c.is_ascii_digit()) && bound.iter().any(|b| b == base) {
                found.push(format!("{}: `{name}` next to `{base}`", f.0.ident));
            }
        }
    }
    found
}

/// An output is named by the quantity it is, never by a name in scope plus a counter (`v_2`
/// next to the velocity `v` for the Morse value `V`, `gamma_2` next to the `gamma` read from
/// `pid`), in the simulation module and the controller of every shipped spec.
#[test]
fn no_output_is_a_bound_name_with_a_counter_suffix() {
    assert!(counter_named_outputs("fn f(v: u8) -> u8 { let v_2 = v; v_2 }").len() == 1);
    let mut found = Vec::new();
    for (rel, src) in every_shipped_spec() {
        let sim = generate(&src, &rel);
        let controller =
            nhpid_emit::generate_controller(&src, &rel, &nhpid_emit::ControllerOptions::default())
                .unwrap_or_else(|d| panic!("{}", nhpid_spec::render(&d, &rel, &src)))
                .code;
        for (what, code) in [("module", sim), ("controller", controller)] {
            found.extend(
                counter_named_outputs(&code)
                    .into_iter()
                    .map(|f| format!("{rel} ({what}): {f}")),
            );
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

/// The Morse value and the control `observe` returns read as what they are.
#[test]
fn observe_returns_the_morse_value_and_the_control_by_name() {
    let d = generate(&spec("diffdrive.nhpid"), "d");
    assert!(d.contains("let pid_gamma = self.pid(q, v, z);"), "{d}");
    assert!(d.contains("(morse_v, kinetic, gamma, av, az)"));
}
