//! Tokens. Hand-written: a spec is small, and a hand lexer gives exact spans and keeps going
//! after a bad character (reported, then skipped).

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

/// Lexes the whole source. Also returns the `//` comments before the first token (the file's
/// header comment, kept in the AST).
pub fn lex(src: &str) -> (Vec<Token>, Vec<String>, Vec<Diagnostic>) {
    let bytes = src.as_bytes();
    let mut toks = Vec::new();
    let mut header = Vec::new();
    let mut diags = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c == b'/' && bytes.get(i + 1) == Some(&b'/') {
            let end = src[i..].find('\n').map_or(src.len(), |k| i + k);
            if toks.is_empty() {
                let text = &src[i + 2..end];
                header.push(
                    text.strip_prefix(' ')
                        .unwrap_or(text)
                        .trim_end()
                        .to_string(),
                );
            }
            i = end;
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            toks.push(Token {
                tok: Tok::Ident(src[start..i].to_string()),
                span: Span::new(start, i),
            });
        } else if c.is_ascii_digit() {
            let start = i;
            while i < bytes.len() && bytes[i].is_ascii_digit() {
                i += 1;
            }
            let int_end = i;
            let mut frac = (i, i);
            if i < bytes.len()
                && bytes[i] == b'.'
                && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)
            {
                i += 1;
                let f0 = i;
                while i < bytes.len() && bytes[i].is_ascii_digit() {
                    i += 1;
                }
                frac = (f0, i);
            }
            let mut exp: i64 = 0;
            let mut exp_ok = true;
            if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
                let mut k = i + 1;
                let neg = matches!(bytes.get(k), Some(b'-'));
                if matches!(bytes.get(k), Some(b'-' | b'+')) {
                    k += 1;
                }
                if bytes.get(k).is_some_and(u8::is_ascii_digit) {
                    let e0 = k;
                    while k < bytes.len() && bytes[k].is_ascii_digit() {
                        k += 1;
                    }
                    match src[e0..k].parse::<i64>() {
                        Ok(e) if e <= 1000 => exp = if neg { -e } else { e },
                        _ => exp_ok = false,
                    }
                    i = k;
                }
            }
            let span = Span::new(start, i);
            let value = if exp_ok {
                decimal(&src[start..int_end], &src[frac.0..frac.1], exp)
            } else {
                None
            };
            match value {
                Some(n) => toks.push(Token {
                    tok: Tok::Num(n),
                    span,
                }),
                None => {
                    diags.push(
                        Diagnostic::error(
                            codes::BAD_NUMBER,
                            "number literal cannot be represented exactly",
                            span,
                        )
                        .with_label("too many digits or too large an exponent")
                        .with_help(
                            "numbers are exact rationals of 128-bit integers: write fewer digits",
                        ),
                    );
                    toks.push(Token {
                        tok: Tok::Num(Number::ZERO),
                        span,
                    });
                }
            }
        } else if b"{}()[],;:=+-*/^".contains(&c) {
            toks.push(Token {
                tok: Tok::Punct(c as char),
                span: Span::new(i, i + 1),
            });
            i += 1;
        } else {
            let ch = src[i..].chars().next().expect("i is a char boundary");
            let span = Span::new(i, i + ch.len_utf8());
            let mut d = Diagnostic::error(
                codes::UNEXPECTED_CHAR,
                format!("unexpected character `{ch}`"),
                span,
            )
            .with_label("not part of the language");
            if let Some(h) = char_help(ch) {
                d = d.with_help(h);
            }
            diags.push(d);
            i += ch.len_utf8();
        }
    }
    toks.push(Token {
        tok: Tok::Eof,
        span: Span::new(src.len(), src.len()),
    });
    (toks, header, diags)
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
