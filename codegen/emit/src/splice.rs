//! Putting the expression trees of a method back into its parsed skeleton.
//!
//! The expression printer ([`crate::expr::Printer`]) builds the arithmetic of a body as syn
//! trees and hands the block emitter placeholders in its tokens — `__nhpid_stmts!(k);` for a
//! run of `let` statements, `__nhpid_expr!(k)` for an expression — so only the small rest of a
//! method (its signature, factorisations, calls, returned values) is parsed; the trees then
//! replace the placeholders. Each tree is what syn would parse from the tokens it stands for,
//! and every expression placeholder sits where an expression list item or a `let` initialiser
//! does, so the result is the tree of the whole method's tokens.

use crate::expr::Spliced;
use proc_macro2::{TokenStream, TokenTree};
use syn::{Expr, Stmt};

/// The name of the expression placeholder macro.
pub const EXPR: &str = "__nhpid_expr";
/// The name of the statement-run placeholder macro.
pub const STMTS: &str = "__nhpid_stmts";

/// Replaces every placeholder in `block` (a method's body) by its tree from `spliced`.
///
/// Panics when a placeholder has no tree or a tree is left over: the block emitter put one
/// where this walk does not look, a bug of the generator.
pub fn fill(block: &mut syn::Block, spliced: Spliced) {
    if spliced.exprs.is_empty() && spliced.stmts.is_empty() {
        return;
    }
    let mut exprs: Vec<Option<Expr>> = spliced.exprs.into_iter().map(Some).collect();
    let mut runs: Vec<Option<Vec<Stmt>>> = spliced.stmts.into_iter().map(Some).collect();
    let mut left = exprs.len() + runs.len();
    let stmts = std::mem::take(&mut block.stmts);
    let mut out =
        Vec::with_capacity(stmts.len() + runs.iter().flatten().map(Vec::len).sum::<usize>());
    for mut s in stmts {
        match &mut s {
            Stmt::Macro(m) if m.mac.path.is_ident(STMTS) => {
                let run = index(&m.mac.tokens)
                    .and_then(|k| runs.get_mut(k))
                    .and_then(Option::take)
                    .expect("each statement placeholder has its own run");
                left -= 1;
                out.extend(run);
                continue;
            }
            Stmt::Local(l) => {
                if let Some(init) = &mut l.init {
                    expr(&mut init.expr, &mut exprs, &mut left);
                }
            }
            Stmt::Expr(e, _) => expr(e, &mut exprs, &mut left),
            Stmt::Item(_) | Stmt::Macro(_) => {}
        }
        out.push(s);
    }
    block.stmts = out;
    assert_eq!(left, 0, "a placeholder outside the spliced positions");
}

/// The index a placeholder's tokens hold.
fn index(tokens: &TokenStream) -> Option<usize> {
    match tokens.clone().into_iter().next() {
        Some(TokenTree::Literal(l)) => l.to_string().parse::<usize>().ok(),
        _ => None,
    }
}

fn expr(e: &mut Expr, table: &mut [Option<Expr>], left: &mut usize) {
    let mut each = |es: &mut dyn Iterator<Item = &mut Expr>| {
        for x in es {
            expr(x, table, left);
        }
    };
    match e {
        Expr::Macro(m) if m.mac.path.is_ident(EXPR) => {
            let tree = index(&m.mac.tokens)
                .and_then(|k| table.get_mut(k))
                .and_then(Option::take)
                .expect("each placeholder has its own tree");
            *left -= 1;
            *e = tree;
        }
        Expr::Array(a) => each(&mut a.elems.iter_mut()),
        Expr::Tuple(t) => each(&mut t.elems.iter_mut()),
        Expr::Call(c) => each(&mut std::iter::once(&mut *c.func).chain(c.args.iter_mut())),
        Expr::MethodCall(m) => {
            each(&mut std::iter::once(&mut *m.receiver).chain(m.args.iter_mut()))
        }
        Expr::Paren(p) => each(&mut std::iter::once(&mut *p.expr)),
        Expr::Reference(r) => each(&mut std::iter::once(&mut *r.expr)),
        Expr::Unary(u) => each(&mut std::iter::once(&mut *u.expr)),
        Expr::Try(t) => each(&mut std::iter::once(&mut *t.expr)),
        Expr::Binary(b) => each(&mut [&mut *b.left, &mut *b.right].into_iter()),
        Expr::Index(i) => each(&mut [&mut *i.expr, &mut *i.index].into_iter()),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::{ToTokens, quote};

    fn tree(s: &str) -> Expr {
        syn::parse_str(s).unwrap()
    }

    fn body(tokens: proc_macro2::TokenStream) -> syn::Block {
        syn::parse2(quote!({ #tokens })).unwrap()
    }

    #[test]
    fn fills_expressions_and_statement_runs_in_order() {
        let mut b = body(quote! {
            let x = q[0];
            __nhpid_stmts!(0);
            let y = __nhpid_expr!(1);
            __nhpid_blank!();
            finite("rhs", &[SVector::from([x, __nhpid_expr!(0)]).as_slice()])?;
            __nhpid_stmts!(1);
            Ok(rows([[__nhpid_expr!(2), y]]))
        });
        let let_of = |s: &str| syn::parse_str::<Stmt>(s).unwrap();
        let spliced = Spliced {
            exprs: vec![tree("a * b"), tree("(x + 1.0) / y"), tree("-z")],
            stmts: vec![
                vec![let_of("let a = x * x;"), let_of("let b = a + 2.0;")],
                vec![let_of("let z = y.sqrt();")],
            ],
        };
        fill(&mut b, spliced);
        let expected = body(quote! {
            let x = q[0];
            let a = x * x;
            let b = a + 2.0;
            let y = (x + 1.0) / y;
            __nhpid_blank!();
            finite("rhs", &[SVector::from([x, a * b]).as_slice()])?;
            let z = y.sqrt();
            Ok(rows([[-z, y]]))
        });
        assert_eq!(
            b.to_token_stream().to_string(),
            expected.to_token_stream().to_string()
        );
    }

    #[test]
    #[should_panic(expected = "outside the spliced positions")]
    fn a_tree_left_over_is_a_bug() {
        let mut b = body(quote!(let x = __nhpid_expr!(0);));
        fill(
            &mut b,
            Spliced {
                exprs: vec![tree("1.0"), tree("2.0")],
                stmts: Vec::new(),
            },
        );
    }

    #[test]
    #[should_panic(expected = "its own tree")]
    fn a_placeholder_used_twice_is_a_bug() {
        let mut b = body(quote!(let x = [__nhpid_expr!(0), __nhpid_expr!(0)];));
        fill(
            &mut b,
            Spliced {
                exprs: vec![tree("1.0")],
                stmts: Vec::new(),
            },
        );
    }
}
