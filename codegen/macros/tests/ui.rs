//! Compile-fail tests of `system!`: bad specs give the CLI's rendered diagnostics as compile
//! errors. Refresh the `.stderr` files with `TRYBUILD=overwrite`. (They live in this crate so that
//! trybuild's scratch project builds only the macro's dependencies.)

#[test]
fn bad_specs_are_compile_errors() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
