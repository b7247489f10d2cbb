//! What one diagnostic shows of the source: the lines its labels touch, each cut to a window
//! around its carets when long, with control characters escaped. Rendering then costs the size
//! of the window, not of the line (a 16 KB line with 4,000 errors on it printed the whole line
//! 4,000 times), and bytes from the spec can no longer drive the terminal.
//!
//! The view is a `codespan_reporting` file of its own whose line and column numbers are those of
//! the original source, so the rendered text of an ordinary diagnostic is unchanged.

use codespan_reporting::files::{Error, Files};
use std::ops::Range;

/// A line longer than this many bytes is cut around its carets.
pub const MAX_LINE: usize = 160;
/// Bytes of context kept on each side of the carets in a cut line.
const CONTEXT: usize = 60;
/// At most this many bytes of a cut line are shown, however far apart its carets are.
const MAX_WINDOW: usize = 400;
const ELLIPSIS: &str = "...";

/// The text with control characters (and bidirectional overrides) written as `\u{…}` escapes,
/// tabs and newlines kept.
pub fn escape(text: &str) -> String {
    if !text.chars().any(needs_escape) {
        return text.to_string();
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        push_escaped(&mut out, c);
    }
    out
}

fn needs_escape(c: char) -> bool {
    (c.is_control() && c != '\t' && c != '\n')
        || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

fn push_escaped(out: &mut String, c: char) {
    if needs_escape(c) {
        out.extend(c.escape_unicode());
    } else {
        out.push(c);
    }
}

/// Byte offsets where the source's lines start (the first is 0).
pub fn line_starts(src: &str) -> Vec<usize> {
    std::iter::once(0)
        .chain(src.match_indices('\n').map(|(i, _)| i + 1))
        .collect()
}

/// One shown line: its text in the view and where its characters came from.
struct ViewLine {
    /// Byte range of the line in the view's text (without the newline).
    range: Range<usize>,
    /// Original line start, for columns.
    orig_line_start: usize,
    /// `(original byte, view byte)` at every character boundary of the shown part, ascending.
    map: Vec<(usize, usize)>,
}

/// The lines of one diagnostic, as a file for `codespan_reporting`.
pub struct View<'a> {
    name: &'a str,
    src: &'a str,
    text: String,
    first_line: usize,
    lines: Vec<ViewLine>,
}

impl<'a> View<'a> {
    /// The view of original lines `lines` (indices into `starts`), windows around `spans`
    /// (original byte ranges, on char boundaries).
    pub fn new(
        name: &'a str,
        src: &'a str,
        starts: &[usize],
        lines: Range<usize>,
        spans: &[Range<usize>],
    ) -> View<'a> {
        let mut text = String::new();
        let mut out = Vec::with_capacity(lines.len());
        for l in lines.clone() {
            let start = starts[l];
            let end = starts
                .get(l + 1)
                .map_or(src.len(), |s| s.saturating_sub(1).max(start));
            let end = if src[start..end].ends_with('\r') {
                end - 1
            } else {
                end
            };
            let (ws, hi) = window(src, start, end, spans);
            let view_start = text.len();
            let mut map = Vec::new();
            if ws > start {
                text.push_str(ELLIPSIS);
            }
            let mut we = end;
            for (i, c) in src[ws..end].char_indices() {
                let shown = text.len() - view_start;
                let past = ws + i;
                // cut after the context that follows the last caret, and at the window's width
                if shown >= MAX_WINDOW || past > hi && width(&src[hi..past]) >= CONTEXT {
                    we = past;
                    break;
                }
                map.push((past, text.len()));
                push_escaped(&mut text, c);
            }
            map.push((we, text.len()));
            if we < end {
                text.push_str(ELLIPSIS);
            }
            out.push(ViewLine {
                range: view_start..text.len(),
                orig_line_start: start,
                map,
            });
            text.push('\n');
        }
        View {
            name,
            src,
            text,
            first_line: lines.start,
            lines: out,
        }
    }

    /// The view byte of an original byte on original line `line` (clamped into its window).
    pub fn to_view(&self, line: usize, orig: usize) -> usize {
        let vl = &self.lines[line - self.first_line];
        let k = vl.map.partition_point(|(o, _)| *o < orig);
        match vl.map.get(k) {
            Some((_, v)) => *v,
            None => vl.map.last().map_or(vl.range.start, |(_, v)| *v),
        }
    }

    fn line(&self, index: usize) -> Result<&ViewLine, Error> {
        self.lines.get(index).ok_or(Error::LineTooLarge {
            given: index,
            max: self.lines.len().saturating_sub(1),
        })
    }
}

