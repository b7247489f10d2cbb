//! The generated code (committed files, `system!`, the controller and its C ABI) against the tapes:
//! integration tests in one binary (one link of the facade), a module per topic.

#[path = "../support/mod.rs"]
mod support;

mod controller;
mod controller_c_abi;
mod controller_contract;
mod controller_limits;
mod current;
mod differential;
mod factor_generated;
mod fixed_params;
mod generated_errors;
mod hostile_constants;
mod macros;
mod python_controller_vectors;
mod runtime_agreement;
mod sampled_data;
mod tracking;
mod tracking_law_by_hand;
