//! The printer's rules on small snippets: each golden is rustfmt's output (1.9, edition 2024)
//! for the one-line input, and the printer must reproduce it from the syn tree.

fn print(src: &str) -> String {
    let file: syn::File = syn::parse_str(src).expect("valid Rust");
    super::file(&file)
}

#[test]
fn binary_operators_break_before_the_operator_and_snuggle_short_runs() {
    let input = r#"fn sums() { let t_2274db = vdot_g_0 * s_theta + dtheta * (dx * c_theta + dy * s_theta) - vdot_g_1 * c_theta; let t_48157d = zdot_g_0 * s_theta + dtheta * (z_dy * s_theta + z_dx * c_theta) - zdot_g_1 * c_theta - zdot_g_2 * c_theta; }"#;
    let rustfmt = r#"fn sums() {
    let t_2274db = vdot_g_0 * s_theta + dtheta * (dx * c_theta + dy * s_theta) - vdot_g_1 * c_theta;
    let t_48157d = zdot_g_0 * s_theta + dtheta * (z_dy * s_theta + z_dx * c_theta)
        - zdot_g_1 * c_theta
        - zdot_g_2 * c_theta;
}
"#;
    assert_eq!(print(input), rustfmt);
}

#[test]
fn call_arguments_overflow_into_the_last_array() {
    let input = r#"fn calls() { let p_dstar_d_v = SVector::from([x - s_theta * t_869ca7, y + c_theta * t_869ca7, s_theta]); let gamma = SVector::from([-(kp * (x - s_theta * t_869ca7) + m * (ki * z_dx + kd * dx)), -(kp * (y + c_theta * t_869ca7) + m * (kd * dy + ki * z_dy)), s]); }"#;
    let rustfmt = r#"fn calls() {
    let p_dstar_d_v = SVector::from([x - s_theta * t_869ca7, y + c_theta * t_869ca7, s_theta]);
    let gamma = SVector::from([
        -(kp * (x - s_theta * t_869ca7) + m * (ki * z_dx + kd * dx)),
        -(kp * (y + c_theta * t_869ca7) + m * (kd * dy + ki * z_dy)),
        s,
    ]);
}
"#;
    assert_eq!(print(input), rustfmt);
}

#[test]
fn method_chains_break_one_child_per_line_past_chain_width() {
    let input = r#"fn chains() -> Vec<(String, f64)> { Self::PARAMS.iter().zip(values).map(|(n, x)| (n.to_string(), x)).collect() }"#;
    let rustfmt = r#"fn chains() -> Vec<(String, f64)> {
    Self::PARAMS
        .iter()
        .zip(values)
        .map(|(n, x)| (n.to_string(), x))
        .collect()
}
"#;
    assert_eq!(print(input), rustfmt);
}

#[test]
fn struct_literals_break_past_struct_lit_width() {
    let input = r#"fn structs() { Unicycle { disturbance, ..self }; Ok(Output { gamma: gamma.into() }); return Err(SystemError::NonFinite { what: "rhs" }); }"#;
    let rustfmt = r#"fn structs() {
    Unicycle {
        disturbance,
        ..self
    };
    Ok(Output {
        gamma: gamma.into(),
    });
    return Err(SystemError::NonFinite { what: "rhs" });
}
"#;
    assert_eq!(print(input), rustfmt);
}

#[test]
fn signatures_break_to_one_parameter_per_line() {
    let input = r#"pub fn signature(&self, q: &[f64; 3], v: &[f64; 3], z: &[f64; 3], h: f64) -> (SVector<f64, 3>, SVector<f64, 3>) { x }"#;
    let rustfmt = r#"pub fn signature(
    &self,
    q: &[f64; 3],
    v: &[f64; 3],
    z: &[f64; 3],
    h: f64,
) -> (SVector<f64, 3>, SVector<f64, 3>) {
    x
}
"#;
    assert_eq!(print(input), rustfmt);
}

#[test]
fn long_return_types_break_as_generic_and_tuple_lists() {
    let input = r#"pub fn long_return(&self, q: &[f64; 3]) -> Result<(SMatrix<f64, 10, 10>, SMatrix<f64, 10, 10>, SMatrix<f64, 10, 10>), SystemError> { x }"#;
    let rustfmt = r#"pub fn long_return(
    &self,
    q: &[f64; 3],
) -> Result<
    (
        SMatrix<f64, 10, 10>,
        SMatrix<f64, 10, 10>,
        SMatrix<f64, 10, 10>,
    ),
    SystemError,
> {
    x
}
"#;
    assert_eq!(print(input), rustfmt);
}

#[test]
fn a_broken_condition_puts_the_brace_on_its_own_line() {
    let input = r#"fn conditions() { if lu.u().diagonal().iter().all(|p| p.abs() > PIVOT_TOLERANCE * scale * another_long_factor) { Ok(lu) } else { Err(ControlError::Singular { what }) } }"#;
    let rustfmt = r#"fn conditions() {
    if lu
        .u()
        .diagonal()
        .iter()
        .all(|p| p.abs() > PIVOT_TOLERANCE * scale * another_long_factor)
    {
        Ok(lu)
    } else {
        Err(ControlError::Singular { what })
    }
}
"#;
    assert_eq!(print(input), rustfmt);
}

#[test]
fn short_array_elements_fill_lines() {
    let input = r#"fn arrays() { let a = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]; }"#;
    let rustfmt = r#"fn arrays() {
    let a = [
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        0.0, 0.0, 0.0,
    ];
}
"#;
    assert_eq!(print(input), rustfmt);
}

#[test]
fn use_lists_fill_lines() {
    let input = r#"use ::nhpid::runtime::{FactorKind, FactorLayout, Layout, LyapunovConstants, Observation, SampledSystem, System, SystemError};"#;
    let rustfmt = r#"use ::nhpid::runtime::{
    FactorKind, FactorLayout, Layout, LyapunovConstants, Observation, SampledSystem, System,
    SystemError,
};
"#;
    assert_eq!(print(input), rustfmt);
}

/// Long type names in item headers (golden from rustfmt): a struct's brace moves to its own line
/// once `pub struct Name {` passes 100 columns counted without its indentation; an impl's self
/// type moves to its own line, after `for `, once it passes the budget left after the header.
#[test]
fn long_names_in_item_headers_break_as_rustfmt_breaks_them() {
    let l = |k: usize| format!("L{}", "o".repeat(k - 1));
    let input = format!(
        "mod m {{ pub struct {} {{ pub a: f64, }} pub struct {} {{ pub a: f64, }} \
         impl Default for {} {{ fn f() {{}} }} impl Default for {} {{ fn f() {{}} }} \
         impl Default for {} {{ fn f() {{}} }} impl {} {{ fn f() {{}} }} }} \
         impl {} {{ fn f() {{}} }}",
        l(87),
        l(88),
        l(81),
        l(82),
        l(88),
        l(93),
        l(95)
    );
    let rustfmt = r#"mod m {
    pub struct Loooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooo {
        pub a: f64,
    }
    pub struct Looooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooo
    {
        pub a: f64,
    }
    impl Default for Loooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooo {
        fn f() {}
    }
    impl Default
        for Looooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooo
    {
        fn f() {}
    }
    impl Default
        for Looooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooo
    {
        fn f() {}
    }
    impl Loooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooo {
        fn f() {}
    }
}
impl
    Loooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooooo
{
    fn f() {}
}
"#;
    assert_eq!(print(&input), rustfmt);
}
