//! The `nhpid` command-line tool; see `nhpid --help`.

fn main() -> std::process::ExitCode {
    nhpid::cli::main()
}
