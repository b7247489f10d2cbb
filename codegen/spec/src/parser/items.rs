//! Items: `KEYWORD body ;`. The keyword picks the body (`alt` over the keywords), and the body is
//! committed once its keyword matched.

use nom::branch::alt;
use nom::combinator::{consumed, cut, map, opt};
use nom::{Err, Input, Parser};

use super::expr::{expr, nested_expr};
use super::tokens::{
    PResult, SyntaxError, Tokens, close, describe, expected, expected_with_help, ident, keyword,
    list, punct, rest_of_list, token_if,
};
use crate::ast::*;
use crate::codes;
use crate::diagnostic::Diagnostic;
use crate::lexer::Tok;
use crate::span::Span;
use crate::suggest::closest;
use crate::system::Number;
use crate::vocab::ITEM_KEYWORDS;

/// One item with its `;`. A `;` missing right before the next item (or `}`) is not fatal: the
/// item comes back with that diagnostic, so neither item is lost.
pub(super) fn item(i: Tokens) -> PResult<(Item, Option<Diagnostic>)> {
    let kw = i.peek();
    let (rest, (body, kind)) = consumed(item_body).parse(i)?;
    let keyword = kw.span;
    let body_end = body.last_span().unwrap_or(keyword);
    if let (rest, Some(semi)) = opt(punct(';')).parse(rest)? {
        let span = keyword.to(semi);
        return Ok((
            rest,
            (
                Item {
                    kind,
                    keyword,
                    span,
                },
                None,
            ),
        ));
    }
    let name = match &kw.tok {
        Tok::Ident(s) => s.as_str(),
        _ => "",
    };
    let diag = missing_semicolon(name, body_end, rest);
    if rest.at_item_keyword() || rest.peek().tok == Tok::Punct('}') {
        let span = keyword.to(body_end);
        Ok((
            rest,
            (
                Item {
                    kind,
                    keyword,
                    span,
                },
                Some(diag),
            ),
        ))
    } else {
        Err(Err::Failure(SyntaxError {
            diag: Box::new(diag),
            resume: rest,
        }))
    }
}

fn missing_semicolon(kw: &str, body_end: Span, rest: Tokens) -> Diagnostic {
    let next = rest.peek();
    let message = format!("expected `;`, found {}", describe(&next.tok));
    let mut d = Diagnostic::error(codes::EXPECTED, message, body_end.after())
        .with_label("expected `;` here")
        .with_secondary(next.span, "unexpected token");
    if next.tok == Tok::Punct('=') && matches!(kw, "constraint" | "morse" | "potential" | "kinetic")
    {
        d = d.with_help(&format!(
            "`{kw}` takes an expression only; `= 0` is implied for constraints"
        ));
    }
    d
}

/// `kw` then its body, committed.
fn kw<'a>(
    name: &'static str,
    body: impl Parser<Tokens<'a>, Output = ItemKind, Error = SyntaxError<'a>>,
) -> impl Parser<Tokens<'a>, Output = ItemKind, Error = SyntaxError<'a>> {
    map((keyword(name), cut(body)), |(_, kind)| kind)
}

fn item_body(i: Tokens) -> PResult<ItemKind> {
    alt((
        kw("space", map(list(factor), ItemKind::Space)),
        kw("param", map(list(num_assign), ItemKind::Param)),
        kw("gains", map(list(num_assign), ItemKind::Gains)),
        kw("disturbance", map(list(num_assign), ItemKind::Disturbance)),
        kw("initial", map(list(assign), ItemKind::Initial)),
        kw("reference", map(list(assign), ItemKind::Reference)),
        kw("limit", map(list(assign), ItemKind::Limit)),
        kw(
            "let",
            map((ident("a name"), punct('='), expr), |(n, _, e)| {
                ItemKind::Let(n, e)
            }),
        ),
        kw(
            "option",
            map(
                (
                    ident("an option name"),
                    punct('='),
                    ident("an option value"),
                ),
                |(n, _, v)| ItemKind::Option(n, v),
            ),
        ),
        kw(
            "input",
            map((ident("an input name"), punct('='), expr), |(n, _, e)| {
                ItemKind::Input(n, e)
            }),
        ),
        kw("metric", map(metric, ItemKind::Metric)),
        kw("kinetic", map(expr, ItemKind::Kinetic)),
        kw("constraint", map(expr, ItemKind::Constraint)),
        kw("morse", map(expr, ItemKind::Morse)),
        kw("potential", map(expr, ItemKind::Potential)),
        not_an_item,
    ))
    .parse(i)
}

