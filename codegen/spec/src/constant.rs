//! Constant expressions outside a spec: command-line values such as `--set dx=cos(0.6)`, read
//! with the spec's grammar and evaluated by the same evaluator as `initial` values.

use crate::ast::{self, ExprKind};
use crate::codes;
use crate::diagnostic::{Diagnostic, render};
use crate::eval::EvalEnv;
use crate::system::Expr;
use crate::vocab::{self, FuncKind};

/// The value of a constant expression (numbers, `+ - * / ^`, the elementary functions, and the
/// given named values), rendered diagnostics as the error; `label` names the text in them.
///
/// ```
/// let x = nhpid_spec::eval_constant("2*cos(0.6)", "--set", &[]).unwrap();
/// assert!((x - 2.0 * 0.6f64.cos()).abs() < 1e-15);
/// assert_eq!(nhpid_spec::eval_constant("-k/2", "--set", &[("k", 3.0)]).unwrap(), -1.5);
/// assert!(nhpid_spec::eval_constant("x + 1", "--set", &[]).unwrap_err().contains("E0003"));
/// assert!(nhpid_spec::eval_constant("1/0", "--set", &[]).unwrap_err().contains("finite"));
/// ```
pub fn eval_constant(text: &str, label: &str, names: &[(&str, f64)]) -> Result<f64, String> {
    let fail = |d: Vec<Diagnostic>| render(&d, label, text);
    let e = crate::parse_expr(text).map_err(fail)?;
    let e = lower(&e, names).map_err(|d| fail(vec![*d]))?;
    let env = EvalEnv {
        config: Vec::new(),
        velocity: Vec::new(),
        params: names.iter().map(|(_, x)| *x).collect(),
        offsets: Vec::new(),
        kinds: Vec::new(),
        time: 0.0,
    };
    let x = e.eval(&env);
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("`{text}` is not finite (it evaluates to {x})"))
    }
}

fn lower(e: &ast::Expr, names: &[(&str, f64)]) -> Result<Expr, Box<Diagnostic>> {
    let sub = |a: &ast::Expr| lower(a, names).map(Box::new);
    Ok(match &e.kind {
        ExprKind::Num(n) => Expr::Num(*n),
        ExprKind::Name(id) => match names.iter().position(|(n, _)| *n == id.name) {
            Some(k) => Expr::Param(k),
            None => {
                let known: Vec<&str> = names.iter().map(|(n, _)| *n).collect();
                let note = if known.is_empty() {
                    "a value here is a constant: numbers and functions of them".to_string()
                } else {
                    format!("the names allowed here: {}", known.join(", "))
                };
                return Err(Box::new(
                    Diagnostic::error(
                        codes::UNKNOWN_NAME,
                        format!("unknown name `{}`", id.name),
                        id.span,
                    )
                    .with_label("not defined here")
                    .with_note(&note),
                ));
            }
        },
        ExprKind::Neg(a) => Expr::Neg(sub(a)?),
        ExprKind::Binary(op, a, b) => Expr::Binary(*op, sub(a)?, sub(b)?),
        ExprKind::Call(f, args) => match vocab::function(&f.name).map(|i| i.kind) {
            Some(FuncKind::Math(func)) if args.len() == 1 => Expr::Call(func, sub(&args[0])?),
            Some(FuncKind::Math(_)) => {
                return Err(Box::new(Diagnostic::error(
                    codes::ARITY,
                    format!("`{}` takes one argument", f.name),
                    e.span,
                )));
            }
            _ => {
                return Err(Box::new(
                    Diagnostic::error(
                        codes::UNKNOWN_FUNCTION,
                        format!("`{}` is not a function of numbers", f.name),
                        f.span,
                    )
                    .with_help("use sin, cos, tan, exp, ln, sqrt"),
                ));
            }
        },
        ExprKind::Index { base, .. } => {
            return Err(Box::new(Diagnostic::error(
                codes::NOT_A_MATRIX,
                format!("`{}[…]` is not a constant", base.name),
                e.span,
            )));
        }
    })
}
