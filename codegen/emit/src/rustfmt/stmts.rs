//! Blocks and statements (rustfmt's `stmt.rs`, the `let` of `items.rs` and the right-hand side
//! choice of `expr.rs`): one statement per line, `let pat = rhs;` with the rhs on the same line or
//! the next, and the generator's comment and blank-line markers kept verbatim for `print`.

use super::count_newlines;
use super::exprs::{self, format_expr};
use super::shape::Shape;
use super::{first_line_ends_with, items, str_width, types};
use syn::{Expr, Stmt};

/// `prefix{ stmts }` at the shape's block indent, the statements one level deeper.
pub fn block_with_prefix(prefix: &str, b: &syn::Block, shape: Shape) -> Option<String> {
    if b.stmts.is_empty() {
        return Some(format!("{prefix}{{}}"));
    }
    let outer = shape.indent.block_only();
    let inner = outer.block_indent();
    let mut out = format!("{prefix}{{");
    out.push_str(&stmts_text(&b.stmts, inner));
    out.push_str(&outer.newline());
    out.push('}');
    Some(out)
}

/// `{ e }` over several lines (a closure body forced into a block).
pub fn block_of_expr(e: &Expr, shape: Shape) -> Option<String> {
    let outer = shape.indent.block_only();
    let inner = outer.block_indent();
    let body = format_expr(e, false, Shape::indented(inner))?;
    Some(format!("{{{}{body}{}}}", inner.newline(), outer.newline()))
}

/// The statements of a block, each on a new line at `indent`.
pub fn stmts_text(stmts: &[Stmt], indent: super::shape::Indent) -> String {
    let mut out = String::new();
    let shape = Shape::indented(indent);
    for (i, s) in stmts.iter().enumerate() {
        let is_last = i + 1 == stmts.len();
        out.push_str(&indent.newline());
        let text = stmt(s, shape, is_last).unwrap_or_else(|| exprs::flat(s));
        out.push_str(&text);
    }
    out
}

fn stmt(s: &Stmt, shape: Shape, is_last: bool) -> Option<String> {
    match s {
        Stmt::Local(l) => local(l, shape),
        Stmt::Expr(e, semi) => {
            let needs_semi =
                semi.is_some() && !matches!(e, Expr::While(_) | Expr::Loop(_) | Expr::ForLoop(_));
            let suffix = if needs_semi { ";" } else { "" };
            let statement = !(is_last && semi.is_none());
            let mut sh = shape.sub_width(suffix.len())?;
            if statement && matches!(e, Expr::Return(_) | Expr::Break(_) | Expr::Continue(_)) {
                // rustfmt's `semicolon_for_expr` reserves the `;` twice.
                sh = sh.sub_width(1)?;
            }
            format_expr(e, statement, sh).map(|r| r + suffix)
        }
        Stmt::Macro(m) => Some(verbatim_macro(&m.mac, m.semi_token.is_some(), shape)),
        Stmt::Item(item) => Some(items::item_text(item, shape.indent)),
    }
}

/// A statement macro: the generator's markers (`__nhpid_comment!`, `__nhpid_blank!`) verbatim
/// on one line, other macros as calls.
fn verbatim_macro(m: &syn::Macro, semi: bool, shape: Shape) -> String {
    let name = types::path(&m.path, false);
    let semi = if semi { ";" } else { "" };
    if name.starts_with("__nhpid_") {
        return format!("{name}!({}){semi}", m.tokens);
    }
    let e = Expr::Macro(syn::ExprMacro {
        attrs: Vec::new(),
        mac: m.clone(),
    });
    let sh = shape.sub_width(semi.len()).unwrap_or(shape);
    let text = exprs::expr(&e, sh).unwrap_or_else(|| exprs::flat(&e));
    format!("{text}{semi}")
}

fn local(l: &syn::Local, shape: Shape) -> Option<String> {
    let pat_shape = shape.offset_left(4)?.sub_width(1)?;
    let (pat, ty) = match &l.pat {
        syn::Pat::Type(t) => (&*t.pat, Some(&*t.ty)),
        p => (p, None),
    };
    let mut result = format!("let {}", types::pat(pat, pat_shape)?);
    if let Some(ty) = ty {
        let ty_shape = shape
            .offset_left(super::last_line_width(&result) + 2)?
            .sub_width(2)?;
        result.push_str(": ");
        result.push_str(&types::ty(ty, ty_shape)?);
    }
    let Some(init) = &l.init else {
        result.push(';');
        return Some(result);
    };
    result.push_str(" =");
    let nested_shape = shape.sub_width(1)?;
    result = assign_rhs(result, &init.expr, nested_shape)?;
    if let Some((_, else_e)) = &init.diverge {
        let Expr::Block(b) = &**else_e else {
            return None;
        };
        let same_line = if !result.contains('\n') {
            nested_shape.width.saturating_sub(result.len()) >= 7
        } else {
            result.ends_with([')', ']', '}'])
                && result
                    .rsplit('\n')
                    .next()
                    .is_some_and(|l| l.len() - l.trim_start().len() <= shape.indent.width())
        };
        if same_line {
            result.push_str(" else ");
        } else {
            result.push_str(&shape.indent.newline());
            result.push_str("else ");
        }
        result.push_str(&block_with_prefix("", &b.block, shape)?);
    }
    result.push(';');
    Some(result)
}

/// rustfmt's `rewrite_assign_rhs`: `lhs` (ending in `=` or `:`) followed by `rhs` on the same
/// line, or on the next line one level deeper when that is better.
pub fn assign_rhs(lhs: String, rhs: &Expr, shape: Shape) -> Option<String> {
    let lw = super::last_line_width(&lhs).saturating_sub(if lhs.contains('\n') {
        shape.indent.width()
    } else {
        0
    });
    let orig_shape = shape.offset_left(lw + 1).unwrap_or(Shape {
        width: 0,
        offset: shape.offset + lw + 1,
        ..shape
    });
    let orig = exprs::expr(rhs, orig_shape);
    let r = choose_rhs(rhs, orig_shape, orig)?;
    Some(lhs + &r)
}

fn choose_rhs(e: &Expr, shape: Shape, orig: Option<String>) -> Option<String> {
    if let Some(s) = &orig {
        if s.is_empty() {
            return Some(String::new());
        }
        if !s.contains('\n') && str_width(s) <= shape.width {
            return Some(format!(" {s}"));
        }
    }
    let new_shape = Shape::indented(shape.indent.block_indent()).sub_width(shape.rhs_overhead())?;
    let new = exprs::expr(e, new_shape);
    let new_indent = shape.indent.block_indent().newline();
    match (orig, new) {
        (Some(o), Some(n)) if !super::fits(&n, new_shape) => Some(format!(" {o}")),
        (Some(o), Some(n)) if prefer_next_line(&o, &n) => Some(format!("{new_indent}{n}")),
        (None, Some(n)) => Some(format!("{new_indent}{n}")),
        (None, None) => None,
        (Some(o), _) => Some(format!(" {o}")),
    }
}

/// rustfmt's `prefer_next_line` (default tactic).
pub fn prefer_next_line(orig: &str, next: &str) -> bool {
    !next.contains('\n')
        || count_newlines(orig) > count_newlines(next) + 1
        || first_line_ends_with(orig, '(') && !first_line_ends_with(next, '(')
        || first_line_ends_with(orig, '{') && !first_line_ends_with(next, '{')
        || first_line_ends_with(orig, '[') && !first_line_ends_with(next, '[')
}
