//! Diagnostics with spans, and their rustc-style plain-text rendering.

use crate::span::Span;
use crate::view::{View, escape, line_starts};
use codespan_reporting::diagnostic as cs;
use codespan_reporting::term::{self, Chars, Config};
use std::fmt::Write as _;

/// How bad a diagnostic is. Errors make [`crate::check`] fail; warnings ride along in
/// [`crate::Checked::warnings`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Severity {
    /// Makes the check fail.
    Error,
    /// Reported; the spec is still accepted.
    Warning,
}

/// One message about the spec text: a code from [`crate::codes`], a primary span with a label,
/// optional secondary spans, notes and a help line. Built with the `with_*` methods:
///
/// ```
/// use nhpid_spec::{Diagnostic, Span, codes};
/// let d = Diagnostic::error(codes::UNKNOWN_NAME, "unknown name `thetta`", Span::new(3, 9))
///     .with_label("not defined")
///     .with_help("did you mean `theta`?");
/// assert_eq!(d.code, "E0003");
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// The stable code (`E0003`), listed in `docs/spec-language.md`.
    pub code: &'static str,
    /// The headline, after `error[CODE]:`.
    pub message: String,
    /// The span the carets underline.
    pub primary: Span,
    /// The text under the carets (may be empty).
    pub label: String,
    /// Further spans with their labels, underlined with `-`.
    pub secondary: Vec<(Span, String)>,
    /// `= note:` lines: facts that explain the message.
    pub notes: Vec<String>,
    /// The `= help:` line: what to do about it.
    pub help: Option<String>,
}

impl Diagnostic {
    /// A diagnostic without label, secondary spans, notes or help.
    pub fn new(
        severity: Severity,
        code: &'static str,
        message: impl Into<String>,
        span: Span,
    ) -> Self {
        Diagnostic {
            severity,
            code,
            message: message.into(),
            primary: span,
            label: String::new(),
            secondary: Vec::new(),
            notes: Vec::new(),
            help: None,
        }
    }

    /// An error at `span`.
    pub fn error(code: &'static str, message: impl Into<String>, span: Span) -> Self {
        Self::new(Severity::Error, code, message, span)
    }

    /// A warning at `span`.
    pub fn warning(code: &'static str, message: impl Into<String>, span: Span) -> Self {
        Self::new(Severity::Warning, code, message, span)
    }

    /// The text under the primary carets.
    pub fn with_label(mut self, label: &str) -> Self {
        self.label = label.to_string();
        self
    }

    /// Another span to underline (with `-`), e.g. the first definition of a duplicate.
    pub fn with_secondary(mut self, span: Span, label: &str) -> Self {
        self.secondary.push((span, label.to_string()));
        self
    }

    /// A fact that explains the message; rendered as `= note: ...`.
    pub fn with_note(mut self, note: &str) -> Self {
        self.notes.push(note.to_string());
        self
    }

    /// What to do about it; rendered as `= help: ...`.
    pub fn with_help(mut self, help: &str) -> Self {
        self.help = Some(help.to_string());
        self
    }

    /// Whether this makes the check fail.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// At most this many diagnostics are rendered; the rest are counted in a last line.
pub const MAX_RENDERED: usize = 50;

/// Renders diagnostics rustc-style as plain text (ASCII, no colour), one after another, each
/// followed by a blank line. Deterministic: the same input gives the same bytes.
///
/// Hostile input stays cheap and harmless: at most [`MAX_RENDERED`] diagnostics are shown and
/// the rest counted ("and N more"), a long line is cut to a window around the carets, and control
/// characters from the spec are escaped (`\u{1b}`), in the source lines and the messages alike.
///
/// ```
/// use nhpid_spec::{Diagnostic, Span, render};
/// let src = "system S {\n    morse thetta;\n}\n";
/// let d = Diagnostic::error("E0003", "unknown name `thetta`", Span::new(21, 27)).with_label("not defined");
/// let text = render(&[d], "s.nhpid", src);
/// assert!(text.starts_with("error[E0003]: unknown name `thetta`\n  --> s.nhpid:2:11\n"));
/// ```
pub fn render(diags: &[Diagnostic], file_name: &str, src: &str) -> String {
    let config = Config {
        chars: Chars::ascii(),
        ..Config::default()
    };
    let starts = line_starts(src);
    let line_of = |b: usize| starts.partition_point(|s| *s <= b).saturating_sub(1);
    let mut out = String::new();
    for d in diags.iter().take(MAX_RENDERED) {
        let clamp = |s: Span| {
            let mut end = s.end.min(src.len());
            while !src.is_char_boundary(end) {
                end -= 1;
            }
            let mut start = s.start.min(end);
            while !src.is_char_boundary(start) {
                start -= 1;
            }
            start..end
        };
        let spans: Vec<_> = std::iter::once(clamp(d.primary))
            .chain(d.secondary.iter().map(|(s, _)| clamp(*s)))
            .collect();
        let first = spans.iter().map(|s| line_of(s.start)).min().unwrap_or(0);
        let last = spans.iter().map(|s| line_of(s.end)).max().unwrap_or(0);
        let view = View::new(file_name, src, &starts, first..last + 1, &spans);
        let to_view = |s: &std::ops::Range<usize>| {
            view.to_view(line_of(s.start), s.start)..view.to_view(line_of(s.end), s.end)
        };
        let mut labels =
            vec![cs::Label::primary((), to_view(&spans[0])).with_message(escape(&d.label))];
        for ((_, label), span) in d.secondary.iter().zip(&spans[1..]) {
            labels.push(cs::Label::secondary((), to_view(span)).with_message(escape(label)));
        }
        let mut notes: Vec<String> = d
            .notes
            .iter()
            .map(|n| format!("note: {}", escape(n)))
            .collect();
        if let Some(h) = &d.help {
            notes.push(format!("help: {}", escape(h)));
        }
        let severity = match d.severity {
            Severity::Error => cs::Severity::Error,
            Severity::Warning => cs::Severity::Warning,
        };
        let diag = cs::Diagnostic::new(severity)
            .with_code(d.code)
            .with_message(escape(&d.message))
            .with_labels(labels)
            .with_notes(notes);
        match term::emit_into_string(&config, &view, &diag) {
            Ok(s) => out.push_str(&s),
            Err(e) => out.push_str(&format!(
                "{}[{}]: {} (could not render: {e})\n",
                sev_word(d.severity),
                d.code,
                escape(&d.message)
            )),
        }
    }
    if diags.len() > MAX_RENDERED {
        let rest = &diags[MAX_RENDERED..];
        let errors = rest.iter().filter(|d| d.is_error()).count();
        let _ = writeln!(
            out,
            "... and {} more ({errors} errors, {} warnings) not shown\n",
            rest.len(),
            rest.len() - errors
        );
    }
    out
}

fn sev_word(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
    }
}
