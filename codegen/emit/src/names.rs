//! Identifiers for generated code: snake case, keyword-safe, unique within one scope.
//!
//! Names are chosen by meaning where there is one (`theta`, `s_theta`, `p_dstar_perp`) and
//! otherwise from a temporary's content hash (`t_3fa91c`), never from a counter, so an edit to a
//! spec renames only what it changes.

use nhpid_sym::HashSet;

const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "static", "struct", "super", "trait", "true", "type", "unsafe",
    "use", "where", "while", "abstract", "become", "box", "do", "final", "macro", "override",
    "priv", "try", "typeof", "unsized", "virtual", "yield", "union", "f64", "f32", "usize", "u8",
    "i32", "bool", "str", "char",
];

/// `SphericalRobot` → `spherical_robot`, `J0` → `j0`, `P_Dstar` → `p_dstar`; anything that is
/// not alphanumeric becomes `_`.
pub fn snake_case(name: &str) -> String {
    let mut out = String::new();
    let chars: Vec<char> = name.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        if c.is_ascii_uppercase() {
            let prev = i.checked_sub(1).map(|p| chars[p]);
            let next = chars.get(i + 1);
            let boundary = match prev {
                Some(p) if p.is_ascii_lowercase() || p.is_ascii_digit() => true,
                Some(p) if p.is_ascii_uppercase() => next.is_some_and(|n| n.is_ascii_lowercase()),
                _ => false,
            };
            if boundary && !out.ends_with('_') {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        } else if c.is_ascii_alphanumeric() {
            out.push(c);
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    let out = out.trim_matches('_').to_string();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        format!("x_{out}")
    } else {
        out
    }
}

/// The paper's capital one-letter quantities and the locals that bind them: lower-cased, each
/// would be another quantity's name (`v` the velocity, `w` an SE(2) factor's angular velocity,
/// `g` a gravity parameter), and a counter suffix (`v_2`) reads like a component index. Named by
/// what they are, the same in every spec and every method.
const CAPITAL_QUANTITIES: &[(&str, &str)] = &[
    ("A", "constraint_a"),
    ("G", "metric_g"),
    ("V", "morse_v"),
    ("W", "lyapunov_w"),
];

/// The local that binds a block output named `name` (`gamma`, `Av` → `av`; `V` → `morse_v`).
pub fn output_local(name: &str) -> String {
    match CAPITAL_QUANTITIES.iter().find(|(q, _)| *q == name) {
        Some((_, local)) => local.to_string(),
        None => snake_case(name),
    }
}

/// The six hex digits of a content hash used in temporary names.
pub fn short_hash(key: u64, digits: usize) -> String {
    format!("{key:016x}")[..digits].to_string()
}

/// The names taken in one scope (a generated function body).
#[derive(Default)]
pub struct Scope {
    taken: HashSet<String>,
}

impl Scope {
    /// A scope in which `reserved` (parameters, helper functions) are already taken.
    pub fn new(reserved: &[&str]) -> Scope {
        Scope {
            taken: reserved.iter().map(|s| s.to_string()).collect(),
        }
    }

    /// `want` itself if free, else `want` followed by `_2`, `_3`, ... (keywords get a `_` suffix).
    pub fn claim(&mut self, want: &str) -> String {
        let mut base = want.to_string();
        if KEYWORDS.contains(&base.as_str()) {
            base.push('_');
        }
        let mut name = base.clone();
        let mut k = 1;
        while self.taken.contains(&name) {
            k += 1;
            name = format!("{base}_{k}");
        }
        self.taken.insert(name.clone());
        name
    }

    /// A hash-based name `{prefix}_{hash}` with as many hex digits as make it unique here.
    pub fn claim_hashed(&mut self, prefix: &str, key: u64) -> String {
        for digits in [6, 8, 10, 16] {
            let name = format!("{prefix}_{}", short_hash(key, digits));
            if !self.taken.contains(&name) {
                self.taken.insert(name.clone());
                return name;
            }
        }
        self.claim(&format!("{prefix}_{}", short_hash(key, 16)))
    }

    pub fn is_taken(&self, name: &str) -> bool {
        self.taken.contains(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snake_cases() {
        for (a, b) in [
            ("SphericalRobot", "spherical_robot"),
            ("Unicycle", "unicycle"),
            ("Ntrailer12", "ntrailer12"),
            ("J0", "j0"),
            ("J", "j"),
            ("P_Dstar_perp", "p_dstar_perp"),
            ("XvA", "xv_a"),
            ("Gamma_vv", "gamma_vv"),
            ("v_dot", "v_dot"),
            ("Q[1,0]", "q_1_0"),
        ] {
            assert_eq!(snake_case(a), b, "{a}");
        }
    }

    #[test]
    fn capital_quantities_are_named_by_meaning() {
        assert_eq!(output_local("V"), "morse_v");
        assert_eq!(output_local("W"), "lyapunov_w");
        assert_eq!(output_local("W_dot"), "w_dot");
        assert_eq!(output_local("Av"), "av");
    }

    #[test]
    fn scopes_disambiguate() {
        let mut s = Scope::new(&["q"]);
        assert_eq!(s.claim("q"), "q_2");
        assert_eq!(s.claim("type"), "type_");
        assert_eq!(s.claim_hashed("t", 0x3fa9_1c00_0000_0000), "t_3fa91c");
        assert_eq!(s.claim_hashed("t", 0x3fa9_1c11_0000_0000), "t_3fa91c11");
    }
}
