//! The generated files committed for review: the paper's two examples, two small N-trailers and
//! the unicycle tracking a circle.
//!
//! Only files a reviewer reads are committed (a generator change shows up in them as a diff of a
//! few thousand lines at most); the larger N-trailers are generated from their specs wherever they
//! are needed (`bench_codegen` builds them in process, `nhpid generate` writes any of them).

/// The committed `(spec, generated file)` pairs, relative to the workspace root. They are the one
/// golden of the generated artefact: `tests/codegen/current.rs` checks each is what the generator
/// prints now, byte for byte.
pub const SHIPPED: &[(&str, &str)] = &[
    ("specs/unicycle.nhpid", "examples/generated/unicycle.rs"),
    ("specs/diffdrive.nhpid", "examples/generated/diffdrive.rs"),
    (
        "specs/spherical_robot.nhpid",
        "examples/generated/spherical_robot.rs",
    ),
    (
        "specs/ntrailer/ntrailer_1.nhpid",
        "examples/generated/ntrailer_1.rs",
    ),
    (
        "specs/ntrailer/ntrailer_3.nhpid",
        "examples/generated/ntrailer_3.rs",
    ),
    (
        "specs/tracking/unicycle_circle.nhpid",
        "examples/generated/unicycle_circle.rs",
    ),
];
