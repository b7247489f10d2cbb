//! Writes `specs/ntrailer/ntrailer_N.nhpid` for the shipped N, only where the text changed.
//!
//! `cargo run -p nhpid-spec --example write_ntrailer_specs`

use std::path::Path;

fn main() -> std::io::Result<()> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../specs/ntrailer");
    std::fs::create_dir_all(&dir)?;
    for &n in nhpid_spec::ntrailer::SHIPPED {
        let path = dir.join(format!("ntrailer_{n}.nhpid"));
        let text = nhpid_spec::ntrailer::spec(n);
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
            std::fs::write(&path, text)?;
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}
