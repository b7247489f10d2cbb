//! The `nhpid::system!` proc-macro: a shim over [`nhpid_emit::generate_in_proc_macro`] (as sqlx's macros are
//! over sqlx-core). It reads the spec, calls the generator, and parses the generated source into
//! tokens, so the expansion and the `nhpid generate` file are the same code by construction.
//!
//! * `nhpid::system!("specs/unicycle.nhpid")` — a path relative to `CARGO_MANIFEST_DIR`; the
//!   expansion ends with `const _: &str = include_str!("<absolute path>");` so editing the spec
//!   rebuilds the crate.
//! * `nhpid::system! { system Foo { ... } }` — an inline spec. Its text is the token stream's
//!   `to_string()` (the compiler hands macros tokens, not source text), so diagnostics point into
//!   that normalised text, labelled `<inline>`.
//!
//! Spec errors become `compile_error!` with the CLI's rendered diagnostics, on the macro's span.

use proc_macro::TokenStream;
use proc_macro2::{Span, TokenStream as TokenStream2};
use quote::quote;

/// Generates a geometric PID controller from a spec file or an inline spec; see the crate docs.
#[proc_macro]
pub fn system(input: TokenStream) -> TokenStream {
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
    expand(TokenStream2::from(input), std::path::Path::new(&dir)).into()
}

/// The expansion of `system!` for a crate rooted at `manifest_dir`.
fn expand(input: TokenStream2, manifest_dir: &std::path::Path) -> TokenStream2 {
    let span = Span::call_site();
    let (src, label, path) = match syn::parse2::<syn::LitStr>(input.clone()) {
        Ok(lit) => {
            let path = manifest_dir.join(lit.value());
            match std::fs::read_to_string(&path) {
                Ok(src) => (src, lit.value(), Some(path)),
                Err(e) => {
                    let msg = format!(
                        "cannot read spec `{}` (paths are relative to the crate's CARGO_MANIFEST_DIR): {e}",
                        lit.value()
                    );
                    return syn::Error::new(lit.span(), msg).to_compile_error();
                }
            }
        }
        Err(_) => (input.to_string(), "<inline>".to_string(), None),
    };
    let generated = match nhpid_emit::generate_in_proc_macro(&src, &label) {
        Ok(g) => g,
        Err(diags) => {
            let text = nhpid_spec::render(&diags, &label, &src);
            return syn::Error::new(span, text).to_compile_error();
        }
    };
    let code: TokenStream2 = match generated.code.parse() {
        Ok(t) => t,
        Err(e) => {
            let msg = format!("nhpid-emit produced code that does not lex: {e}");
            return syn::Error::new(span, msg).to_compile_error();
        }
    };
    let track = path.map(|p| {
        let p = p.to_string_lossy().into_owned();
        quote!(
            const _: &str = include_str!(#p);
        )
    });
    quote!(#code #track)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data_dir() -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
    }

    #[test]
    fn a_bad_spec_file_is_a_compile_error_with_the_cli_diagnostic() {
        let out = expand(quote!("bad_unknown_name.nhpid"), &data_dir()).to_string();
        assert!(out.contains("compile_error"), "{out}");
        assert!(out.contains("unknown name `thetta`"), "{out}");
        assert!(
            out.contains("bad_unknown_name.nhpid:6:20"),
            "file:line:col: {out}"
        );
        assert!(out.contains("did you mean `theta`?"), "{out}");
    }

    #[test]
    fn a_good_spec_file_expands_to_code_that_tracks_the_file() {
        let out = expand(quote!("../../../../specs/unicycle.nhpid"), &data_dir()).to_string();
        assert!(out.contains("pub struct Unicycle"), "{}", &out[..200]);
        assert!(out.contains("include_str !"), "tracks the spec file");
    }
}
