//! nhpid spec language (under construction).
pub mod system;
pub mod span {
    /// A byte range in the spec source.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
    pub struct Span {
        pub start: usize,
        pub end: usize,
    }
}
