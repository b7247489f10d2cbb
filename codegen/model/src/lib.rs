//! Geometry: from a checked spec to the closed-loop model of the geometric PID paper.
//!
//! The [`Model`] turns a validated [`nhpid_spec::System`] into every quantity of the paper as a
//! named [`Block`]: a small [`Plan`] of symbolic computations (over the `nhpid-sym` DAG) and, where
//! a closed form would swell, fixed-size numeric solves of the KKT system
//! `[[G, Aᵀ], [A, 0]]`. The same plan is evaluated here through tapes (the reference the generated
//! code is tested against, and the interpreter behind `nhpid simulate`) and turned into Rust by
//! `nhpid-emit`. No Rust syntax lives in this crate.
//!
//! Conventions (see `docs/model.md`, "Conventions"): frame components everywhere, lowered Christoffel symbols by the
//! Koszul formula, `(G∇_v w)_k = Σ_j g_kj ẇ_j + Σ_ij Γ_ijk v_i w_j`.

#![warn(missing_docs)]

mod actuation;
mod blocks;
mod checks;
mod choice;
mod christoffel;
mod cost;
mod elimination;
mod error;
mod eval;
mod factorisation;
mod feasibility;
mod frame;
mod ldl;
mod let_rates;
mod lower;
mod matrix;
mod model;
mod nullspace;
mod plan;
mod plan_builder;
mod programs;
mod recursion;
mod reference;
mod rotation;
mod route;
mod symbols;
mod tangent;
mod tracking;

pub use blocks::Geometry;
pub use cost::CostModel;
pub use error::ModelError;
pub use eval::{
    BlockInputs, BlockKernel, BlockView, EvalError, Evaluator, INPUT_GROUPS, KernelCompiler,
    PIVOT_TOLERANCE, Source, StepView, Workspace, reference_solve,
};
pub use feasibility::{SAMPLES, TOLERANCE, Violation, WINDOW, worst_violation};
pub use frame::Frame;
pub use matrix::Mat;
pub use model::{Blocks, Model, ModelOptions, RouteCost};
pub use plan::{Block, BlockKind, FactorId, InputGroup, MatrixId, Output, Plan, SolveCost, Step};
pub use reference::ReferenceMotion;
pub use route::RouteKind;
pub use symbols::StateSymbols;
pub use tracking::Tracking;
