//! Byte ranges into the spec source.

/// A byte range `start..end` in the spec source. Every AST node and every diagnostic carries one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Span {
    /// The first byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    /// The bytes `start..end`.
    pub fn new(start: usize, end: usize) -> Self {
        Span { start, end }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }

    /// The empty span just after this one (where a missing token would go).
    pub fn after(self) -> Span {
        Span::new(self.end, self.end)
    }

    /// The number of bytes.
    pub fn len(self) -> usize {
        self.end - self.start
    }

    /// Whether it covers no byte (a position, e.g. where a token is missing).
    pub fn is_empty(self) -> bool {
        self.start == self.end
    }
}
