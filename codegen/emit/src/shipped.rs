//! The files `nhpid generate` keeps committed for the shipped specs.

/// The shipped specs and their committed generated files, relative to the workspace root.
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
        "specs/ntrailer/ntrailer_2.nhpid",
        "examples/generated/ntrailer_2.rs",
    ),
    (
        "specs/ntrailer/ntrailer_3.nhpid",
        "examples/generated/ntrailer_3.rs",
    ),
    (
        "specs/ntrailer/ntrailer_5.nhpid",
        "examples/generated/ntrailer_5.rs",
    ),
    (
        "specs/ntrailer/ntrailer_8.nhpid",
        "examples/generated/ntrailer_8.rs",
    ),
    (
        "specs/ntrailer/ntrailer_12.nhpid",
        "examples/generated/ntrailer_12.rs",
    ),
];
