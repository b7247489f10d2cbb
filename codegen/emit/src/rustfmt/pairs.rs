//! rustfmt's `pairs.rs`: binary operators. A run of the same operator (`a + b + c`) is
//! flattened and laid out on one line, or one operand per line with the operator in front.

use super::exprs::expr;
use super::shape::Shape;
use super::trimmed_last_line_width;
use super::{MAX_WIDTH, TAB, first_line_width, is_single_line, last_line_width, wrap_str};
use syn::{BinOp, Expr};

pub fn op_str(op: &BinOp) -> &'static str {
    match op {
        BinOp::Add(_) => "+",
        BinOp::Sub(_) => "-",
        BinOp::Mul(_) => "*",
        BinOp::Div(_) => "/",
        BinOp::Rem(_) => "%",
        BinOp::And(_) => "&&",
        BinOp::Or(_) => "||",
        BinOp::BitXor(_) => "^",
        BinOp::BitAnd(_) => "&",
        BinOp::BitOr(_) => "|",
        BinOp::Shl(_) => "<<",
        BinOp::Shr(_) => ">>",
        BinOp::Eq(_) => "==",
        BinOp::Lt(_) => "<",
        BinOp::Le(_) => "<=",
        BinOp::Ne(_) => "!=",
        BinOp::Ge(_) => ">=",
        BinOp::Gt(_) => ">",
        BinOp::AddAssign(_) => "+=",
        BinOp::SubAssign(_) => "-=",
        BinOp::MulAssign(_) => "*=",
        BinOp::DivAssign(_) => "/=",
        BinOp::RemAssign(_) => "%=",
        BinOp::BitXorAssign(_) => "^=",
        BinOp::BitAndAssign(_) => "&=",
        BinOp::BitOrAssign(_) => "|=",
        BinOp::ShlAssign(_) => "<<=",
        BinOp::ShrAssign(_) => ">>=",
        _ => "?",
    }
}

/// A binary expression (`rewrite_all_pairs`, then `rewrite_pair`).
pub fn binary(e: &syn::ExprBinary, shape: Shape) -> Option<String> {
    rewrite_all_pairs(e, shape).or_else(|| {
        let infix = format!(" {} ", op_str(&e.op));
        rewrite_pair(
            |s| expr(&e.left, s),
            |s| expr(&e.right, s),
            ("", &infix, ""),
            shape,
            true,
        )
    })
}

struct PairList<'a> {
    list: Vec<(&'a Expr, Option<String>)>,
    separators: Vec<&'static str>,
}

fn flatten(top: &syn::ExprBinary, shape: Shape) -> PairList<'_> {
    let top_op = op_str(&top.op);
    // Depth-first, in order: the left spine of the same operator.
    let mut spine: Vec<&syn::ExprBinary> = vec![top];
    let mut node: &Expr = &top.left;
    while let Expr::Binary(b) = node
        && op_str(&b.op) == top_op
    {
        spine.push(b);
        node = &b.left;
    }
    let mut list = Vec::with_capacity(spine.len() + 1);
    let mut separators = Vec::with_capacity(spine.len());
    list.push((node, expr(node, shape)));
    for b in spine.iter().rev() {
        let sep = op_str(&b.op);
        separators.push(sep);
        let rhs: &Expr = &b.right;
        let rw = (|| {
            let rhs_offset = shape.rhs_overhead();
            let nested = shape
                .block_indent(TAB)
                .with_max_width()
                .sub_width(rhs_offset)?;
            let default_shape = nested.offset_left(sep.len() + 1)?;
            expr(rhs, default_shape)
        })();
        list.push((rhs, rw));
    }
    PairList { list, separators }
}

fn rewrite_all_pairs(e: &syn::ExprBinary, shape: Shape) -> Option<String> {
    let list = flatten(e, shape);
    rewrite_pairs_one_line(&list, shape).or_else(|| rewrite_pairs_multiline(&list, shape))
}

/// An upper bound on the text of `list` on one line, to allocate it once.
fn one_line_capacity(list: &PairList) -> usize {
    let operands: usize = list
        .list
        .iter()
        .map(|(_, r)| r.as_ref().map_or(0, String::len))
        .sum();
    operands + 4 * list.separators.len()
}

