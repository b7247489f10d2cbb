//! The token stream as a nom input, the syntax-error type, and the one-token parsers the grammar
//! is built from.
//!
//! One rule keeps the diagnostics exact: a parser fails with `Err::Error` (backtrackable) only
//! when it has consumed nothing; once its first token matched, the rest is `cut`, so `alt`, `opt`
//! and `many0` never swallow an error made further on. The grammar is LL(1) (LL(2) for
//! `diag(`), so this loses nothing.

use nom::combinator::{cut, map, peek};
use nom::error::{ErrorKind, ParseError};
use nom::multi::many0;
use nom::sequence::preceded;
use nom::{Err, IResult, Input, Needed, Offset, Parser, branch::alt};

use crate::ast::Ident;
use crate::codes;
use crate::diagnostic::Diagnostic;
use crate::lexer::{Tok, Token};
use crate::span::Span;
use crate::vocab::ITEM_KEYWORDS;

/// The tokens still to parse. A stream from the lexer ends with `Eof`, which no parser
/// consumes, so [`Tokens::peek`] always has a token to show (only the prefixes nom hands back
/// from `consumed` can be empty, and those are never peeked).
#[derive(Clone, Copy, Debug)]
pub(super) struct Tokens<'a>(pub &'a [Token]);

impl<'a> Tokens<'a> {
    pub fn peek(&self) -> &'a Token {
        &self.0[0]
    }

    /// The span of the last token, if any (for the end of a consumed stretch).
    pub fn last_span(&self) -> Option<Span> {
        self.0.last().map(|t| t.span)
    }

    pub fn at_item_keyword(&self) -> bool {
        matches!(&self.peek().tok, Tok::Ident(s) if is_item_keyword(s))
    }
}

impl<'a> Input for Tokens<'a> {
    type Item = &'a Token;
    type Iter = std::slice::Iter<'a, Token>;
    type IterIndices = std::iter::Enumerate<Self::Iter>;

    fn input_len(&self) -> usize {
        self.0.len()
    }

    fn take(&self, index: usize) -> Self {
        Tokens(&self.0[..index])
    }

    fn take_from(&self, index: usize) -> Self {
        Tokens(&self.0[index..])
    }

    fn take_split(&self, index: usize) -> (Self, Self) {
        let (prefix, suffix) = self.0.split_at(index);
        (Tokens(suffix), Tokens(prefix))
    }

    fn position<P: Fn(Self::Item) -> bool>(&self, predicate: P) -> Option<usize> {
        self.0.iter().position(predicate)
    }

    fn iter_elements(&self) -> Self::Iter {
        self.0.iter()
    }

    fn iter_indices(&self) -> Self::IterIndices {
        self.0.iter().enumerate()
    }

    fn slice_index(&self, count: usize) -> Result<usize, Needed> {
        if self.0.len() >= count {
            Ok(count)
        } else {
            Err(Needed::new(count - self.0.len()))
        }
    }
}

/// Inputs are always suffixes of one token vector, so the distance is the difference in length.
impl Offset for Tokens<'_> {
    fn offset(&self, second: &Self) -> usize {
        self.0.len() - second.0.len()
    }
}

/// A syntax error: its diagnostic, and where recovery starts (usually where it was found). The
/// diagnostic is boxed: errors are rare, and every parser's `Result` carries this type.
#[derive(Debug)]
pub(super) struct SyntaxError<'a> {
    pub diag: Box<Diagnostic>,
    pub resume: Tokens<'a>,
}

impl<'a> ParseError<Tokens<'a>> for SyntaxError<'a> {
    /// Only nom's own checks (such as `many0`'s no-progress guard) build errors this way, and the
    /// grammar never trips them; the message is a fallback, not a designed diagnostic.
    fn from_error_kind(input: Tokens<'a>, _: ErrorKind) -> Self {
        let span = input.0.first().map_or(Span::default(), |t| t.span);
        SyntaxError {
            diag: Box::new(Diagnostic::error(
                codes::EXPECTED,
                "could not parse the spec",
                span,
            )),
            resume: input,
        }
    }

    /// The innermost error is the precise one; nom's context adds nothing to it.
    fn append(_: Tokens<'a>, _: ErrorKind, other: Self) -> Self {
        other
    }
}

pub(super) type PResult<'a, O> = IResult<Tokens<'a>, O, SyntaxError<'a>>;

pub(super) fn is_item_keyword(s: &str) -> bool {
    ITEM_KEYWORDS.contains(&s)
}

pub(super) fn describe(t: &Tok) -> String {
    match t {
        Tok::Ident(s) if is_item_keyword(s) => format!("keyword `{s}`"),
        Tok::Ident(s) => format!("`{s}`"),
        Tok::Num(n) => format!("number `{n}`"),
        Tok::Punct(c) => format!("`{c}`"),
        Tok::Eof => "end of file".to_string(),
    }
}

