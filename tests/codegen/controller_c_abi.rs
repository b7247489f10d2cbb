//! The controller's C ABI (`nhpid generate --controller --c-api`): a C99 program and a C++17
//! translation unit include the generated header, link the staticlib built from the generated
//! Rust, and drive the controller through 1000 seeded random samples; their output (return codes,
//! `gamma` and `u` as hex bits, the saturation flags) must equal, byte for byte, the same sequence
//! run through the Rust `update` of the same generated controller.
//!
//! One scratch crate under the target directory holds every case (its own target directory, so
//! it does not wait on the lock of the build running this test); it is a staticlib for the C side
//! and an rlib for the Rust reference binary.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A case: the spec, the module name in the scratch crate (also the C prefix), f32 or not.
struct Case {
    spec: &'static str,
    name: &'static str,
    f32: bool,
}

const CASES: [Case; 3] = [
    Case {
        spec: "specs/diffdrive.nhpid",
        name: "diffdrive",
        f32: false,
    },
    Case {
        spec: "specs/diffdrive.nhpid",
        name: "diffdrive32",
        f32: true,
    },
    Case {
        spec: "specs/unicycle.nhpid",
        name: "unicycle",
        f32: false,
    },
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn available(tool: &str) -> bool {
    Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

/// The name in `{before}NAME{after}` (the first such item of `code`).
fn item_name<'a>(code: &'a str, before: &str, after: &str) -> &'a str {
    let end = code
        .find(after)
        .unwrap_or_else(|| panic!("`{after}` in the code"));
    let start = code[..end].rfind(before).expect("the item's keyword") + before.len();
    &code[start..end]
}

/// The C driver: the same sequence as [`RUST_DRIVER`], printed the same way.
const C_DRIVER: &str = r#"#include <inttypes.h>
#include <stdio.h>
#include <string.h>
#include "@NAME@.h"

int cxx_@NAME@(void);

static uint64_t seed = 0x1234567887654321u;

