//! The analysis (certify, critical set, sweep, tune), tracking and the JIT, on the shipped specs:
//! integration tests in one binary (one link of the facade), a module per topic.

#[path = "../support/mod.rs"]
mod support;

mod certify;
mod critical;
mod factor_examples;
mod factor_groups;
mod jit_agreement;
mod jit_lazy;
mod sweep;
mod tracking;
mod tune;
