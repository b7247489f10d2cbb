//! Long chains of `+ −` and `* /`: thousands of terms parse and check without deep recursion
//! (the parser builds long chains as balanced trees), with the value of the left-to-right chain.

use nhpid_spec::{EvalEnv, load};

/// `system S { space x: R; … morse EXPR; initial x = 1; }`, loaded, and its morse at `x = 1`.
fn morse_at_one(expr: &str) -> f64 {
    let src = format!(
        "system S {{ space x: R; metric diag(1); morse {expr}; gains kp = 1, kd = 1, ki = 0; initial x = 1; }}"
    );
    let checked = load(&src).unwrap_or_else(|d| panic!("{d:?}"));
    checked
        .system
        .morse
        .value
        .eval(&EvalEnv::initial(&checked.system))
}

#[test]
fn a_sum_of_five_thousand_terms_checks() {
    let terms: Vec<String> = (1..=5000).map(|i| format!("{}*x^2", i % 7 + 1)).collect();
    let expect: f64 = (1..=5000).map(|i| f64::from(i % 7 + 1)).sum();
    assert_eq!(morse_at_one(&terms.join(" + ")), expect);
}

#[test]
fn balanced_chains_keep_the_left_to_right_value() {
    for n in [31usize, 32, 33, 100, 257] {
        // 1·x² − 2·x² + 3·x² − … with a `-` every other term and every fifth.
        let mut src = String::from("1*x^2");
        let mut sum = 1.0;
        for i in 2..=n {
            let minus = i % 2 == 0 || i % 5 == 0;
            src.push_str(if minus { " - " } else { " + " });
            src.push_str(&format!("{i}*x^2"));
            sum += if minus { -(i as f64) } else { i as f64 };
        }
        assert!(
            (morse_at_one(&src) - sum).abs() < 1e-9 * sum.abs().max(1.0),
            "n = {n}"
        );

        // x² · 2 / 3 · 4 / … : a `/` on every third factor.
        let mut src = String::from("x^2");
        let mut prod = 1.0;
        for i in 2..=n.min(60) + 2 {
            let div = i % 3 == 0;
            src.push_str(if div { " / " } else { " * " });
            let k = 1.0 + (i % 4) as f64 / 4.0;
            src.push_str(&format!("{}", k));
            prod = if div { prod / k } else { prod * k };
        }
        let got = morse_at_one(&src);
        assert!(
            (got - prod).abs() < 1e-12 * prod.abs(),
            "n = {n}: {got} vs {prod}"
        );
    }
}
