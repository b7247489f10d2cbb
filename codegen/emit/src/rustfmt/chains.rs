//! rustfmt's `chains.rs` (block indent style): `a.b().c()?` on one line, or the root followed by
//! one `.child` per line, with the last child allowed to overflow.

use super::exprs::{self, call, is_block_expr};
use super::overflow::FORCE_ONE_LINE_CHAIN;
use super::shape::Shape;
use super::{CHAIN_WIDTH, TAB, first_line_width, last_line_extendable, last_line_width, str_width};
use super::{types, wrap_str};
use syn::Expr;

enum Kind<'a> {
    Parent(&'a Expr),
    Method(&'a syn::ExprMethodCall),
    Field(&'a syn::Member),
}

struct ChainItem<'a> {
    kind: Kind<'a>,
    tries: usize,
}

impl ChainItem<'_> {
    fn rewrite(&self, shape: Shape) -> Option<String> {
        let shape = shape.sub_width(self.tries)?;
        let rw = match &self.kind {
            Kind::Parent(e) => exprs::expr(e, shape)?,
            Kind::Method(m) => {
                let mut callee = format!(".{}", m.method);
                if let Some(t) = &m.turbofish {
                    callee.push_str("::");
                    callee.push_str(&types::generic_args(t));
                }
                call(&callee, m.args.iter().collect(), shape)?
            }
            Kind::Field(syn::Member::Named(i)) => format!(".{i}"),
            Kind::Field(syn::Member::Unnamed(i)) => format!(".{}", i.index),
        };
        Some(format!("{rw}{}", "?".repeat(self.tries)))
    }
}

fn items(e: &Expr) -> Vec<ChainItem<'_>> {
    // Outermost first.
    let mut subexprs: Vec<&Expr> = vec![e];
    loop {
        let next = match subexprs.last().unwrap() {
            Expr::MethodCall(m) => &*m.receiver,
            Expr::Field(f) => &*f.base,
            Expr::Try(t) => &*t.expr,
            _ => break,
        };
        subexprs.push(next);
    }
    let last = subexprs.len() - 1;
    let mut rev = Vec::new();
    let mut tries = 0;
    for (i, s) in subexprs.iter().enumerate() {
        let kind = if i == last {
            Kind::Parent(s)
        } else {
            match s {
                Expr::Try(_) => {
                    tries += 1;
                    continue;
                }
                Expr::MethodCall(m) => Kind::Method(m),
                Expr::Field(f) => Kind::Field(&f.member),
                _ => unreachable!(),
            }
        };
        rev.push(ChainItem { kind, tries });
        tries = 0;
    }
    rev.reverse();
    rev
}

pub fn chain(e: &Expr, shape: Shape) -> Option<String> {
    let all = items(e);
    let (parent, children) = all.split_first()?;
    if children.is_empty() {
        return parent.rewrite(shape);
    }
    let child_count = children.len();
    // format_root
    let mut root = parent.rewrite(shape)?;
    let Kind::Parent(pe) = parent.kind else {
        unreachable!()
    };
    let mut root_ends_with_block = is_block_expr(pe, &root);
    let tab_width = TAB.saturating_sub(shape.offset);
    let mut children = children;
    while root.len() <= tab_width && !root.contains('\n') {
        let item = &children[0];
        let s = shape.offset_left(root.len())?;
        match item.rewrite(s) {
            Some(r) => root.push_str(&r),
            None => break,
        }
        root_ends_with_block = last_line_extendable(&root);
        children = &children[1..];
        if children.is_empty() {
            break;
        }
    }
    if children.is_empty() {
        return wrap_str(root, shape);
    }
    let child_shape = if root_ends_with_block {
        shape.block_indent(0)
    } else {
        shape.block_indent(TAB)
    }
    .with_max_width();
    let mut rewrites = vec![root];
    for item in &children[..children.len() - 1] {
        rewrites.push(item.rewrite(child_shape)?);
    }
    // format_last_child
    let last = children.last()?;
    let extendable = last_line_extendable(&rewrites[0]);
    let almost_total = if extendable {
        last_line_width(&rewrites[0])
    } else {
        rewrites.iter().map(|r| str_width(r)).sum()
    } + last.tries;
    let one_line_budget = if child_count == 1 {
        shape.width
    } else {
        shape.width.min(CHAIN_WIDTH)
    }
    .saturating_sub(almost_total);
    let all_in_one_line = rewrites.iter().all(|s| !s.contains('\n')) && one_line_budget > 0;
    let last_shape = if all_in_one_line {
        shape.sub_width(last.tries)?
    } else if extendable {
        child_shape.sub_width(last.tries)?
    } else {
        child_shape.sub_width(shape.rhs_overhead() + last.tries)?
    };
    let mut fits_single_line = false;
    let mut last_str = None;
    if (all_in_one_line || extendable)
        && let Some(one_line_shape) = last_shape.offset_left(almost_total)
        && let Some(rw) = last.rewrite(one_line_shape)
    {
        let line_count = rw.lines().count();
        let could_fit_single_line = first_line_width(&rw) <= one_line_budget;
        if could_fit_single_line && line_count >= 5 {
            last_str = Some(rw);
            fits_single_line = all_in_one_line;
        } else {
            let ls = child_shape.sub_width(shape.rhs_overhead() + last.tries)?;
            match last.rewrite(ls) {
                Some(new_rw) if !could_fit_single_line => last_str = Some(new_rw),
                Some(new_rw) if new_rw.lines().count() >= line_count => {
                    last_str = Some(rw);
                    fits_single_line = could_fit_single_line && all_in_one_line;
                }
                Some(new_rw) => last_str = Some(new_rw),
                None => {
                    last_str = Some(rw);
                    fits_single_line = could_fit_single_line && all_in_one_line;
                }
            }
        }
    }
    let last_str = match last_str {
        Some(s) => s,
        None => last.rewrite(last_shape)?,
    };
    rewrites.push(last_str);
    // join_rewrites
    let connector = if fits_single_line {
        String::new()
    } else {
        if FORCE_ONE_LINE_CHAIN.with(|c| c.get()) {
            return None;
        }
        let mut ind = child_shape.indent;
        ind.alignment = child_shape.offset;
        ind.newline()
    };
    let mut result = rewrites[0].clone();
    for r in &rewrites[1..] {
        result.push_str(&connector);
        result.push_str(r);
    }
    wrap_str(result, shape)
}
