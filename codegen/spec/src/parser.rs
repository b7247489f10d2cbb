//! Recursive-descent parser with error recovery: an item that fails to parse is reported and
//! skipped up to its `;` (or the next item keyword, or the closing `}`), so one run reports every
//! independent syntax error.

use crate::ast::*;
use crate::codes;
use crate::diagnostic::Diagnostic;
use crate::lexer::{Tok, Token, lex};
use crate::span::Span;
use crate::suggest::closest;
use crate::system::Number;
use crate::vocab::ITEM_KEYWORDS;

/// Parses one spec file. On failure returns every syntax error found (lexical errors included).
///
/// ```
/// let file = nhpid_spec::parse("system S { space x: R; morse x^2; }").unwrap();
/// assert_eq!(file.name.name, "S");
/// assert_eq!(file.items.len(), 2);
/// ```
pub fn parse(src: &str) -> Result<SpecFile, Vec<Diagnostic>> {
    let (toks, comments, lex_diags) = lex(src);
    let mut p = Parser {
        toks,
        pos: 0,
        diags: lex_diags,
    };
    let file = p.file(comments);
    match file {
        Ok(f) if p.diags.is_empty() => Ok(f),
        _ if p.diags.is_empty() => {
            // every failure path records a diagnostic; this is a safety net, not a panic
            Err(vec![Diagnostic::error(
                codes::EXPECTED,
                "could not parse the spec",
                Span::new(0, 0),
            )])
        }
        _ => Err(p.diags),
    }
}

/// The error has already been recorded in `Parser::diags`.
struct Reported;
type PResult<T> = Result<T, Reported>;

struct Parser {
    toks: Vec<Token>,
    pos: usize,
    diags: Vec<Diagnostic>,
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Ident(s) if ITEM_KEYWORDS.contains(&s.as_str()) => format!("keyword `{s}`"),
        Tok::Ident(s) => format!("`{s}`"),
        Tok::Num(n) => format!("number `{n}`"),
        Tok::Punct(c) => format!("`{c}`"),
        Tok::Eof => "end of file".to_string(),
    }
}

fn closing(open: char) -> char {
    match open {
        '(' => ')',
        '[' => ']',
        _ => '}',
    }
}

