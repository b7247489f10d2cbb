//! Expressions, one nom parser per precedence level: sum > product > unary minus > power
//! (right-associative, its exponent a unary so `2^-x` works) > atom. Spans cover the whole
//! written form, parentheses included, so carets sit under what the user wrote.

use nom::branch::alt;
use nom::combinator::{cut, map, opt, value};
use nom::multi::many0;
use nom::sequence::{pair, preceded};
use nom::{Err, Parser};

use super::tokens::token_if;
use super::tokens::{PResult, Tokens, close, expected, is_item_keyword, punct, rest_of_list};
use crate::ast::{Expr, ExprKind, Ident};
use crate::lexer::Tok;
use crate::span::Span;
use crate::system::BinOp;

pub(super) fn expr(i: Tokens) -> PResult<Expr> {
    left_assoc(i, term, |i| {
        alt((value(BinOp::Add, punct('+')), value(BinOp::Sub, punct('-')))).parse(i)
    })
}

fn term(i: Tokens) -> PResult<Expr> {
    left_assoc(i, unary, |i| {
        alt((value(BinOp::Mul, punct('*')), value(BinOp::Div, punct('/')))).parse(i)
    })
}

/// `operand (op operand)*`, folded to the left. The operand after an operator is `cut`, so
/// `x + ;` reports the missing operand rather than ending the sum at `+`.
fn left_assoc<'a>(
    i: Tokens<'a>,
    operand: fn(Tokens<'a>) -> PResult<'a, Expr>,
    op: impl Fn(Tokens<'a>) -> PResult<'a, BinOp>,
) -> PResult<'a, Expr> {
    let (i, first) = operand(i)?;
    let (i, rest) = many0(pair(op, cut(operand))).parse(i)?;
    let folded = rest
        .into_iter()
        .fold(first, |lhs, (op, rhs)| binary(op, lhs, rhs));
    Ok((i, folded))
}

fn binary(op: BinOp, lhs: Expr, rhs: Expr) -> Expr {
    let span = lhs.span.to(rhs.span);
    Expr::new(ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)), span)
}

fn unary(i: Tokens) -> PResult<Expr> {
    let neg = map(pair(punct('-'), cut(unary)), |(minus, e)| {
        let span = minus.to(e.span);
        Expr::new(ExprKind::Neg(Box::new(e)), span)
    });
    alt((neg, power)).parse(i)
}

fn power(i: Tokens) -> PResult<Expr> {
    let (i, base) = atom(i)?;
    let (i, exp) = opt(preceded(punct('^'), cut(unary))).parse(i)?;
    let e = match exp {
        Some(exp) => binary(BinOp::Pow, base, exp),
        None => base,
    };
    Ok((i, e))
}

fn atom(i: Tokens) -> PResult<Expr> {
    alt((number, parenthesised, name_call_or_index, |i| {
        Err(Err::Error(expected(i, "an expression")))
    }))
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

fn parenthesised(i: Tokens) -> PResult<Expr> {
    let (i, open) = punct('(')(i)?;
    let (i, (inner, close)) = cut(pair(expr, close('(', open, ""))).parse(i)?;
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
fn name_call_or_index(i: Tokens) -> PResult<Expr> {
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
    if let (i, Some((args, close))) = opt(call_args).parse(i)? {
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

fn call_args(i: Tokens) -> PResult<(Vec<Expr>, Span)> {
    let (i, open) = punct('(')(i)?;
    cut(rest_of_list('(', open, expr)).parse(i)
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
