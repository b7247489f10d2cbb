//! The `nhpid` command as a user runs it, and the repository's own consistency (docs, tiers):
//! integration tests in one binary (one link of the facade), a module per topic.

#[path = "../support/mod.rs"]
mod support;

mod actuate;
mod analysis;
mod continuous_limits;
mod dependency_tiers;
mod docs_consistency;
mod generate;
mod groups;
mod hostile;
mod method_values;
mod sampled_runs;
mod simulate;
mod simulate_run_error;
