//! `--markdown PATH` for the benchmarks: each writes its own whole page under `docs/perf/`, named
//! after the benchmark (what it measures, how, on which machine, when, and its table), so no figure in the docs is
//! typed by hand. Shared by the benchmarks of several packages (`#[path]`).

use std::path::PathBuf;

/// The path after `--markdown` in the command line, if given.
pub fn markdown_path() -> Option<PathBuf> {
    let args: Vec<String> = std::env::args().collect();
    let at = args.iter().position(|a| a == "--markdown")?;
    Some(PathBuf::from(
        args.get(at + 1)
            .expect("--markdown takes the path of the page to write"),
    ))
}

/// A benchmark's page: `title`, the `command` that wrote it, the `method` (Markdown
/// paragraphs) and the `tables` it printed.
pub struct Page<'a> {
    pub title: &'a str,
    pub command: &'a str,
    pub method: &'a str,
    pub tables: &'a [String],
}

impl Page<'_> {
    /// The page's Markdown text, with the machine and today's date.
    pub fn render(&self) -> String {
        let mut out = format!("# {}\n\n", self.title);
        out.push_str(&format!(
            "Written by `{}` on {} ({}).\n\n",
            self.command,
            today(),
            machine()
        ));
        out.push_str(self.method.trim_end());
        out.push_str("\n\n");
        for t in self.tables {
            out.push_str(t.trim_end());
            out.push_str("\n\n");
        }
        out.truncate(out.trim_end().len());
        out.push('\n');
        out
    }

    /// Writes the page to `path` (creating its directory) and says so on stderr.
    pub fn write(&self, path: &std::path::Path) {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).expect("create the page's directory");
        }
        std::fs::write(path, self.render()).expect("write the page");
        eprintln!("wrote {}", path.display());
    }
}

/// The CPU model and the number of hardware threads, from `/proc/cpuinfo` where there is one.
fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!(
        "{cpu}, {threads} hardware threads, {}",
        std::env::consts::OS
    )
}

/// Today's UTC date, `YYYY-MM-DD` (the civil calendar from days since 1970-01-01).
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let days = (secs / 86_400) as i64;
    // Howard Hinnant's days-from-civil inverse.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}