/// "expected X, found Y" at the next token.
pub(super) fn expected<'a>(at: Tokens<'a>, what: &str) -> SyntaxError<'a> {
    let t = at.peek();
    let diag = Diagnostic::error(
        codes::EXPECTED,
        format!("expected {what}, found {}", describe(&t.tok)),
        t.span,
    )
    .with_label(&format!("expected {what}"));
    SyntaxError {
        diag: Box::new(diag),
        resume: at,
    }
}

/// Like [`expected`], with a help line.
pub(super) fn expected_with_help<'a>(at: Tokens<'a>, what: &str, help: &str) -> SyntaxError<'a> {
    let mut e = expected(at, what);
    e.diag.help = Some(help.to_string());
    e
}

/// Takes the next token when `accept` maps it to a value; otherwise fails, backtrackable, with
/// the error `or_else` builds.
pub(super) fn token_if<'a, O>(
    i: Tokens<'a>,
    accept: impl FnOnce(&'a Token) -> Option<O>,
    or_else: impl FnOnce(Tokens<'a>) -> SyntaxError<'a>,
) -> PResult<'a, O> {
    match accept(i.peek()) {
        Some(o) => Ok((i.take_from(1), o)),
        None => Err(Err::Error(or_else(i))),
    }
}

/// The punctuation `c`, giving its span.
pub(super) fn punct<'a>(c: char) -> impl Fn(Tokens<'a>) -> PResult<'a, Span> {
    move |i| {
        token_if(
            i,
            |t| (t.tok == Tok::Punct(c)).then_some(t.span),
            |i| expected(i, &format!("`{c}`")),
        )
    }
}

/// The word `kw` (an item keyword, `system`, `diag`), giving its span.
pub(super) fn keyword<'a>(kw: &'static str) -> impl Fn(Tokens<'a>) -> PResult<'a, Span> {
    move |i| {
        token_if(
            i,
            |t| matches!(&t.tok, Tok::Ident(s) if s == kw).then_some(t.span),
            |i| expected(i, &format!("`{kw}`")),
        )
    }
}

/// Any identifier, keywords included (only an expression refuses them); `what` names it in the
/// error.
pub(super) fn ident<'a>(what: &'static str) -> impl Fn(Tokens<'a>) -> PResult<'a, Ident> {
    move |i| {
        token_if(
            i,
            |t| match &t.tok {
                Tok::Ident(name) => Some(Ident {
                    name: name.clone(),
                    span: t.span,
                }),
                _ => None,
            },
            |i| expected(i, what),
        )
    }
}

fn closing(open: char) -> char {
    match open {
        '(' => ')',
        '[' => ']',
        _ => '}',
    }
}

/// The partner of `open_char` (opened at `open`); when missing, the error points at both ends.
/// `what` is what else could have come (`"`,` or "` inside lists).
pub(super) fn close<'a>(
    open_char: char,
    open: Span,
    what: &'static str,
) -> impl Fn(Tokens<'a>) -> PResult<'a, Span> {
    let c = closing(open_char);
    move |i| {
        token_if(
            i,
            |t| (t.tok == Tok::Punct(c)).then_some(t.span),
            |i| {
                let t = i.peek();
                let diag = Diagnostic::error(
                    codes::UNCLOSED,
                    format!("expected {what}`{c}`, found {}", describe(&t.tok)),
                    t.span,
                )
                .with_label(&format!("expected {what}`{c}`"))
                .with_secondary(open, &format!("unclosed `{open_char}` opened here"));
                SyntaxError {
                    diag: Box::new(diag),
                    resume: i,
                }
            },
        )
    }
}

/// `elem (',' elem)*`, stopping before whatever follows. The element after a `,` is `cut`: in
/// `a, ;` the error is the missing element at `;`, not a list that ends before the comma.
pub(super) fn list<'a, O>(
    elem: impl Fn(Tokens<'a>) -> PResult<'a, O>,
) -> impl Fn(Tokens<'a>) -> PResult<'a, Vec<O>> {
    move |i| {
        let (i, first) = elem(i)?;
        let (i, rest) = many0(preceded(punct(','), cut(&elem))).parse(i)?;
        let mut out = Vec::with_capacity(rest.len() + 1);
        out.push(first);
        out.extend(rest);
        Ok((i, out))
    }
}

/// What follows an `open_char` at `open` in a delimited list: nothing or a [`list`], then the
/// closer. Gives the elements and the closer's span. An empty list is decided by peeking at the
/// closer, so in `f(;` the error is about the missing argument, not the missing `)`.
pub(super) fn rest_of_list<'a, O>(
    open_char: char,
    open: Span,
    elem: impl Fn(Tokens<'a>) -> PResult<'a, O>,
) -> impl Fn(Tokens<'a>) -> PResult<'a, (Vec<O>, Span)> {
    move |i| {
        let empty = map(peek(punct(closing(open_char))), |_| Vec::new());
        let (i, elems) = alt((empty, list(&elem))).parse(i)?;
        let (i, end) = close(open_char, open, "`,` or ")(i)?;
        Ok((i, (elems, end)))
    }
}
