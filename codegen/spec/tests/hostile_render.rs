//! Hostile spec text and the diagnostics it gets (issue 13, items 3 and 7): rendering stays
//! proportional to what is shown, never to the line or the number of errors, and bytes from the
//! spec cannot reach the terminal raw.

use nhpid_spec::{load, render};

fn rendered(src: &str) -> String {
    let d = load(src).expect_err("the spec is refused");
    render(&d, "h.nhpid", src)
}

#[test]
fn thousands_of_errors_on_one_long_line_are_capped_and_cut() {
    let names: Vec<String> = (0..4000).map(|i| format!("u{i}")).collect();
    let src = format!(
        "system S {{\n    space x: R;\n    metric diag(1);\n    morse {};\n    gains kp = 1, kd = 1, ki = 0;\n}}\n",
        names.join(" + ")
    );
    assert!(src.len() > 16_000);
    let text = rendered(&src);
    // before: every diagnostic reprinted the whole 16 KB line, 144 MB in all
    assert!(text.len() < 50 * 1000, "{} bytes", text.len());
    assert!(
        text.contains("... and 3950 more (3950 errors, 0 warnings) not shown"),
        "{}",
        &text[text.len() - 300..]
    );
    // the caret still points at the right column, with the line number and column of the source
    assert!(text.contains("--> h.nhpid:4:11\n"), "{}", &text[..400]);
    let far = text.find("unknown name `u49`").expect("the 50th is shown");
    let block = &text[far..];
    let line = block.lines().nth(3).unwrap();
    let carets = block.lines().nth(4).unwrap();
    assert!(
        line.starts_with("4 | ...") && line.ends_with("..."),
        "{line}"
    );
    let col = carets.find('^').unwrap();
    assert_eq!(&line[col..col + 3], "u49", "{line}\n{carets}");
}

#[test]
fn a_megabyte_of_nul_bytes_is_one_short_diagnostic() {
    let src = "\0".repeat(1 << 20);
    let d = load(&src).err().unwrap();
    assert!(d.len() <= 3, "{}", d.len());
    assert!(
        d[0].message.starts_with("1048576 unexpected characters"),
        "{}",
        d[0].message
    );
    let text = render(&d, "nul.nhpid", &src);
    assert!(text.len() < 5000, "{} bytes", text.len());
    assert!(!text.contains('\0'));
    assert!(text.contains("\\u{0}"));
}

#[test]
fn control_bytes_from_the_spec_are_escaped() {
    let src = "system S { space x: R; morse thetta; // \u{1b}]0;pwned\u{7}\u{1b}[2J\u{202e}\n}\n";
    let text = rendered(src);
    assert!(
        !text.chars().any(|c| c.is_control() && c != '\n'),
        "{text:?}"
    );
    assert!(!text.contains('\u{202e}'));
    assert!(
        text.contains("\\u{1b}]0;pwned\\u{7}\\u{1b}[2J\\u{202e}"),
        "{text}"
    );
    // the caret still sits under the name
    assert!(text.contains("morse thetta;"), "{text}");
    let bad = "system S { space x: R; morse x\u{1b}; }";
    let text = rendered(bad);
    assert!(text.contains("unexpected character `\\u{1b}`"), "{text}");
    assert!(!text.contains('\u{1b}'));
}

#[test]
fn ordinary_diagnostics_render_as_before() {
    let src = "system S {\n    space x: R;\n    morse thetta;\n}\n";
    let text = rendered(src);
    assert!(text.starts_with("error[E0003]: unknown name `thetta`\n  --> h.nhpid:3:11\n  |\n3 |     morse thetta;\n  |           ^^^^^^ not defined\n"), "{text}");
}