/// Where the shown part of the line `[start, end)` begins, and the end of its last caret: the
/// whole line when short, else from a little before the first span that touches it (or from
/// its beginning when none does).
fn window(src: &str, start: usize, end: usize, spans: &[Range<usize>]) -> (usize, usize) {
    if end - start <= MAX_LINE && !src[start..end].chars().any(needs_escape) {
        return (start, end);
    }
    let on_line: Vec<&Range<usize>> = spans
        .iter()
        .filter(|s| s.start <= end && s.end >= start)
        .collect();
    let lo = on_line.iter().map(|s| s.start.max(start)).min();
    let hi = on_line.iter().map(|s| s.end.min(end)).max();
    let (lo, hi) = match (lo, hi) {
        (Some(lo), Some(hi)) => (lo, hi.max(lo)),
        _ => (start, start),
    };
    if width(&src[start..hi]) <= MAX_LINE {
        return (start, hi);
    }
    // back from the first caret by CONTEXT columns of shown text
    let mut ws = lo;
    for (i, _) in src[start..lo].char_indices().rev() {
        if width(&src[start + i..lo]) > CONTEXT {
            break;
        }
        ws = start + i;
    }
    (floor_char(src, ws), hi)
}

/// Shown width of a text once escaped (bytes; escapes count their length).
fn width(text: &str) -> usize {
    text.chars()
        .map(|c| {
            if needs_escape(c) {
                c.escape_unicode().count()
            } else {
                c.len_utf8()
            }
        })
        .sum()
}

fn floor_char(src: &str, mut i: usize) -> usize {
    while !src.is_char_boundary(i) {
        i -= 1;
    }
    i
}

impl<'f> Files<'f> for View<'_> {
    type FileId = ();
    type Name = &'f str;
    type Source = &'f str;

    fn name(&'f self, (): ()) -> Result<&'f str, Error> {
        Ok(self.name)
    }

    fn source(&'f self, (): ()) -> Result<&'f str, Error> {
        Ok(&self.text)
    }

    fn line_index(&'f self, (): (), byte_index: usize) -> Result<usize, Error> {
        let k = self
            .lines
            .partition_point(|l| l.range.end < byte_index)
            .min(self.lines.len().saturating_sub(1));
        Ok(k)
    }

    fn line_number(&'f self, (): (), line_index: usize) -> Result<usize, Error> {
        Ok(self.first_line + line_index + 1)
    }

    /// The column in the original line, counted in characters.
    fn column_number(
        &'f self,
        (): (),
        line_index: usize,
        byte_index: usize,
    ) -> Result<usize, Error> {
        let l = self.line(line_index)?;
        let k = l.map.partition_point(|(_, v)| *v < byte_index);
        let orig = l
            .map
            .get(k)
            .or(l.map.last())
            .map_or(l.orig_line_start, |(o, _)| *o);
        Ok(self.src[l.orig_line_start..orig].chars().count() + 1)
    }

    fn line_range(&'f self, (): (), line_index: usize) -> Result<Range<usize>, Error> {
        let l = self.line(line_index)?;
        // codespan's own files include the newline in a line's range
        Ok(l.range.start..l.range.end + 1)
    }
}