static double next(void) {
    seed = seed * 6364136223846793005u + 1442695040888963407u;
    return (double)(seed >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

static void hex(@REAL@ x) {
    @BITS@ b;
    memcpy(&b, &x, sizeof b);
    printf(" " @FMT@, b);
}

int main(void) {
    static const char *const q_names[] = @PU@Q_NAMES;
    static const char *const param_names[] = @PU@PARAM_NAMES;
    @P@ctl ctl;
    @REAL@ q[@PU@CONFIG_LEN], v[@PU@DIM], gamma[@PU@DIM], u[@PU@INPUTS + 1];
    uint8_t sat[@PU@COMMANDS];
    int i, j;
    if (@P@init(NULL) != @PU@ERR_NULL || @P@update(&ctl, NULL, v, 0.01, gamma, u, sat) != @PU@ERR_NULL) {
        return 2;
    }
    printf("init %d %s %s %d\n", (int)@P@init(&ctl), q_names[0], param_names[@PU@PARAMS - 1], @PU@PARAMS);
    printf("cxx %d\n", cxx_@NAME@());
    printf("limit %d %d %d\n", (int)@P@set_limit(&ctl, 0, 0.5), (int)@P@set_limit(&ctl, @PU@COMMANDS, 1.0),
           (int)@P@set_limit(&ctl, 0, -1.0));
    printf("param %d %d %d\n", (int)@P@set_param(&ctl, "kp", 3.0), (int)@P@set_param(&ctl, "no such", 1.0),
           (int)@P@set_param(&ctl, "kp", -1.0));
    for (i = 0; i < 1000; i++) {
        int32_t code;
        for (j = 0; j < @PU@CONFIG_LEN; j++) q[j] = (@REAL@)next();
        for (j = 0; j < @PU@DIM; j++) v[j] = (@REAL@)next();
        if (i % 250 == 249) @P@reset(&ctl);
        code = @P@update(&ctl, q, v, i == 500 ? 0.0 : 0.01, gamma, u, sat);
        printf("%d", (int)code);
        if (code == @PU@OK) {
            for (j = 0; j < @PU@DIM; j++) hex(gamma[j]);
            for (j = 0; j < @PU@INPUTS; j++) hex(u[j]);
            for (j = 0; j < @PU@COMMANDS; j++) printf(" %d", sat[j]);
        }
        printf("\n");
    }
    return 0;
}
"#;

/// The C++ translation unit: one update of a fresh controller at `q = v = 0`.
const CXX_UNIT: &str = r#"#include <cstdint>
#include "@NAME@.h"

extern "C" int cxx_@NAME@(void) {
    @P@ctl ctl;
    if (@P@init(&ctl) != @PU@OK) {
        return -100;
    }
    const @REAL@ q[@PU@CONFIG_LEN] = {};
    const @REAL@ v[@PU@DIM] = {};
    @REAL@ gamma[@PU@DIM];
    @REAL@ u[@PU@INPUTS + 1];
    std::uint8_t sat[@PU@COMMANDS];
    return static_cast<int>(@P@update(&ctl, q, v, 0.01, gamma, u, sat));
}
"#;

/// The Rust reference of [`C_DRIVER`], through the Rust API of the same generated module.
const RUST_DRIVER: &str = r#"
fn run_@NAME@() {
    use c_abi_scratch::@NAME@ as m;
    use m::@API@ as api;
    let code = |r: Result<(), m::ControlError>| match r {
        Ok(()) => api::OK,
        Err(e) => api::error_code(e),
    };
    let mut seed: u64 = 0x1234567887654321;
    let mut next = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / 9007199254740992.0 * 2.0 - 1.0
    };
    let hex = |x: @REAL@| format!(" {:0@WIDTH@x}", x.to_bits());
    let mut c = m::@TYPE@::default();
    println!("init {} {} {} {}", api::OK, m::@TYPE@::Q_NAMES[0], m::@TYPE@::PARAMS[m::@TYPE@::PARAMS.len() - 1], m::@TYPE@::PARAMS.len());
    let fresh = m::@TYPE@::default().update(&[0.0; m::@TYPE@::CONFIG_LEN], &[0.0; m::@TYPE@::DIM], 0.01);
    println!("cxx {}", fresh.err().map_or(api::OK, api::error_code));
    let mut limits = *c.limits();
    limits[0] = 0.5;
    let first = code(c.set_limits(limits));
    limits[0] = -1.0;
    println!("limit {} {} {}", first, api::ERR_INVALID_PARAM, code(c.set_limits(limits)));
    println!("param {} {} {}", code(c.set_param("kp", 3.0)), code(c.set_param("no such", 1.0)), code(c.set_param("kp", -1.0)));
    for i in 0..1000 {
        let q: [@REAL@; m::@TYPE@::CONFIG_LEN] = core::array::from_fn(|_| next() as @REAL@);
        let v: [@REAL@; m::@TYPE@::DIM] = core::array::from_fn(|_| next() as @REAL@);
        if i % 250 == 249 {
            c.reset();
        }
        match c.update(&q, &v, if i == 500 { 0.0 } else { 0.01 }) {
            Ok(out) => {
                let mut line = String::from("0");
                out.gamma.iter().for_each(|x| line.push_str(&hex(*x)));
                @U_LINE@
                out.saturated.iter().for_each(|s| line.push_str(&format!(" {}", u8::from(*s))));
                println!("{line}");
            }
            Err(e) => println!("{}", api::error_code(e)),
        }
    }
}
"#;

fn scratch_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"));
    target.join("c-abi-scratch")
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    // Unchanged files keep their times, so a rerun rebuilds nothing.
    if std::fs::read_to_string(path).ok().as_deref() != Some(text) {
        std::fs::write(path, text).unwrap();
    }
}

#[test]
fn c_and_cxx_callers_match_the_rust_update_bit_for_bit() {
    let (cc, cxx) = ("gcc", "g++");
    if !available(cc) || !available(cxx) {
        eprintln!("note: {cc} or {cxx} is not installed; the C ABI test is skipped");
        return;
    }
    let dir = scratch_dir();
    write_scratch_crate(&dir);
    let built = build_scratch_crate(&dir);
    for case in &CASES {
        let program = compile_c_program(case, &dir, &built, (cc, cxx));
        run_and_compare(case, &program, &built.reference);
    }
}

