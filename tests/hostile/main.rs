//! Property tests with hostile inputs (mutated specs, extreme rates and limits): no panic, no hang, a
//! clear error; integration tests in one binary (one link of the facade), a module per topic.

#[path = "../support/mod.rs"]
mod support;

mod props;
mod runs_props;
