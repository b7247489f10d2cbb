//! Compile-fail tests of `nhpid::system!`: a bad spec file and a bad inline spec give the same
//! rendered diagnostics as the CLI, as compile errors. Refresh with `TRYBUILD=overwrite`.

#[test]
fn bad_specs_are_compile_errors() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/bad_*.rs");
}
