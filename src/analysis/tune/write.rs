//! The spec with tuned gains: each tuned gain's number in the `gains` item is replaced, through
//! its span, by the tuned value; every other byte of the spec stays as it was.

use super::search::format_gain;

/// `source` with the gains `gains` (name, value) written into its `gains` item with `digits`
/// significant digits. Fails when the spec does not parse or a gain is not in the item.
pub fn with_gains(source: &str, gains: &[(String, f64)], digits: usize) -> Result<String, String> {
    let spec = nhpid_spec::parse(source).map_err(|d| {
        format!(
            "the spec does not parse:\n{}",
            nhpid_spec::render(&d, "spec", source)
        )
    })?;
    let item = spec
        .items
        .iter()
        .find_map(|i| match &i.kind {
            nhpid_spec::ast::ItemKind::Gains(a) => Some(a),
            _ => None,
        })
        .ok_or("the spec has no `gains` item")?;
    let mut edits: Vec<(nhpid_spec::Span, String)> = Vec::new();
    for (name, value) in gains {
        let a = item
            .iter()
            .find(|a| a.name.name == *name)
            .ok_or_else(|| format!("the `gains` item does not set `{name}`"))?;
        edits.push((a.value_span, format_gain(*value, digits)));
    }
    // From the end, so that earlier spans stay valid.
    edits.sort_by_key(|(s, _)| std::cmp::Reverse(s.start));
    let mut out = source.to_string();
    for (span, text) in edits {
        out.replace_range(span.start..span.end, &text);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::with_gains;

    #[test]
    fn only_the_tuned_numbers_change() {
        let src = "// keep\nsystem S {\n    space x: R;\n    metric diag(1);\n    morse 0.5*x^2;\n    gains kp = 20,  kd=2, ki = 0.5; // tuned\n}\n";
        let out = with_gains(src, &[("kd".into(), 0.12345), ("kp".into(), 3.0)], 4).unwrap();
        assert_eq!(
            out,
            src.replace("kp = 20", "kp = 3")
                .replace("kd=2", "kd=0.1235")
        );
        assert!(with_gains(src, &[("kq".into(), 1.0)], 4).is_err());
    }
}