/// The scratch crate: every case's generated controller (with its header) as a module of the
/// library, and the Rust reference driver of every case in `main.rs`.
fn write_scratch_crate(dir: &Path) {
    let src = dir.join("src");
    write(
        &dir.join("Cargo.toml"),
        "[package]\nname = \"c_abi_scratch\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n\
         [lib]\ncrate-type = [\"staticlib\", \"rlib\"]\n\n\
         [dependencies]\nnalgebra = { version = \"0.35\", default-features = false, features = [\"libm\"] }\n\n\
         [workspace]\n",
    );
    // The workspace's lock file: the same nalgebra and libm, resolvable offline.
    write(
        &dir.join("Cargo.lock"),
        &std::fs::read_to_string(root().join("Cargo.lock")).unwrap(),
    );
    // Warnings are errors: the generated C ABI compiles cleanly.
    let mut lib = String::from("#![deny(warnings)]\n");
    let mut main = String::new();
    for case in &CASES {
        lib.push_str(&format!(
            "pub mod {n} {{\n    include!(\"{n}.rs\");\n}}\n",
            n = case.name
        ));
        main.push_str(&rust_driver(case, &src));
    }
    write(&src.join("lib.rs"), &lib);
    main.push_str(&format!(
        "\nfn main() {{\n    match std::env::args().nth(1).as_deref() {{\n{}        _ => panic!(\"a case name\"),\n    }}\n}}\n",
        CASES
            .iter()
            .map(|c| format!("        Some(\"{n}\") => run_{n}(),\n", n = c.name))
            .collect::<String>()
    ));
    write(&src.join("main.rs"), &main);
}

/// Generates `case`'s controller and header into `src` with `nhpid generate`, checks the
/// header's names and real type, and returns the case's [`RUST_DRIVER`].
fn rust_driver(case: &Case, src: &Path) -> String {
    let rs = src.join(format!("{}.rs", case.name));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_nhpid"));
    cmd.current_dir(root())
        .args(["generate", case.spec, "--controller", "--c-api", "-o"])
        .arg(&rs)
        .args(["--c-prefix", case.name]);
    if case.f32 {
        cmd.args(["--float", "f32"]);
    }
    run(&mut cmd);
    let code = std::fs::read_to_string(&rs).unwrap();
    let header = std::fs::read_to_string(src.join(format!("{}.h", case.name))).unwrap();
    assert!(
        header.contains(&format!("{}_update(", case.name)),
        "{header}"
    );
    let real = if case.f32 { "float" } else { "double" };
    assert!(
        header.contains(&format!("const {real} *q")),
        "the header's real type is {real}:\n{header}"
    );
    let ty = format!(
        "{}Controller",
        item_name(&code, "pub struct ", "Controller {")
    );
    let api = format!("{}_c_api", item_name(&code, "pub mod ", "_c_api {"));
    let (rreal, width) = if case.f32 {
        ("f32", "8")
    } else {
        ("f64", "16")
    };
    let inputs = header.contains(&format!("#define {}_INPUTS 0", case.name.to_uppercase()));
    let u_line = if inputs {
        ""
    } else {
        "out.u.iter().for_each(|x| line.push_str(&hex(*x)));"
    };
    RUST_DRIVER
        .replace("@NAME@", case.name)
        .replace("@API@", &api)
        .replace("@TYPE@", &ty)
        .replace("@REAL@", rreal)
        .replace("@WIDTH@", width)
        .replace("@U_LINE@", u_line)
}

/// What building the scratch crate gives: the staticlib the C side links and the Rust
/// reference binary.
struct Built {
    target: PathBuf,
    staticlib: PathBuf,
    reference: PathBuf,
}

/// `cargo build` of the scratch crate, in its own target directory.
fn build_scratch_crate(dir: &Path) -> Built {
    let target = dir.join("target");
    run(
        Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
            .current_dir(dir)
            .env("CARGO_TARGET_DIR", &target)
            .args(["build", "--offline", "--quiet"]),
    );
    Built {
        staticlib: target.join("debug/libc_abi_scratch.a"),
        reference: target.join("debug/c_abi_scratch"),
        target,
    }
}

