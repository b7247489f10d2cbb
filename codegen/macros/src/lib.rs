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

#![warn(missing_docs)]

use proc_macro::TokenStream;
use proc_macro2::{Span, TokenStream as TokenStream2};
use quote::quote;

/// Generates a geometric PID controller from a spec file or an inline spec; see the crate docs.
#[proc_macro]
pub fn system(input: TokenStream) -> TokenStream {
    expand(TokenStream2::from(input), &manifest_dir()).into()
}

/// Generates the standalone controller of a spec file: `controller!("path.nhpid")` or
/// `controller!("path.nhpid", float = f32)`. The expansion is what `nhpid generate --controller`
/// writes: a `no_std` module whose one dependency is `nalgebra` without default features and with
/// its `libm` feature, which the calling crate must list.
#[proc_macro]
pub fn controller(input: TokenStream) -> TokenStream {
    expand_controller(TokenStream2::from(input), &manifest_dir()).into()
}

fn manifest_dir() -> std::path::PathBuf {
    std::env::var("CARGO_MANIFEST_DIR")
        .unwrap_or_else(|_| ".".into())
        .into()
}

/// `"path"` or `"path", float = f32`.
struct ControllerArgs {
    path: syn::LitStr,
    float: nhpid_emit::Float,
}

impl syn::parse::Parse for ControllerArgs {
    fn parse(input: syn::parse::ParseStream) -> syn::Result<Self> {
        let path: syn::LitStr = input.parse()?;
        let mut float = nhpid_emit::Float::F64;
        if input.parse::<Option<syn::Token![,]>>()?.is_some() && !input.is_empty() {
            let key: syn::Ident = input.parse()?;
            if key != "float" {
                return Err(syn::Error::new(
                    key.span(),
                    "expected `float = f32` or `float = f64`",
                ));
            }
            input.parse::<syn::Token![=]>()?;
            let ty: syn::Ident = input.parse()?;
            float = ty
                .to_string()
                .parse()
                .map_err(|e: String| syn::Error::new(ty.span(), e))?;
            input.parse::<Option<syn::Token![,]>>()?;
        }
        Ok(ControllerArgs { path, float })
    }
}

/// The expansion of `controller!` for a crate rooted at `manifest_dir`.
fn expand_controller(input: TokenStream2, manifest_dir: &std::path::Path) -> TokenStream2 {
    let args = match syn::parse2::<ControllerArgs>(input) {
        Ok(a) => a,
        Err(e) => return e.to_compile_error(),
    };
    if let Some(error) = missing_nalgebra(manifest_dir) {
        return syn::Error::new(args.path.span(), error).to_compile_error();
    }
    let label = args.path.value();
    let path = manifest_dir.join(&label);
    let src = match std::fs::read_to_string(&path) {
        Ok(src) => src,
        Err(e) => return unreadable(&args.path, &e),
    };
    let options = nhpid_emit::ControllerOptions {
        float: args.float,
        ..Default::default()
    };
    let generated = nhpid_emit::generate_controller(&src, &label, &options);
    finish(generated, &src, &label, Some(path))
}

/// The error for a calling crate whose manifest names no `nalgebra` dependency (the expansion's
/// paths are `nalgebra::…`; without it the compiler's hint, `cargo add nalgebra`, pulls in `std`).
/// `None` when the manifest lists it or cannot be read (then the compiler has the last word).
fn missing_nalgebra(manifest_dir: &std::path::Path) -> Option<String> {
    let manifest = std::fs::read_to_string(manifest_dir.join("Cargo.toml")).ok()?;
    let listed = manifest.lines().any(|l| {
        let l = l.trim_start();
        l.starts_with("nalgebra") && l["nalgebra".len()..].trim_start().starts_with(['=', '.'])
            || l.starts_with("[dependencies.nalgebra]")
    });
    (!listed).then(|| {
        format!(
            "`controller!` expands to code that uses `nalgebra`, which this crate's Cargo.toml does not list: add\n\n    {}\n\nto its [dependencies] (no `std`; `cargo add nalgebra` would pull `std` in)",
            nhpid_emit::NALGEBRA_REQUIREMENT
        )
    })
}

fn unreadable(lit: &syn::LitStr, e: &std::io::Error) -> TokenStream2 {
    let msg = format!(
        "cannot read spec `{}` (paths are relative to the crate's CARGO_MANIFEST_DIR): {e}",
        lit.value()
    );
    syn::Error::new(lit.span(), msg).to_compile_error()
}

/// The expansion of `system!` for a crate rooted at `manifest_dir`.
fn expand(input: TokenStream2, manifest_dir: &std::path::Path) -> TokenStream2 {
    let (src, label, path) = match syn::parse2::<syn::LitStr>(input.clone()) {
        Ok(lit) => {
            let path = manifest_dir.join(lit.value());
            match std::fs::read_to_string(&path) {
                Ok(src) => (src, lit.value(), Some(path)),
                Err(e) => return unreadable(&lit, &e),
            }
        }
        Err(_) => (input.to_string(), "<inline>".to_string(), None),
    };
    let generated = nhpid_emit::generate_in_proc_macro(&src, &label);
    finish(generated, &src, &label, path)
}

/// Generated code as tokens that track the spec file, or its diagnostics as a `compile_error!`.
fn finish(
    generated: Result<nhpid_emit::Generated, Vec<nhpid_spec::Diagnostic>>,
    src: &str,
    label: &str,
    path: Option<std::path::PathBuf>,
) -> TokenStream2 {
    let span = Span::call_site();
    let generated = match generated {
        Ok(g) => g,
        Err(diags) => {
            let text = nhpid_spec::render(&diags, label, src);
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
    // Every token of the expansion carries the call site's span, so clippy's source-text check
    // for a missing comma (`possible_missing_comma`, deny by default) reads the invocation's
    // text for each multi-line array of the module and misfires; the module is one item, the
    // lint is silenced on it alone.
    quote!(#[allow(clippy::possible_missing_comma)] #code #track)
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

#[cfg(test)]
mod manifest_tests {
    use super::missing_nalgebra;

    fn dir_with(manifest: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "nhpid-macros-{}-{}",
            std::process::id(),
            manifest.len()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("Cargo.toml"), manifest).unwrap();
        dir
    }

    #[test]
    fn a_crate_without_nalgebra_is_told_which_line_to_add() {
        let dir = dir_with(
            "[package]\nname = \"fw\"\n\n[dependencies]\nnhpid = { version = \"0.1\", default-features = false }\n",
        );
        let e = missing_nalgebra(&dir).expect("an error");
        assert!(e.contains(nhpid_emit::NALGEBRA_REQUIREMENT), "{e}");
        for listed in [
            "[dependencies]\nnalgebra = { version = \"0.35\", default-features = false }\n",
            "[dependencies]\nnalgebra.workspace = true\n",
            "[dependencies.nalgebra]\nversion = \"0.35\"\n",
        ] {
            assert_eq!(missing_nalgebra(&dir_with(listed)), None, "{listed}");
        }
    }
}
