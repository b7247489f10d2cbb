//! `let` chains whose items each use earlier ones are DAGs: checking and deriving the model cost
//! time and memory linear in the DAG, never the exponentially larger tree it stands for. A
//! chain `a_i = (a_{i-1} + a_{i-2}) / 2` of 28 lets once took 1.1 GB in `check` (32 aborted),
//! `a_i = sin(a_{i-1}) + a_{i-1}` 2 GB at 14, even unused: each use copied the body.

use nhpid_model::{Model, ModelOptions};
use nhpid_spec::Expr;
use std::sync::Arc;

/// The unicycle with a chain of `n` lets, used in the Morse function when `used`.
fn chain(n: usize, step: impl Fn(usize) -> String, used: bool) -> String {
    let mut lets = String::from("    let a0 = x;\n    let a1 = y;\n");
    for i in 2..n {
        lets.push_str(&format!("    let a{i} = {};\n", step(i)));
    }
    let use_it = if used {
        format!(" + 0.001 * a{}^2", n - 1)
    } else {
        String::new()
    };
    format!(
        "system Chain {{\n    space x: R, y: R, theta: S1;\n    param m = 1, J = 1;\n{lets}    metric diag(m, m, J);\n    constraint sin(theta) * dx - cos(theta) * dy;\n    morse 0.5 * (x^2 + y^2) + (1 - cos(theta)){use_it};\n    gains kp = 20, kd = 2, ki = 0.5;\n    initial x = 1, y = -0.1, theta = 0.6;\n}}\n"
    )
}

fn average(i: usize) -> String {
    format!("(a{} + a{}) * 0.5", i - 1, i - 2)
}

fn sine(i: usize) -> String {
    format!("sin(a{}) + a{}", i - 1, i - 1)
}

/// The model of `src` on its own thread; `Err` names a hang (the fixed chains take
/// milliseconds; before, 2^60 nodes never finish).
fn model_within(src: String) -> Result<Result<(), String>, String> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let r = match nhpid_spec::load(&src) {
            Err(d) => Err(nhpid_spec::render(&d, "chain.nhpid", &src)),
            Ok(c) => Model::new(&c.system, &ModelOptions::default())
                .map(|_| ())
                .map_err(|d| nhpid_spec::render(&d, "chain.nhpid", &src)),
        };
        let _ = tx.send(r);
    });
    rx.recv_timeout(std::time::Duration::from_secs(120))
        .map_err(|_| "no model within 120 s: the let DAG was expanded".to_string())
}

#[test]
fn long_let_chains_with_sharing_check_and_build_the_model() {
    for used in [false, true] {
        for (n, step) in [(60, average as fn(usize) -> String), (40, sine)] {
            let src = chain(n, step, used);
            model_within(src).unwrap().unwrap();
        }
    }
}

/// Every use of a `let` holds its one body (no copy), so the checked system is as large as
/// the spec text.
#[test]
fn every_use_of_a_let_shares_its_body() {
    let src = chain(8, average, true);
    let system = nhpid_spec::load(&src).unwrap().system;
    // a7 = (a6 + a5) * 0.5 and a6 = (a5 + a4) * 0.5: the a5 in both is one allocation
    fn let_of(e: &Expr, k: usize) -> Option<&Arc<Expr>> {
        match e {
            Expr::Let(j, body) if *j == k => Some(body),
            Expr::Let(_, a) => let_of(a, k),
            Expr::Neg(a) | Expr::Call(_, a) | Expr::Dot(a) => let_of(a, k),
            Expr::Binary(_, a, b) => let_of(a, k).or_else(|| let_of(b, k)),
            _ => None,
        }
    }
    let morse = &system.morse.value;
    let a7 = let_of(morse, 7).expect("a7 in the Morse function");
    let Expr::Binary(_, sum, _) = &**a7 else {
        panic!("{a7:?}")
    };
    let Expr::Binary(_, a6, a5) = &**sum else {
        panic!("{sum:?}")
    };
    let (Expr::Let(6, a6), Expr::Let(5, a5_direct)) = (&**a6, &**a5) else {
        panic!("{sum:?}")
    };
    let a5_in_a6 = let_of(a6, 5).expect("a5 in a6");
    assert!(Arc::ptr_eq(a5_direct, a5_in_a6));
}