/// `case`'s C driver and C++ unit, compiled with warnings as errors and linked against the
/// staticlib: the program's path.
fn compile_c_program(case: &Case, dir: &Path, built: &Built, (cc, cxx): (&str, &str)) -> PathBuf {
    let (src, target) = (dir.join("src"), &built.target);
    let upper = case.name.to_uppercase();
    let (real, bits, fmt) = if case.f32 {
        ("float", "uint32_t", "\"%08\" PRIx32")
    } else {
        ("double", "uint64_t", "\"%016\" PRIx64")
    };
    let fill = |t: &str| {
        t.replace("@PU@", &format!("{upper}_"))
            .replace("@P@", &format!("{}_", case.name))
            .replace("@NAME@", case.name)
            .replace("@REAL@", real)
            .replace("@BITS@", bits)
            .replace("@FMT@", fmt)
    };
    let c_file = src.join(format!("{}_main.c", case.name));
    let cxx_file = src.join(format!("{}_unit.cpp", case.name));
    write(&c_file, &fill(C_DRIVER));
    write(&cxx_file, &fill(CXX_UNIT));
    let c_obj = target.join(format!("{}_main.o", case.name));
    let cxx_obj = target.join(format!("{}_unit.o", case.name));
    let program = target.join(format!("{}_c", case.name));
    run(Command::new(cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c"])
        .arg(&c_file)
        .arg("-o")
        .arg(&c_obj));
    run(Command::new(cxx)
        .args([
            "-std=c++17",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-c",
        ])
        .arg(&cxx_file)
        .arg("-o")
        .arg(&cxx_obj));
    run(Command::new(cxx)
        .arg(&c_obj)
        .arg(&cxx_obj)
        .arg(&built.staticlib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&program));
    program
}

/// Runs `case`'s C program and the Rust reference: the sequence exercises what it claims, and
/// the two outputs are the same bytes.
fn run_and_compare(case: &Case, program: &Path, reference: &Path) {
    let from_c = run(&mut Command::new(program));
    let from_rust = run(Command::new(reference).arg(case.name));
    let lines: Vec<&str> = from_c.lines().collect();
    assert_eq!(lines.len(), 4 + 1000, "{from_c}");
    // The sequence exercises what it claims: the setters' codes, updates that succeed and
    // saturate, the refused `dt = 0`.
    assert_eq!(lines[1], "cxx 0", "C++ unit");
    assert_eq!(lines[2], "limit 0 5 5");
    assert_eq!(lines[3], "param 0 4 5");
    let ok = lines[4..].iter().filter(|l| l.starts_with("0 ")).count();
    assert!(ok >= 990, "{ok} successful updates of 1000:\n{from_c}");
    assert_eq!(lines[4 + 500], "3", "dt = 0 is an invalid input");
    assert!(
        lines[4..]
            .iter()
            .any(|l| l.ends_with(" 1") || l.contains(" 1 ")),
        "no sample saturated"
    );
    assert!(
        from_c == from_rust,
        "{}: the C caller and the Rust update differ; first difference:\n{:?}",
        case.name,
        from_c.lines().zip(from_rust.lines()).find(|(a, b)| a != b)
    );
}

#[test]
fn the_header_is_written_next_to_the_code_or_to_header_and_checked_with_it() {
    let dir = scratch_dir().join("cli");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let nhpid = || {
        let mut c = Command::new(env!("CARGO_BIN_EXE_nhpid"));
        c.current_dir(root()).args([
            "generate",
            "specs/diffdrive.nhpid",
            "--controller",
            "--c-api",
            "-o",
        ]);
        c.arg(dir.join("ctl.rs"));
        c
    };
    run(&mut nhpid());
    let header = std::fs::read_to_string(dir.join("ctl.h")).expect("ctl.h next to ctl.rs");
    assert!(header.contains("#define DIFFDRIVE_DIM 3"), "{header}");
    assert!(
        header.contains("typedef struct { double _opaque["),
        "{header}"
    );
    let code = std::fs::read_to_string(dir.join("ctl.rs")).unwrap();
    for first in [code.lines().next(), header.lines().next()] {
        assert!(
            first
                .unwrap()
                .ends_with("regenerate with `nhpid generate --controller --c-api`."),
            "{first:?}"
        );
    }
    run(nhpid().arg("--check"));
    std::fs::write(dir.join("ctl.h"), header.replace("DIM 3", "DIM 4")).unwrap();
    let stale = nhpid().arg("--check").output().unwrap();
    let err = String::from_utf8_lossy(&stale.stderr);
    assert!(!stale.status.success(), "a stale header fails --check");
    assert!(
        err.contains("ctl.h is stale") && err.contains("--c-api -o"),
        "{err}"
    );
    run(nhpid().args(["--header"]).arg(dir.join("include/api.h")));
    assert!(dir.join("include/api.h").is_file(), "--header FILE");
    let no_output = Command::new(env!("CARGO_BIN_EXE_nhpid"))
        .current_dir(root())
        .args([
            "generate",
            "specs/diffdrive.nhpid",
            "--controller",
            "--c-api",
        ])
        .output()
        .unwrap();
    assert!(!no_output.status.success(), "--c-api needs -o");
    let bad_prefix = nhpid().args(["--c-prefix", "1x"]).output().unwrap();
    assert!(
        String::from_utf8_lossy(&bad_prefix.stderr).contains("not a C identifier"),
        "{}",
        String::from_utf8_lossy(&bad_prefix.stderr)
    );
}