/// The item does not start with a keyword. The offending token is skipped before recovery, so
/// recovery cannot stop on it.
fn not_an_item(i: Tokens) -> PResult<ItemKind> {
    let t = i.peek();
    let diag = match &t.tok {
        Tok::Ident(other) => {
            let d = Diagnostic::error(
                codes::UNKNOWN_ITEM,
                format!("unknown item `{other}`"),
                t.span,
            )
            .with_label("not an item keyword");
            match closest(other, ITEM_KEYWORDS.iter().copied()) {
                Some(k) => d.with_help(&format!("did you mean `{k}`?")),
                None => d.with_note(&format!("items are: {}", ITEM_KEYWORDS.join(", "))),
            }
        }
        _ => *expected(i, "an item keyword").diag,
    };
    Err(Err::Failure(SyntaxError {
        diag: Box::new(diag),
        resume: i.take_from(1),
    }))
}

/// `x: R` or `Q: SO3(a, b, c)`.
fn factor(i: Tokens) -> PResult<FactorDecl> {
    let (i, name) = ident("a coordinate name")(i)?;
    let kind = ident("a factor kind (`R`, `S1`, `SO3(a, b, c)`)");
    let (i, (_, kind, args)) = cut((punct(':'), kind, opt(velocity_names))).parse(i)?;
    let end = args.as_ref().map_or(kind.span, |(_, close)| *close);
    let decl = FactorDecl {
        span: name.span.to(end),
        name,
        kind,
        args: args.map(|(names, _)| names),
    };
    Ok((i, decl))
}

fn velocity_names(i: Tokens) -> PResult<(Vec<Ident>, Span)> {
    let (i, open) = punct('(')(i)?;
    cut(rest_of_list('(', open, ident("a velocity name"))).parse(i)
}

/// `NAME = NUMBER` with an optional minus: parameters, gains and disturbances.
fn num_assign(i: Tokens) -> PResult<NumAssign> {
    let (i, name) = ident("a name")(i)?;
    let (i, (_, (value, value_span))) = cut((punct('='), signed_number)).parse(i)?;
    let assign = NumAssign {
        span: name.span.to(value_span),
        name,
        value,
        value_span,
    };
    Ok((i, assign))
}

fn signed_number(i: Tokens) -> PResult<(Number, Span)> {
    let (i, minus) = opt(punct('-')).parse(i)?;
    let (i, (n, s)) = token_if(
        i,
        |t| match t.tok {
            Tok::Num(n) => Some((n, t.span)),
            _ => None,
        },
        |i| {
            expected_with_help(
                i,
                "a number",
                "parameters, gains and disturbances take plain numbers; use `let` for expressions",
            )
        },
    )?;
    let value = match minus {
        Some(_) => n.checked_neg().unwrap_or(n),
        None => n,
    };
    Ok((i, (value, minus.unwrap_or(s).to(s))))
}

/// `NAME = EXPR`: initial values.
fn assign(i: Tokens) -> PResult<Assign> {
    let (i, name) = ident("a name")(i)?;
    let (i, (_, value)) = cut((punct('='), expr)).parse(i)?;
    let assign = Assign {
        span: name.span.to(value.span),
        name,
        value,
    };
    Ok((i, assign))
}

fn metric(i: Tokens) -> PResult<MetricExpr> {
    alt((diag_metric, matrix_metric, |i| {
        Err(Err::Error(expected_with_help(
            i,
            "`diag(...)` or a matrix `[[...], ...]`",
            "to give the kinetic energy instead, write `kinetic EXPR;`",
        )))
    }))
    .parse(i)
}

/// `diag(e, ...)`, its entries one level deep. Both tokens are matched before committing, so a
/// `diag` without `(` falls through to the metric error.
fn diag_metric(i: Tokens) -> PResult<MetricExpr> {
    let (i, (start, open)) = (keyword("diag"), punct('(')).parse(i)?;
    let (i, (entries, close)) = cut(rest_of_list('(', open, nested_expr(1))).parse(i)?;
    Ok((i, MetricExpr::Diag(entries, start.to(close))))
}

/// `[[e, ...], ...]`, its entries two levels deep.
fn matrix_metric(i: Tokens) -> PResult<MetricExpr> {
    let (i, open) = punct('[')(i)?;
    let (i, (rows, close)) = cut((list(matrix_row), close('[', open, "`,` or "))).parse(i)?;
    Ok((i, MetricExpr::Matrix(rows, open.to(close))))
}

fn matrix_row(i: Tokens) -> PResult<(Vec<Expr>, Span)> {
    let (i, open) = punct('[')(i)?;
    let (i, (entries, close)) = cut(rest_of_list('[', open, nested_expr(2))).parse(i)?;
    Ok((i, (entries, open.to(close))))
}
