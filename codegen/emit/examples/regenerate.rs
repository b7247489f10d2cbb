//! Regenerates the committed files in `examples/generated/` from their specs
//! (`nhpid_emit::SHIPPED`): `cargo run -p nhpid-emit --example regenerate` (add `--check` to only
//! report stale files). A file holds exactly what the generator prints; no formatter runs.

use std::path::Path;
use std::process::ExitCode;

use nhpid_emit::SHIPPED;

fn main() -> ExitCode {
    let check = std::env::args().any(|a| a == "--check");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut stale = 0;
    let simulation = SHIPPED.iter().map(|s| (s, false));
    let controllers = nhpid_emit::SHIPPED_CONTROLLERS.iter().map(|s| (s, true));
    for ((spec, out), controller) in simulation.chain(controllers) {
        let src = std::fs::read_to_string(root.join(spec)).expect("shipped spec");
        let generated = if controller {
            nhpid_emit::generate_controller(&src, spec, &Default::default())
        } else {
            nhpid_emit::generate(&src, spec)
        };
        let g = match generated {
            Ok(g) => g,
            Err(d) => {
                eprintln!("{}", nhpid_spec::render(&d, spec, &src));
                return ExitCode::FAILURE;
            }
        };
        let path = root.join(out);
        if check {
            if !nhpid_emit::is_current(&path, &g.code).expect("read") {
                println!("stale: {out}");
                stale += 1;
            }
        } else if nhpid_emit::write_if_changed(&path, &g.code).expect("write") {
            println!("wrote {out} ({} lines)", g.stats.lines);
        } else {
            println!("unchanged {out}");
        }
    }
    if stale > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
