//! The language doc keeps in step with the parser's and checker's tables.

const DOC: &str = include_str!("../../../docs/spec-language.md");

#[track_caller]
fn documented(word: &str, what: &str) {
    assert!(
        DOC.contains(&format!("`{word}`")),
        "{what} `{word}` is missing from docs/spec-language.md"
    );
}

#[test]
fn every_keyword_function_factor_option_and_code_is_documented() {
    for k in nhpid_spec::vocab::ITEM_KEYWORDS {
        documented(k, "item keyword");
    }
    for f in nhpid_spec::vocab::FUNCTIONS {
        documented(f.name, "function");
    }
    for f in nhpid_spec::factors::all() {
        documented(f.keyword(), "factor kind");
        if let Some(form) = f.form() {
            documented(form.name, "initial-value form");
        }
    }
    for o in nhpid_spec::vocab::OPTIONS {
        documented(o.name, "option");
        for v in o.values {
            documented(v, "option value");
        }
    }
}

#[test]
fn every_diagnostic_code_is_documented() {
    let src = include_str!("../src/codes.rs");
    let codes: Vec<&str> = src
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub const ")?.split('"').nth(1))
        .collect();
    assert!(codes.len() > 30);
    for c in codes {
        assert!(
            DOC.contains(&format!("| {c} |")),
            "diagnostic code {c} is missing from docs/spec-language.md"
        );
    }
}

#[test]
fn the_nesting_limit_is_documented() {
    let limit = nhpid_spec::MAX_NESTING;
    assert!(DOC.contains(&format!("at most {limit} levels deep")));
    assert!(DOC.contains(&format!(
        "| E0008 | an expression nested more than {limit} levels deep |"
    )));
}

#[test]
fn the_docs_examples_are_the_shipped_specs() {
    assert!(DOC.contains(include_str!("../../../specs/unicycle.nhpid")));
    assert!(DOC.contains(include_str!("../../../specs/spherical_robot.nhpid")));
}
