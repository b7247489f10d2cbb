//! Writes what the generator prints for every spec in `specs/` (simulation module and the
//! standalone controller in f64 and f32) and for the N-trailers `1..=N`, into a directory:
//! `cargo run -p nhpid-emit --example write_generated -- DIR [N]` (N defaults to 12). Used to
//! review the printed layout of sizes whose files are not committed.

use nhpid_emit::{ControllerOptions, Float};
use std::path::{Path, PathBuf};

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().expect("usage: write_generated DIR [N]"));
    let n: usize = args.next().map_or(12, |a| a.parse().expect("N"));
    std::fs::create_dir_all(&dir).expect("create DIR");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut specs: Vec<(String, String)> = Vec::new();
    for e in std::fs::read_dir(root.join("specs")).expect("specs/") {
        let p = e.expect("entry").path();
        if p.extension().is_some_and(|x| x == "nhpid") {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            specs.push((name, std::fs::read_to_string(&p).expect("spec")));
        }
    }
    for k in 1..=n {
        specs.push((format!("ntrailer_{k}"), nhpid_spec::ntrailer::spec(k)));
    }
    specs.sort();
    for (name, src) in &specs {
        let label = format!("specs/{name}.nhpid");
        let write = |suffix: &str, code: &str| {
            std::fs::write(dir.join(format!("{name}{suffix}.rs")), code).expect("write");
        };
        match nhpid_emit::generate(src, &label) {
            Ok(g) => write("", &g.code),
            Err(_) => eprintln!("{name}: not generated"),
        }
        for (float, suffix) in [(Float::F64, "_controller"), (Float::F32, "_controller_f32")] {
            let options = ControllerOptions {
                float,
                ..ControllerOptions::default()
            };
            if let Ok(g) = nhpid_emit::generate_controller(src, &label, &options) {
                write(suffix, &g.code);
            }
        }
    }
}
