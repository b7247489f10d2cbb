//! Expressions, one nom parser per precedence level: sum > product > unary minus > power
//! (right-associative, its exponent a unary so `2^-x` works) > atom. Spans cover the whole
//! written form, parentheses included, so carets sit under what the user wrote.
//!
//! Every parser carries the nesting level it runs at: each `(` (grouping or a call's arguments),
//! unary `-` and exponent `^` recurses one level deeper, and past [`MAX_NESTING`] the opener is
//! reported (E0008) instead, so no input can run the recursion off the stack. A matrix
//! metric's `[`s count too: its entries start at [`nested_expr`]'s level.

use nom::branch::alt;
use nom::combinator::{cut, opt, value};
use nom::multi::many0;
use nom::sequence::pair;
use nom::{Err, Parser};

use super::MAX_NESTING;
use super::tokens::token_if;
use super::tokens::{
    PResult, SyntaxError, Tokens, close, describe, expected, is_item_keyword, punct, rest_of_list,
};
use crate::ast::{Expr, ExprKind, Ident};
use crate::codes;
use crate::diagnostic::Diagnostic;
use crate::lexer::Tok;
use crate::span::Span;
use crate::system::BinOp;

/// An expression at the top of an item.
pub(super) fn expr(i: Tokens) -> PResult<Expr> {
    sum(i, 0)
}

/// An expression already `depth` levels inside brackets of the item (a metric's entries).
pub(super) fn nested_expr<'a>(depth: u32) -> impl Fn(Tokens<'a>) -> PResult<'a, Expr> {
    move |i| sum(i, depth)
}

/// The level inside the opener that `at` starts with (met at level `depth`): one deeper, or a
/// failure pointing at the opener when that passes [`MAX_NESTING`].
fn deeper(at: Tokens, depth: u32) -> Result<u32, Err<SyntaxError>> {
    let level = depth + 1;
    if level <= MAX_NESTING {
        return Ok(level);
    }
    let t = at.peek();
    let diag = Diagnostic::error(codes::TOO_DEEP, "expression nested too deeply", t.span)
        .with_label(&format!("{} opens nesting level {level}", describe(&t.tok)))
        .with_note(&format!(
            "expressions nest at most {MAX_NESTING} levels: each `(`, `[`, unary `-` and `^` opens one"
        ))
        .with_help("remove redundant parentheses, or name inner parts with `let`");
    Err(Err::Failure(SyntaxError {
        diag: Box::new(diag),
        resume: at,
    }))
}

fn sum(i: Tokens, depth: u32) -> PResult<Expr> {
    left_assoc(i, depth, term, [BinOp::Add, BinOp::Sub], |i| {
        alt((value(BinOp::Add, punct('+')), value(BinOp::Sub, punct('-')))).parse(i)
    })
}

fn term(i: Tokens, depth: u32) -> PResult<Expr> {
    left_assoc(i, depth, unary, [BinOp::Mul, BinOp::Div], |i| {
        alt((value(BinOp::Mul, punct('*')), value(BinOp::Div, punct('/')))).parse(i)
    })
}

/// Chains of more operands than this are built as balanced trees, depth `log₂ n` instead of
/// `n`, so that every walk over the AST (checker, printer, lowering) stays shallow for a sum of
/// thousands of terms. Shorter chains keep the left-leaning shape they are written in.
const BALANCE_FROM: usize = 32;

/// `operand (op operand)*`, folded to the left. The operand after an operator is `cut`, so
/// `x + ;` reports the missing operand rather than ending the sum at `+`. `[direct, inverse]`
/// are the chain's two operators (`+ −` or `* /`).
fn left_assoc<'a>(
    i: Tokens<'a>,
    depth: u32,
    operand: fn(Tokens<'a>, u32) -> PResult<'a, Expr>,
    ops: [BinOp; 2],
    op: impl Fn(Tokens<'a>) -> PResult<'a, BinOp>,
) -> PResult<'a, Expr> {
    let (i, first) = operand(i, depth)?;
    let (i, rest) = many0(pair(op, cut(|i| operand(i, depth)))).parse(i)?;
    if rest.len() + 1 >= BALANCE_FROM {
        let mut items = vec![(false, first)];
        items.extend(rest.into_iter().map(|(op, e)| (op == ops[1], e)));
        return Ok((i, balanced(items, ops)));
    }
    let folded = rest
        .into_iter()
        .fold(first, |lhs, (op, rhs)| binary(op, lhs, rhs));
    Ok((i, folded))
}

/// The chain `x₀ ∘₁ x₁ ∘₂ x₂ …` (each `(inverse, x)`: `∘` is `ops[1]` when `inverse`) as a
/// balanced tree with the same value: `L ∘ (R)` where, when `R` starts with the inverse
/// operator, every operator inside `R` is flipped (`a − b + c = a − (b − c)`,
/// `a / b * c = a / (b / c)`). The first item's flag is ignored.
fn balanced(mut items: Vec<(bool, Expr)>, ops: [BinOp; 2]) -> Expr {
    if items.len() == 1 {
        return items.pop().expect("one item").1;
    }
    let mut right = items.split_off(items.len() / 2);
    let inverse = right[0].0;
    if inverse {
        for (flag, _) in &mut right {
            *flag = !*flag;
        }
    }
    let (l, r) = (balanced(items, ops), balanced(right, ops));
    binary(ops[usize::from(inverse)], l, r)
}

