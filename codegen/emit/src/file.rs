//! The thin file layer over [`generate`](crate::generate): write only when the bytes change, so
//! timestamps (and rebuilds) stay quiet, and check whether a committed file is current.

use std::io;
use std::path::Path;

/// Whether the file at `path` holds exactly `code`.
///
/// A missing file is not current; other read errors are returned.
pub fn is_current(path: impl AsRef<Path>, code: &str) -> io::Result<bool> {
    match std::fs::read(path.as_ref()) {
        Ok(bytes) => Ok(bytes == code.as_bytes()),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(e),
    }
}

/// Writes `code` to `path` unless the file already holds it; returns whether it wrote.
/// Creates missing parent directories.
pub fn write_if_changed(path: impl AsRef<Path>, code: &str) -> io::Result<bool> {
    let path = path.as_ref();
    if is_current(path, code)? {
        return Ok(false);
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, code)?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_only_on_change() {
        let dir = std::env::temp_dir().join(format!("nhpid-emit-file-{}", std::process::id()));
        let path = dir.join("sub/out.rs");
        assert!(!is_current(&path, "a").unwrap());
        assert!(write_if_changed(&path, "a").unwrap());
        assert!(is_current(&path, "a").unwrap());
        assert!(!write_if_changed(&path, "a").unwrap());
        assert!(write_if_changed(&path, "b").unwrap());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "b");
        std::fs::remove_dir_all(dir).unwrap();
    }
}

/// `code` formatted by `rustfmt --edition 2024` (read from stdin), for files meant for review.
///
/// [`generate`](crate::generate) stays a pure function: its `prettyplease` output is what the
/// proc-macro expands to; the CLI and the `regenerate` example pass committed files through
/// rustfmt when it is installed, which changes layout only ([`same_code`] holds).
pub fn rustfmt(code: &str) -> io::Result<String> {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let mut child = Command::new("rustfmt")
        .args(["--edition", "2024", "--emit", "stdout", "--quiet"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()?;
    let mut stdin = child.stdin.take().expect("piped stdin");
    let input = code.to_string();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output()?;
    writer.join().expect("writer thread")?;
    if !out.status.success() {
        return Err(io::Error::other(
            String::from_utf8_lossy(&out.stderr).into_owned(),
        ));
    }
    String::from_utf8(out.stdout).map_err(io::Error::other)
}

/// Whether two sources are the same code up to layout: equal after dropping `//` comment lines
/// (not `///` docs) and all whitespace and commas — what rustfmt changes in generated code.
pub fn same_code(a: &str, b: &str) -> bool {
    fn normal(s: &str) -> String {
        let mut out = String::with_capacity(s.len());
        let mut lines = s.lines();
        if let Some(head) = lines.next() {
            out.push_str(head); // the `@generated` line
        }
        for line in lines {
            let t = line.trim_start();
            if t.starts_with("//") && !t.starts_with("///") {
                continue;
            }
            out.extend(t.chars().filter(|c| !c.is_whitespace() && *c != ','));
        }
        out
    }
    normal(a) == normal(b)
}

/// Whether the file at `path` holds `code` up to layout ([`same_code`]); a missing file is not.
pub fn is_current_code(path: impl AsRef<Path>, code: &str) -> io::Result<bool> {
    match std::fs::read_to_string(path.as_ref()) {
        Ok(text) => Ok(same_code(&text, code)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(e),
    }
}
