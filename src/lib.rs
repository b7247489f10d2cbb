//! nhpid