fn rewrite_pairs_one_line(list: &PairList, shape: Shape) -> Option<String> {
    let mut result = String::with_capacity(one_line_capacity(list));
    let base_shape = shape.block();
    for ((_, rewrite), s) in list.list.iter().zip(&list.separators) {
        let rewrite = rewrite.as_deref()?;
        if !is_single_line(rewrite) || result.len() > shape.width {
            return None;
        }
        result.push_str(rewrite);
        result.push(' ');
        result.push_str(s);
        result.push(' ');
    }
    let prefix_len = result.len();
    // The first line holds the prefix: past the width, no rewrite of the last operand can help.
    if prefix_len > shape.width {
        return None;
    }
    let last = list.list.last()?.0;
    let cur_shape = base_shape.offset_left(last_line_width(&result))?;
    // The checks below reject a broken last operand unless it starts with `{`; one starting with
    // `(`, or after a prefix wider than a tab, must then fit on the line, which its flat width
    // may already rule out (this prunes the retries of nested parenthesised sums).
    let starts_brace = matches!(last, Expr::Block(_) | Expr::Unsafe(_));
    let starts_paren = matches!(last, Expr::Paren(_) | Expr::Tuple(_));
    if !starts_brace
        && (starts_paren || prefix_len > TAB)
        && super::exprs::flat_lower_bound(last) > cur_shape.width
    {
        return None;
    }
    let last_rewrite = expr(last, cur_shape)?;
    result.push_str(&last_rewrite);
    if first_line_width(&result) > shape.width {
        return None;
    }
    if !(is_single_line(&result) || last_rewrite.starts_with('{'))
        && (last_rewrite.starts_with('(') || prefix_len > TAB)
    {
        return None;
    }
    wrap_str(result, shape)
}

fn rewrite_pairs_multiline(list: &PairList, shape: Shape) -> Option<String> {
    let rhs_offset = shape.rhs_overhead();
    let nested_shape = shape
        .block_indent(TAB)
        .with_max_width()
        .sub_width(rhs_offset)?;
    let indent_str = nested_shape.indent.newline();
    let mut result =
        String::with_capacity(one_line_capacity(list) + indent_str.len() * list.separators.len());
    result.push_str(list.list[0].1.as_deref()?);
    for ((e, default_rw), s) in list.list[1..].iter().zip(&list.separators) {
        let offset = if result.contains('\n') {
            0
        } else {
            shape.used_width()
        };
        if last_line_width(&result) + offset <= nested_shape.used_width() {
            // Snuggle the next operand onto the line to avoid an orphan.
            if let Some(line_shape) =
                shape.offset_left(s.len() + 2 + trimmed_last_line_width(&result))
                && let Some(rewrite) = expr(e, line_shape)
            {
                result.push(' ');
                result.push_str(s);
                result.push(' ');
                result.push_str(&rewrite);
                continue;
            }
        }
        result.push_str(&indent_str);
        result.push_str(s);
        result.push(' ');
        result.push_str(default_rw.as_deref()?);
    }
    Some(result)
}

/// rustfmt's `rewrite_pair` (also `as` casts and `[x; n]`): `front` puts the operator at the
/// start of the broken line, else at the end of the first.
pub fn rewrite_pair(
    lhs: impl Fn(Shape) -> Option<String>,
    rhs: impl Fn(Shape) -> Option<String>,
    (prefix, infix, suffix): (&str, &str, &str),
    shape: Shape,
    front: bool,
) -> Option<String> {
    let lhs_overhead = if front {
        shape.used_width()
    } else {
        shape.used_width() + prefix.len() + infix.trim_end().len()
    };
    let lhs_shape = Shape {
        width: budget(lhs_overhead),
        ..shape
    };
    let lhs_result = format!("{prefix}{}", lhs(lhs_shape)?);
    let rhs_orig = shape
        .offset_left(last_line_width(&lhs_result) + infix.len())
        .and_then(|s| s.sub_width(suffix.len()))
        .and_then(&rhs);
    if let Some(rhs_result) = &rhs_orig {
        let allow_same_line = lhs_result.len() <= TAB
            || rhs_result
                .split('\n')
                .next()
                .is_some_and(|l| l.ends_with('{'));
        if !rhs_result.contains('\n') || allow_same_line {
            let one_line_width = last_line_width(&lhs_result)
                + infix.len()
                + first_line_width(rhs_result)
                + suffix.len();
            if one_line_width <= shape.width {
                return Some(format!("{lhs_result}{infix}{rhs_result}{suffix}"));
            }
        }
    }
    let rhs_overhead = shape.rhs_overhead();
    let mut rhs_shape = Shape::indented(shape.indent.block_indent()).sub_width(rhs_overhead)?;
    let infix = if front {
        infix.trim_start()
    } else {
        infix.trim_end()
    };
    if front {
        rhs_shape = rhs_shape.offset_left(infix.len())?;
    }
    let rhs_result = rhs(rhs_shape)?;
    let indent_str = rhs_shape.indent.newline();
    let infix_with_sep = if front {
        format!("{indent_str}{infix}")
    } else {
        format!("{infix}{indent_str}")
    };
    Some(format!("{lhs_result}{infix_with_sep}{rhs_result}{suffix}"))
}

/// rustfmt's `context.budget(used)`.
pub fn budget(used: usize) -> usize {
    MAX_WIDTH.saturating_sub(used)
}
