//! The parser: nom combinators over the lexer's tokens, with error recovery. An item that fails
//! to parse is reported and skipped up to its `;` (or the next item keyword, or the closing
//! `}`), so one run reports every independent syntax error.
//!
//! The grammar lives in [`items`] and [`expr`], built from the one-token parsers in [`tokens`].
//! The file level (header, the item loop with recovery, trailing text) stays a plain loop here:
//! recovery is about what to skip, which reads best written out.

mod expr;
mod items;
mod tokens;

use nom::combinator::cut;
use nom::{Err, Input, Offset, Parser};

use crate::ast::*;
use crate::codes;
use crate::diagnostic::Diagnostic;
use crate::lexer::{Tok, lex};
use crate::span::Span;
use tokens::{SyntaxError, Tokens, expected_with_help, ident, keyword, punct};

/// How many levels deep an expression may nest: each `(` (grouping or a call's arguments), `[`
/// of a matrix metric, unary `-` and exponent `^` opens one, and an opener past the limit is an
/// error ([`codes::TOO_DEEP`]). The parser recurses once per level, and a debug build survives
/// only about 90 levels on a 2 MB thread, so the limit leaves the stack mostly to the caller.
pub const MAX_NESTING: u32 = 32;

/// Parses one spec file. On failure returns every syntax error found (lexical errors included).
///
/// ```
/// let file = nhpid_spec::parse("system S { space x: R; morse x^2; }").unwrap();
/// assert_eq!(file.name.name, "S");
/// assert_eq!(file.items.len(), 2);
/// ```
pub fn parse(src: &str) -> Result<SpecFile, Vec<Diagnostic>> {
    let (toks, comments, mut diags) = lex(src);
    let file = file(Tokens(&toks), comments, &mut diags);
    match file {
        Some(f) if diags.is_empty() => Ok(f),
        _ if diags.is_empty() => {
            // every failure path records a diagnostic; this is a safety net, not a panic
            Err(vec![Diagnostic::error(
                codes::EXPECTED,
                "could not parse the spec",
                Span::new(0, 0),
            )])
        }
        _ => Err(diags),
    }
}

/// Parses a lone expression, such as a command-line value (`cos(0.6)`): the whole text must be
/// one expression of the spec grammar.
///
/// ```
/// assert!(nhpid_spec::parse_expr("2*cos(0.6)").is_ok());
/// assert!(nhpid_spec::parse_expr("2*").is_err());
/// ```
pub fn parse_expr(src: &str) -> Result<Expr, Vec<Diagnostic>> {
    let (toks, _, diags) = lex(src);
    if !diags.is_empty() {
        return Err(diags);
    }
    match expr::expr(Tokens(&toks)) {
        Ok((rest, e)) if rest.peek().tok == Tok::Eof => Ok(e),
        Ok((rest, _)) => Err(vec![
            Diagnostic::error(
                codes::TRAILING,
                "unexpected text after the expression",
                rest.peek().span,
            )
            .with_label("the expression ends before this"),
        ]),
        Err(e) => Err(reported(e).map(|e| vec![*e.diag]).unwrap_or_else(|| {
            vec![Diagnostic::error(
                codes::EXPECTED,
                "could not parse the expression",
                Span::new(0, src.len()),
            )]
        })),
    }
}

/// The diagnostic of a failed parse. Every parser here works on complete input, so there is no
/// `Incomplete`; should one appear, `parse`'s safety net reports it.
fn reported(e: Err<SyntaxError>) -> Option<SyntaxError> {
    match e {
        Err::Error(e) | Err::Failure(e) => Some(e),
        Err::Incomplete(_) => None,
    }
}

/// `system NAME { ITEM* }` and nothing after. Records every diagnostic in `diags`; `None` when
/// the file is too broken to give a tree.
fn file(all: Tokens, comments: Vec<String>, diags: &mut Vec<Diagnostic>) -> Option<SpecFile> {
    let header = (system_keyword, cut(ident("a system name")), cut(punct('{'))).parse(all);
    let (mut i, (start, name, open)) = match header {
        Ok(ok) => ok,
        Err(e) => {
            diags.extend(reported(e).map(|e| *e.diag));
            return None;
        }
    };
    let mut items = Vec::new();
    loop {
        match i.peek().tok {
            Tok::Punct('}') => break,
            Tok::Eof => {
                let prev = all.0[..all.offset(&i)]
                    .last()
                    .map_or(Span::default(), |t| t.span);
                let d = Diagnostic::error(
                    codes::UNCLOSED,
                    "expected `}`, found end of file",
                    prev.after(),
                )
                .with_label("expected `}` to close the system")
                .with_secondary(open, "unclosed `{` opened here");
                diags.push(d);
                return None;
            }
            _ => match items::item(i) {
                Ok((rest, (item, missing_semicolon))) => {
                    items.push(item);
                    diags.extend(missing_semicolon);
                    i = rest;
                }
                Err(e) => {
                    let e = reported(e)?;
                    diags.push(*e.diag);
                    i = recover(e.resume);
                }
            },
        }
    }
    let close = i.peek().span;
    let after = i.take_from(1);
    if after.peek().tok != Tok::Eof {
        // up to the last real token, which sits just before `Eof`
        let last = &all.0[all.0.len().saturating_sub(2)];
        let rest = Span::new(after.peek().span.start, last.span.end);
        let d = Diagnostic::error(codes::TRAILING, "unexpected text after the system", rest)
            .with_label("after the closing `}`")
            .with_secondary(close, "the system ends here")
            .with_help("a spec file holds exactly one system");
        diags.push(d);
    }
    Some(SpecFile {
        comments,
        name,
        items,
        span: start.to(close),
    })
}

fn system_keyword(i: Tokens) -> tokens::PResult<Span> {
    keyword("system")(i).map_err(|_| {
        Err::Error(expected_with_help(
            i,
            "`system NAME { ... }`",
            "a spec file holds one `system NAME { ... }`",
        ))
    })
}

/// Skips to just after the next `;`, or to the next item keyword or closing `}` at depth 0.
fn recover(mut i: Tokens) -> Tokens {
    let mut depth = 0usize;
    loop {
        match &i.peek().tok {
            Tok::Eof => return i,
            Tok::Punct(';') if depth == 0 => return i.take_from(1),
            Tok::Punct('}') if depth == 0 => return i,
            // do not swallow the next item when the `;` is missing
            Tok::Ident(_) if depth == 0 && i.at_item_keyword() => return i,
            Tok::Punct('(' | '[' | '{') => depth += 1,
            Tok::Punct(')' | ']' | '}') => depth = depth.saturating_sub(1),
            _ => {}
        }
        i = i.take_from(1);
    }
}