impl Parser {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].tok
    }

    fn peek_at(&self, k: usize) -> &Tok {
        &self.toks[(self.pos + k).min(self.toks.len() - 1)].tok
    }

    fn span(&self) -> Span {
        self.toks[self.pos].span
    }

    fn prev_span(&self) -> Span {
        if self.pos == 0 {
            Span::default()
        } else {
            self.toks[self.pos - 1].span
        }
    }

    fn bump(&mut self) -> Token {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }

    fn at(&self, c: char) -> bool {
        *self.peek() == Tok::Punct(c)
    }

    fn eat(&mut self, c: char) -> Option<Span> {
        if self.at(c) {
            Some(self.bump().span)
        } else {
            None
        }
    }

    fn at_item_keyword(&self) -> bool {
        matches!(self.peek(), Tok::Ident(s) if ITEM_KEYWORDS.contains(&s.as_str()))
    }

    /// Records "expected X, found Y" at the current token.
    fn expected(&mut self, what: &str) -> Reported {
        let found = describe(self.peek());
        let d = Diagnostic::error(
            codes::EXPECTED,
            format!("expected {what}, found {found}"),
            self.span(),
        )
        .with_label(&format!("expected {what}"));
        self.diags.push(d);
        Reported
    }

    fn expect(&mut self, c: char) -> PResult<Span> {
        match self.eat(c) {
            Some(s) => Ok(s),
            None => Err(self.expected(&format!("`{c}`"))),
        }
    }

    /// Expects the closing partner of the delimiter opened at `open`.
    fn expect_close(&mut self, open_char: char, open: Span, what: &str) -> PResult<Span> {
        let close = closing(open_char);
        if let Some(s) = self.eat(close) {
            return Ok(s);
        }
        let found = describe(self.peek());
        let d = Diagnostic::error(
            codes::UNCLOSED,
            format!("expected {what}`{close}`, found {found}"),
            self.span(),
        )
        .with_label(&format!("expected {what}`{close}`"))
        .with_secondary(open, &format!("unclosed `{open_char}` opened here"));
        self.diags.push(d);
        Err(Reported)
    }

    fn ident(&mut self, what: &str) -> PResult<Ident> {
        match self.peek().clone() {
            Tok::Ident(name) => Ok(Ident {
                name,
                span: self.bump().span,
            }),
            _ => Err(self.expected(what)),
        }
    }

    fn file(&mut self, comments: Vec<String>) -> PResult<SpecFile> {
        let start = self.span();
        match self.peek() {
            Tok::Ident(s) if s == "system" => {
                self.bump();
            }
            _ => {
                let r = self.expected("`system NAME { ... }`");
                let d = self.diags.last_mut().expect("just pushed");
                d.help = Some("a spec file holds one `system NAME { ... }`".to_string());
                return Err(r);
            }
        }
        let name = self.ident("a system name")?;
        let open = self.expect('{')?;
        let mut items = Vec::new();
        loop {
            match self.peek() {
                Tok::Punct('}') => break,
                Tok::Eof => {
                    let d = Diagnostic::error(
                        codes::UNCLOSED,
                        "expected `}`, found end of file",
                        self.prev_span().after(),
                    )
                    .with_label("expected `}` to close the system")
                    .with_secondary(open, "unclosed `{` opened here");
                    self.diags.push(d);
                    return Err(Reported);
                }
                _ => match self.item() {
                    Ok(it) => items.push(it),
                    Err(Reported) => self.recover(),
                },
            }
        }
        let close = self.bump().span;
        if *self.peek() != Tok::Eof {
            let last = self.toks.len().saturating_sub(2);
            let rest = Span::new(self.span().start, self.toks[last].span.end);
            let d = Diagnostic::error(codes::TRAILING, "unexpected text after the system", rest)
                .with_label("after the closing `}`")
                .with_secondary(close, "the system ends here")
                .with_help("a spec file holds exactly one system");
            self.diags.push(d);
        }
        Ok(SpecFile {
            comments,
            name,
            items,
            span: start.to(close),
        })
    }

    /// Skips to just after the next `;`, or to the next item keyword or closing `}` at depth 0.
    fn recover(&mut self) {
        let mut depth = 0usize;
        loop {
            match self.peek() {
                Tok::Eof => return,
                Tok::Punct(';') if depth == 0 => {
                    self.bump();
                    return;
                }
                Tok::Punct('}') if depth == 0 => return,
                // do not swallow the next item when the `;` is missing
                Tok::Ident(_) if depth == 0 && self.at_item_keyword() => return,
                Tok::Punct('(' | '[' | '{') => depth += 1,
                Tok::Punct(')' | ']' | '}') => depth = depth.saturating_sub(1),
                _ => {}
            }
            self.bump();
        }
    }

    fn item(&mut self) -> PResult<Item> {
        let kw = match self.peek().clone() {
            Tok::Ident(s) => s,
            _ => {
                let r = self.expected("an item keyword");
                self.bump();
                return Err(r);
            }
        };
        let kw_span = self.span();
        let kind = match kw.as_str() {
            "space" => {
                self.bump();
                ItemKind::Space(self.list(Self::factor)?)
            }
            "param" => {
                self.bump();
                ItemKind::Param(self.list(Self::num_assign)?)
            }
            "gains" => {
                self.bump();
                ItemKind::Gains(self.list(Self::num_assign)?)
            }
            "disturbance" => {
                self.bump();
                ItemKind::Disturbance(self.list(Self::num_assign)?)
            }
            "initial" => {
                self.bump();
                ItemKind::Initial(self.list(Self::assign)?)
            }
            "let" => {
                self.bump();
                let name = self.ident("a name")?;
                self.expect('=')?;
                ItemKind::Let(name, self.expr()?)
            }
            "option" => {
                self.bump();
                let name = self.ident("an option name")?;
                self.expect('=')?;
                ItemKind::Option(name, self.ident("an option value")?)
            }
            "metric" => {
                self.bump();
                ItemKind::Metric(self.metric()?)
            }
            "kinetic" | "constraint" | "morse" | "potential" => {
                self.bump();
                let e = self.expr()?;
                match kw.as_str() {
                    "kinetic" => ItemKind::Kinetic(e),
                    "constraint" => ItemKind::Constraint(e),
                    "morse" => ItemKind::Morse(e),
                    _ => ItemKind::Potential(e),
                }
            }
            other => {
                let mut d = Diagnostic::error(
                    codes::UNKNOWN_ITEM,
                    format!("unknown item `{other}`"),
                    kw_span,
                )
                .with_label("not an item keyword");
                d = match closest(other, ITEM_KEYWORDS.iter().copied()) {
                    Some(k) => d.with_help(&format!("did you mean `{k}`?")),
                    None => d.with_note(&format!("items are: {}", ITEM_KEYWORDS.join(", "))),
                };
                self.diags.push(d);
                self.bump();
                return Err(Reported);
            }
        };
        self.end_item(&kw)?;
        Ok(Item {
            kind,
            keyword: kw_span,
            span: kw_span.to(self.prev_span()),
        })
    }

    /// The `;` closing an item. A missing `;` right before the next item (or `}`) is reported
    /// without losing either item.
    fn end_item(&mut self, kw: &str) -> PResult<()> {
        if self.eat(';').is_some() {
            return Ok(());
        }
        let found = describe(self.peek());
        let at = self.prev_span().after();
        let mut d = Diagnostic::error(codes::EXPECTED, format!("expected `;`, found {found}"), at)
            .with_label("expected `;` here")
            .with_secondary(self.span(), "unexpected token");
        if self.at('=') && matches!(kw, "constraint" | "morse" | "potential" | "kinetic") {
            d = d.with_help(&format!(
                "`{kw}` takes an expression only; `= 0` is implied for constraints"
            ));
        }
        self.diags.push(d);
        if self.at_item_keyword() || self.at('}') {
            Ok(())
        } else {
            Err(Reported)
        }
    }

    /// `elem (',' elem)*`, stopping before the `;`.
    fn list<T>(&mut self, mut elem: impl FnMut(&mut Self) -> PResult<T>) -> PResult<Vec<T>> {
        let mut out = vec![elem(self)?];
        while self.eat(',').is_some() {
            out.push(elem(self)?);
        }
        Ok(out)
    }

    fn factor(&mut self) -> PResult<FactorDecl> {
        let name = self.ident("a coordinate name")?;
        self.expect(':')?;
        let kind = self.ident("a factor kind (`R`, `S1`, `SO3(a, b, c)`)")?;
        let mut end = kind.span;
        let args = match self.eat('(') {
            Some(open) => {
                let mut v = Vec::new();
                if !self.at(')') {
                    v = self.list(|p| p.ident("a velocity name"))?;
                }
                end = self.expect_close('(', open, "`,` or ")?;
                Some(v)
            }
            None => None,
        };
        Ok(FactorDecl {
            span: name.span.to(end),
            name,
            kind,
            args,
        })
    }

    fn signed_number(&mut self) -> PResult<(Number, Span)> {
        let minus = self.eat('-');
        match self.peek().clone() {
            Tok::Num(n) => {
                let s = self.bump().span;
                let value = if minus.is_some() {
                    n.checked_neg().unwrap_or(n)
                } else {
                    n
                };
                Ok((value, minus.unwrap_or(s).to(s)))
            }
            _ => {
                let r = self.expected("a number");
                self.diags.last_mut().expect("just pushed").help =
                    Some("parameters, gains and disturbances take plain numbers; use `let` for expressions".into());
                Err(r)
            }
        }
    }

    fn num_assign(&mut self) -> PResult<NumAssign> {
        let name = self.ident("a name")?;
        self.expect('=')?;
        let (value, value_span) = self.signed_number()?;
        Ok(NumAssign {
            span: name.span.to(value_span),
            name,
            value,
            value_span,
        })
    }

    fn assign(&mut self) -> PResult<Assign> {
        let name = self.ident("a name")?;
        self.expect('=')?;
        let value = self.expr()?;
        Ok(Assign {
            span: name.span.to(value.span),
            name,
            value,
        })
    }

    fn metric(&mut self) -> PResult<MetricExpr> {
        if matches!(self.peek(), Tok::Ident(s) if s == "diag")
            && *self.peek_at(1) == Tok::Punct('(')
        {
            let start = self.bump().span;
            let open = self.bump().span;
            let entries = if self.at(')') {
                Vec::new()
            } else {
                self.list(Self::expr)?
            };
            let close = self.expect_close('(', open, "`,` or ")?;
            return Ok(MetricExpr::Diag(entries, start.to(close)));
        }
        if let Some(open) = self.eat('[') {
            let mut rows = Vec::new();
            loop {
                let row_open = self.expect('[')?;
                let row = if self.at(']') {
                    Vec::new()
                } else {
                    self.list(Self::expr)?
                };
                let row_close = self.expect_close('[', row_open, "`,` or ")?;
                rows.push((row, row_open.to(row_close)));
                if self.eat(',').is_none() {
                    break;
                }
            }
            let close = self.expect_close('[', open, "`,` or ")?;
            return Ok(MetricExpr::Matrix(rows, open.to(close)));
        }
        let r = self.expected("`diag(...)` or a matrix `[[...], ...]`");
        self.diags.last_mut().expect("just pushed").help =
            Some("to give the kinetic energy instead, write `kinetic EXPR;`".into());
        Err(r)
    }

    // ---- expressions: sum > product > unary minus > power (right-assoc) > atom ----

    pub(crate) fn expr(&mut self) -> PResult<Expr> {
        let mut lhs = self.term()?;
        loop {
            let op = match self.peek() {
                Tok::Punct('+') => BinOp::Add,
                Tok::Punct('-') => BinOp::Sub,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.term()?;
            let span = lhs.span.to(rhs.span);
            lhs = Expr::new(ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)), span);
        }
    }

    fn term(&mut self) -> PResult<Expr> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.peek() {
                Tok::Punct('*') => BinOp::Mul,
                Tok::Punct('/') => BinOp::Div,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.unary()?;
            let span = lhs.span.to(rhs.span);
            lhs = Expr::new(ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)), span);
        }
    }

    fn unary(&mut self) -> PResult<Expr> {
        if let Some(minus) = self.eat('-') {
            let e = self.unary()?;
            let span = minus.to(e.span);
            return Ok(Expr::new(ExprKind::Neg(Box::new(e)), span));
        }
        self.power()
    }

    fn power(&mut self) -> PResult<Expr> {
        let base = self.atom()?;
        if self.eat('^').is_some() {
            let exp = self.unary()?;
            let span = base.span.to(exp.span);
            return Ok(Expr::new(
                ExprKind::Binary(BinOp::Pow, Box::new(base), Box::new(exp)),
                span,
            ));
        }
        Ok(base)
    }

    fn atom(&mut self) -> PResult<Expr> {
        match self.peek().clone() {
            Tok::Num(n) => Ok(Expr::new(ExprKind::Num(n), self.bump().span)),
            Tok::Punct('(') => {
                let open = self.bump().span;
                let inner = self.expr()?;
                let close = self.expect_close('(', open, "")?;
                // the parentheses belong to the span, so carets cover them
                Ok(Expr {
                    span: open.to(close),
                    ..inner
                })
            }
            Tok::Ident(name) if !ITEM_KEYWORDS.contains(&name.as_str()) => {
                let id = Ident {
                    name,
                    span: self.bump().span,
                };
                if let Some(open) = self.eat('(') {
                    let args = if self.at(')') {
                        Vec::new()
                    } else {
                        self.list(Self::expr)?
                    };
                    let close = self.expect_close('(', open, "`,` or ")?;
                    let span = id.span.to(close);
                    return Ok(Expr::new(ExprKind::Call(id, args), span));
                }
                if let Some(open) = self.eat('[') {
                    let i = self.index()?;
                    self.expect(',')?;
                    let j = self.index()?;
                    let close = self.expect_close('[', open, "")?;
                    let span = id.span.to(close);
                    return Ok(Expr::new(ExprKind::Index { base: id, i, j }, span));
                }
                let span = id.span;
                Ok(Expr::new(ExprKind::Name(id), span))
            }
            _ => Err(self.expected("an expression")),
        }
    }

    fn index(&mut self) -> PResult<(u32, Span)> {
        if let Tok::Num(n) = self.peek().clone()
            && n.den == 1
            && let Ok(i) = u32::try_from(n.num)
        {
            return Ok((i, self.bump().span));
        }
        let r = self.expected("a matrix index (a whole number such as `0`)");
        Err(r)
    }
}
