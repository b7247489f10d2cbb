//! nhpid runtime (under construction).
pub mod system;
