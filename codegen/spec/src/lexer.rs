//! Tokens, lexed with nom over a `nom_locate::LocatedSpan` so every token knows its byte range.
//! Lexing never fails: the last alternative takes any character, so a bad one is reported and
//! skipped and the parser still sees everything after it.

use nom::branch::alt;
use nom::bytes::complete::{tag, take_till, take_while, take_while1};
use nom::character::complete::{anychar, char, digit1, one_of, satisfy};
use nom::combinator::{all_consuming, consumed, map, opt, recognize};
use nom::multi::fold_many0;
use nom::sequence::{pair, preceded};
use nom::{IResult, Parser};
use nom_locate::LocatedSpan;

use crate::codes;
use crate::diagnostic::Diagnostic;
use crate::span::Span;
use crate::system::Number;

#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    Ident(String),
    /// A number literal, already exact.
    Num(Number),
    /// One of `{ } ( ) [ ] , ; : = + - * / ^`.
    Punct(char),
    Eof,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    pub tok: Tok,
    pub span: Span,
}

/// The source with its byte offset, as nom sees it.
type In<'a> = LocatedSpan<&'a str>;

/// nom's own error type suffices: no lexeme parser's failure ever leaves the lexer (see
/// [`lexeme`]).
type LexResult<'a, O> = IResult<In<'a>, O>;

/// One step of the lexer. Everything the source can hold is one of these.
enum Lexeme<'a> {
    Space,
    /// A `//` comment; the text after the `//`.
    Comment(&'a str),
    Token(Token),
    /// A number literal that is not exact in 128 bits; still a token, so parsing goes on.
    BadNumber(Span),
    BadChar(char, Span),
}

/// Lexes the whole source. Also returns the `//` comments before the first token (the file's
/// header comment, kept in the AST).
pub fn lex(src: &str) -> (Vec<Token>, Vec<String>, Vec<Diagnostic>) {
    let (_, mut lexed) = all_consuming(fold_many0(lexeme, Lexed::default, Lexed::push))
        .parse(In::new(src))
        .expect("every character starts a lexeme, so lexing cannot fail");
    lexed.toks.push(Token {
        tok: Tok::Eof,
        span: Span::new(src.len(), src.len()),
    });
    (lexed.toks, lexed.header, lexed.diags)
}

/// What the lexer has gathered so far.
#[derive(Default)]
struct Lexed {
    toks: Vec<Token>,
    header: Vec<String>,
    diags: Vec<Diagnostic>,
    /// The character of the last bad-character diagnostic, to merge a run of it.
    bad_run: Option<char>,
}

impl Lexed {
    fn push(mut self, lexeme: Lexeme) -> Self {
        match lexeme {
            Lexeme::Space => {}
            // only comments before the first token form the header
            Lexeme::Comment(text) if self.toks.is_empty() => self.header.push(
                text.strip_prefix(' ')
                    .unwrap_or(text)
                    .trim_end()
                    .to_string(),
            ),
            Lexeme::Comment(_) => {}
            Lexeme::Token(t) => self.toks.push(t),
            Lexeme::BadNumber(span) => {
                self.diags.push(bad_number(span));
                self.toks.push(Token {
                    tok: Tok::Num(Number::ZERO),
                    span,
                });
            }
            Lexeme::BadChar(ch, span) => match self.diags.last_mut() {
                // a run of one bad character is one diagnostic: a megabyte of NUL bytes must
                // not become a million of them
                Some(last)
                    if last.code == codes::UNEXPECTED_CHAR
                        && last.primary.end == span.start
                        && self.bad_run == Some(ch) =>
                {
                    last.primary.end = span.end;
                    let n = (last.primary.end - last.primary.start) / ch.len_utf8();
                    last.message = format!("{n} unexpected characters `{ch}`");
                }
                _ => {
                    self.diags.push(bad_char(ch, span));
                    self.bad_run = Some(ch);
                }
            },
        }
        self
    }
}

/// The order matters: `//` before the `/` operator, and any other character last.
fn lexeme(i: In) -> LexResult<Lexeme> {
    alt((
        map(take_while1(|c: char| c.is_ascii_whitespace()), |_| {
            Lexeme::Space
        }),
        map(preceded(tag("//"), take_till(|c| c == '\n')), |t: In| {
            Lexeme::Comment(t.fragment())
        }),
        ident,
        number,
        map(recognize(one_of("{}()[],;:=+-*/^")), |p: In| {
            Lexeme::Token(Token {
                tok: Tok::Punct(p.fragment().chars().next().expect("one char")),
                span: span_of(&p),
            })
        }),
        map(consumed(anychar), |(s, ch)| {
            Lexeme::BadChar(ch, span_of(&s))
        }),
    ))
    .parse(i)
}

fn span_of(s: &In) -> Span {
    Span::new(
        s.location_offset(),
        s.location_offset() + s.fragment().len(),
    )
}