fn binary(op: BinOp, lhs: Expr, rhs: Expr) -> Expr {
    let span = lhs.span.to(rhs.span);
    Expr::new(ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)), span)
}

fn unary(i: Tokens, depth: u32) -> PResult<Expr> {
    alt((|i| negation(i, depth), |i| power(i, depth))).parse(i)
}

fn negation(i: Tokens, depth: u32) -> PResult<Expr> {
    let (rest, minus) = punct('-')(i)?;
    let inner = deeper(i, depth)?;
    let (rest, e) = cut(|i| unary(i, inner)).parse(rest)?;
    let span = minus.to(e.span);
    Ok((rest, Expr::new(ExprKind::Neg(Box::new(e)), span)))
}

fn power(i: Tokens, depth: u32) -> PResult<Expr> {
    let (i, base) = atom(i, depth)?;
    let (i, exp) = opt(|i| exponent(i, depth)).parse(i)?;
    let e = match exp {
        Some(exp) => binary(BinOp::Pow, base, exp),
        None => base,
    };
    Ok((i, e))
}

/// `^ unary`, the exponent one level deeper.
fn exponent(i: Tokens, depth: u32) -> PResult<Expr> {
    let (rest, _) = punct('^')(i)?;
    let inner = deeper(i, depth)?;
    cut(|i| unary(i, inner)).parse(rest)
}

fn atom(i: Tokens, depth: u32) -> PResult<Expr> {
    alt((
        number,
        |i| parenthesised(i, depth),
        |i| name_call_or_index(i, depth),
        |i| Err(Err::Error(expected(i, "an expression"))),
    ))
    .parse(i)
}

fn number(i: Tokens) -> PResult<Expr> {
    token_if(
        i,
        |t| match t.tok {
            Tok::Num(n) => Some(Expr::new(ExprKind::Num(n), t.span)),
            _ => None,
        },
        |i| expected(i, "a number"),
    )
}

fn parenthesised(i: Tokens, depth: u32) -> PResult<Expr> {
    let (rest, open) = punct('(')(i)?;
    let level = deeper(i, depth)?;
    let (i, (inner, close)) = cut(pair(|i| sum(i, level), close('(', open, ""))).parse(rest)?;
    // the parentheses belong to the span, so carets cover them
    Ok((
        i,
        Expr {
            span: open.to(close),
            ..inner
        },
    ))
}

/// `x`, `f(args)` or `Q[i, j]`. Item keywords are not names, so a missing `;` before the next
/// item reads as "expected an expression, found keyword `...`".
fn name_call_or_index(i: Tokens, depth: u32) -> PResult<Expr> {
    let (i, id) = token_if(
        i,
        |t| match &t.tok {
            Tok::Ident(name) if !is_item_keyword(name) => Some(Ident {
                name: name.clone(),
                span: t.span,
            }),
            _ => None,
        },
        |i| expected(i, "a name"),
    )?;
    if let (i, Some((args, close))) = opt(|i| call_args(i, depth)).parse(i)? {
        let span = id.span.to(close);
        return Ok((i, Expr::new(ExprKind::Call(id, args), span)));
    }
    if let (i, Some((row, col, close))) = opt(index_args).parse(i)? {
        let span = id.span.to(close);
        let kind = ExprKind::Index {
            base: id,
            i: row,
            j: col,
        };
        return Ok((i, Expr::new(kind, span)));
    }
    let span = id.span;
    Ok((i, Expr::new(ExprKind::Name(id), span)))
}

/// `(args)`, the arguments one level deeper.
fn call_args(i: Tokens, depth: u32) -> PResult<(Vec<Expr>, Span)> {
    let (rest, open) = punct('(')(i)?;
    let level = deeper(i, depth)?;
    cut(rest_of_list('(', open, nested_expr(level))).parse(rest)
}

/// A matrix index as written, with its span.
type Index = (u32, Span);

/// `[i, j]`, giving both indices and the `]`'s span.
fn index_args(i: Tokens) -> PResult<(Index, Index, Span)> {
    let (i, open) = punct('[')(i)?;
    let (i, (row, _, col, close)) =
        cut((index, punct(','), index, close('[', open, ""))).parse(i)?;
    Ok((i, (row, col, close)))
}

fn index(i: Tokens) -> PResult<Index> {
    token_if(
        i,
        |t| match t.tok {
            Tok::Num(n) if n.den == 1 => u32::try_from(n.num).ok().map(|k| (k, t.span)),
            _ => None,
        },
        |i| expected(i, "a matrix index (a whole number such as `0`)"),
    )
}
