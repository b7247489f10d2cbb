//! The AST printer: canonical text that parses back to the same tree (modulo spans).

use crate::ast::*;
use std::fmt::Write;

/// Prints a spec file in the canonical layout (four-space indent, one item a line, minimal
/// parentheses). `parse(&print(&f))` equals `f` modulo spans.
///
/// ```
/// let src = "system S { space x: R; morse (x^2); gains kp=1, kd=2, ki=0.5; }";
/// let f = nhpid_spec::parse(src).unwrap();
/// let text = nhpid_spec::print(&f);
/// assert!(text.contains("    morse x^2;\n"));
/// assert_eq!(nhpid_spec::parse(&text).unwrap().without_spans(), f.without_spans());
/// ```
pub fn print(file: &SpecFile) -> String {
    let mut out = String::new();
    for c in &file.comments {
        if c.is_empty() {
            out.push_str("//\n");
        } else {
            let _ = writeln!(out, "// {c}");
        }
    }
    let _ = writeln!(out, "system {} {{", file.name.name);
    for item in &file.items {
        let _ = writeln!(out, "    {};", item_text(&item.kind));
    }
    out.push_str("}\n");
    out
}

fn item_text(kind: &ItemKind) -> String {
    let kw = kind.keyword();
    let num_list = |v: &[NumAssign]| {
        v.iter()
            .map(|a| format!("{} = {}", a.name.name, a.value))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let body = match kind {
        ItemKind::Space(fs) => fs
            .iter()
            .map(|f| match &f.args {
                None => format!("{}: {}", f.name.name, f.kind.name),
                Some(a) => {
                    let names: Vec<&str> = a.iter().map(|i| i.name.as_str()).collect();
                    format!("{}: {}({})", f.name.name, f.kind.name, names.join(", "))
                }
            })
            .collect::<Vec<_>>()
            .join(", "),
        ItemKind::Param(v) | ItemKind::Gains(v) | ItemKind::Disturbance(v) => num_list(v),
        ItemKind::Let(n, e) | ItemKind::Input(n, e) => format!("{} = {}", n.name, expr(e)),
        ItemKind::Metric(MetricExpr::Diag(es, _)) => format!("diag({})", list(es)),
        ItemKind::Metric(MetricExpr::Matrix(rows, _)) => {
            let rows: Vec<String> = rows.iter().map(|(r, _)| format!("[{}]", list(r))).collect();
            format!("[{}]", rows.join(", "))
        }
        ItemKind::Kinetic(e)
        | ItemKind::Constraint(e)
        | ItemKind::Morse(e)
        | ItemKind::Potential(e) => expr(e),
        ItemKind::Initial(v) | ItemKind::Reference(v) | ItemKind::Limit(v) => v
            .iter()
            .map(|a| format!("{} = {}", a.name.name, expr(&a.value)))
            .collect::<Vec<_>>()
            .join(", "),
        ItemKind::Option(n, v) => format!("{} = {}", n.name, v.name),
    };
    format!("{kw} {body}")
}

fn list(es: &[Expr]) -> String {
    es.iter().map(expr).collect::<Vec<_>>().join(", ")
}

/// Prints an expression with minimal parentheses.
pub fn expr(e: &Expr) -> String {
    let mut s = String::new();
    write_expr(&mut s, e, 0);
    s
}

/// Binding strength: sums 1, products 2, unary minus 3, powers 4, atoms 5.
fn prec(e: &Expr) -> u8 {
    match &e.kind {
        ExprKind::Binary(BinOp::Add | BinOp::Sub, ..) => 1,
        ExprKind::Binary(BinOp::Mul | BinOp::Div, ..) => 2,
        ExprKind::Neg(_) => 3,
        ExprKind::Binary(BinOp::Pow, ..) => 4,
        ExprKind::Num(n) if n.num < 0 => 3,
        _ => 5,
    }
}

/// Writes `e`, parenthesised when it binds more loosely than `min`.
fn write_expr(out: &mut String, e: &Expr, min: u8) {
    let p = prec(e);
    if p < min {
        out.push('(');
        write_expr(out, e, 0);
        out.push(')');
        return;
    }
    match &e.kind {
        ExprKind::Num(n) => {
            let _ = write!(out, "{n}");
        }
        ExprKind::Name(i) => out.push_str(&i.name),
        ExprKind::Index { base, i, j } => {
            let _ = write!(out, "{}[{}, {}]", base.name, i.0, j.0);
        }
        ExprKind::Neg(inner) => {
            out.push('-');
            write_expr(out, inner, 3);
        }
        ExprKind::Binary(BinOp::Pow, a, b) => {
            write_expr(out, a, 5);
            out.push('^');
            write_expr(out, b, 3);
        }
        ExprKind::Binary(op, a, b) => {
            let sym = match op {
                BinOp::Add => " + ",
                BinOp::Sub => " - ",
                BinOp::Mul => " * ",
                _ => " / ",
            };
            // left-associative: the right operand must bind strictly tighter
            write_expr(out, a, p);
            out.push_str(sym);
            write_expr(out, b, p + 1);
        }
        ExprKind::Call(f, args) => {
            let _ = write!(out, "{}({})", f.name, list(args));
        }
    }
}