fn ident(i: In) -> LexResult<Lexeme> {
    let word = recognize(pair(
        satisfy(|c| c.is_ascii_alphabetic() || c == '_'),
        take_while(|c: char| c.is_ascii_alphanumeric() || c == '_'),
    ));
    map(word, |w: In| {
        Lexeme::Token(Token {
            tok: Tok::Ident(w.fragment().to_string()),
            span: span_of(&w),
        })
    })
    .parse(i)
}

/// `digits [. digits] [(e|E) [+|-] digits]`. A `.` or `e` not followed by digits is not part of
/// the number (`opt` backtracks), so `1.` lexes as `1` and a bad `.`.
fn number(i: In) -> LexResult<Lexeme> {
    let parts = (
        digit1,
        opt(preceded(char('.'), digit1)),
        opt(preceded(one_of("eE"), pair(opt(one_of("+-")), digit1))),
    );
    map(consumed(parts), |(text, (int, frac, exp)): (In, _)| {
        let span = span_of(&text);
        let exp = match exp {
            None => Some(0),
            Some((sign, digits)) => exponent(sign, digits.fragment()),
        };
        let frac = frac.map_or("", |f: In| *f.fragment());
        match exp.and_then(|e| decimal(int.fragment(), frac, e)) {
            Some(n) => Lexeme::Token(Token {
                tok: Tok::Num(n),
                span,
            }),
            None => Lexeme::BadNumber(span),
        }
    })
    .parse(i)
}

/// The exponent's value; `None` beyond ±1000 (no i128 gets there, and it bounds the work).
fn exponent(sign: Option<char>, digits: &str) -> Option<i64> {
    let e = digits.parse::<i64>().ok().filter(|e| *e <= 1000)?;
    Some(if sign == Some('-') { -e } else { e })
}

fn bad_number(span: Span) -> Diagnostic {
    Diagnostic::error(
        codes::BAD_NUMBER,
        "number literal cannot be represented exactly",
        span,
    )
    .with_label("too many digits or too large an exponent")
    .with_help("numbers are exact rationals of 128-bit integers: write fewer digits")
}

fn bad_char(ch: char, span: Span) -> Diagnostic {
    let d = Diagnostic::error(
        codes::UNEXPECTED_CHAR,
        format!("unexpected character `{ch}`"),
        span,
    )
    .with_label("not part of the language");
    match char_help(ch) {
        Some(h) => d.with_help(h),
        None => d,
    }
}

fn char_help(ch: char) -> Option<&'static str> {
    Some(match ch {
        '.' => "a number needs digits on both sides of the point, e.g. `0.5`",
        '#' => "comments start with `//`",
        '·' | '×' => "write multiplication as `*`",
        '−' => "write minus as the ASCII `-`",
        '²' => "write powers as `x^2`",
        '"' | '\'' => "the language has no strings",
        _ => return None,
    })
}

/// `int.frac × 10^exp` as an exact reduced rational, or `None` when it does not fit in i128.
pub fn decimal(int: &str, frac: &str, exp: i64) -> Option<Number> {
    let frac = frac.trim_end_matches('0');
    let mut digits = format!("{int}{frac}");
    let mut exp = exp - frac.len() as i64;
    // trailing zeros of an integer mantissa go into the exponent, so `100e-2` stays small
    while exp < 0 && digits.len() > 1 && digits.ends_with('0') {
        digits.pop();
        exp += 1;
    }
    let digits = digits.trim_start_matches('0');
    let mant: i128 = if digits.is_empty() {
        0
    } else {
        digits.parse().ok()?
    };
    if mant == 0 {
        return Some(Number::ZERO);
    }
    let pow = 10i128.checked_pow(u32::try_from(exp.unsigned_abs()).ok()?)?;
    if exp >= 0 {
        Some(Number::new(mant.checked_mul(pow)?, 1))
    } else {
        Some(Number::new(mant, pow))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(src: &str) -> Vec<Tok> {
        lex(src).0.into_iter().map(|t| t.tok).collect()
    }

    #[test]
    fn spans_are_byte_offsets() {
        let (toks, header, diags) = lex("// hi  \n x1 ·2.50e1;");
        assert_eq!(header, ["hi"]);
        let spans: Vec<_> = toks.iter().map(|t| (t.span.start, t.span.end)).collect();
        // `·` is two bytes: reported, skipped, and the offsets after it stay right
        assert_eq!(spans, [(9, 11), (14, 20), (20, 21), (21, 21)]);
        assert_eq!(diags.len(), 1);
        assert_eq!(diags[0].primary, Span::new(12, 14));
    }

    #[test]
    fn point_and_exponent_need_digits() {
        let one = Tok::Num(Number::new(1, 1));
        assert_eq!(kinds("1e"), [one.clone(), Tok::Ident("e".into()), Tok::Eof]);
        assert_eq!(
            kinds("1e+"),
            [
                one.clone(),
                Tok::Ident("e".into()),
                Tok::Punct('+'),
                Tok::Eof
            ]
        );
        assert_eq!(kinds("1."), [one, Tok::Eof]);
        // the exponent bound holds even for zero, whose value would not need it
        assert_eq!(kinds("0e-1000")[0], Tok::Num(Number::ZERO));
        assert_eq!(lex("0e-1001").2.len(), 1);
    }
}
