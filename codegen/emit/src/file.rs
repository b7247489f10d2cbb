//! The thin file layer over [`generate`](crate::generate): write only when the bytes change, so
//! timestamps (and rebuilds) stay quiet, and check whether a committed file is current.
//!
//! No external process is involved: a file is current when it holds exactly the generator's
//! bytes, and prettyplease, in process, makes the layout (no `rustfmt` pass, which took most of
//! the time on large systems and could run for minutes on deeply nested expressions).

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

/// Whether two sources are the same code up to layout: equal after dropping `//` comment lines
/// (not `///` docs) and all whitespace and commas — what a formatter changes in generated code
/// (tests use it to compare generated sources up to layout).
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
