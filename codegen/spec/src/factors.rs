//! The factor table: every kind of configuration-space factor the language knows.
//!
//! The parser reads `NAME: KIND` or `NAME: KIND(v, ...)` without knowing any kind; the checker
//! looks the kind up here. Adding `SO2`, `SE2`, `SE3` or `S2` means adding a [`FactorKind`]
//! variant and one row below (plus the geometry layer's frame for it), not touching the parser.

use crate::system::FactorKind;

/// How a factor's configuration appears in expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SymbolKind {
    /// The factor's name is a scalar (`x`, `theta`).
    Scalar,
    /// The factor's name is a `dim × dim` matrix, used through entries `NAME[i,j]` (0-based).
    Matrix { dim: u8 },
}

/// How a factor's frame velocities are named.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VelocityNames {
    /// One velocity, named `d` + the factor's name (`dx`); no parentheses allowed.
    Prefixed,
    /// The user lists exactly this many names in parentheses (`SO3(w0, w1, w2)`).
    Listed(usize),
}

/// One row of the [`FACTOR_TABLE`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FactorInfo {
    /// The keyword after the colon.
    pub keyword: &'static str,
    pub kind: FactorKind,
    pub symbol: SymbolKind,
    pub velocities: VelocityNames,
    /// What the factor is, for the docs and for diagnostics.
    pub description: &'static str,
}

impl FactorInfo {
    /// Number of frame velocities this factor contributes.
    pub fn frame_dim(&self) -> usize {
        match self.velocities {
            VelocityNames::Prefixed => 1,
            VelocityNames::Listed(k) => k,
        }
    }

    /// An example declaration, for help texts.
    pub fn example(&self, name: &str) -> String {
        match self.velocities {
            VelocityNames::Prefixed => format!("{name}: {}", self.keyword),
            VelocityNames::Listed(k) => {
                let vs: Vec<String> = (0..k).map(|i| format!("w{i}")).collect();
                format!("{name}: {}({})", self.keyword, vs.join(", "))
            }
        }
    }
}

/// Every factor kind, in the order the docs list them.
pub const FACTOR_TABLE: &[FactorInfo] = &[
    FactorInfo {
        keyword: "R",
        kind: FactorKind::R,
        symbol: SymbolKind::Scalar,
        velocities: VelocityNames::Prefixed,
        description: "the real line; a scalar coordinate",
    },
    FactorInfo {
        keyword: "S1",
        kind: FactorKind::S1,
        symbol: SymbolKind::Scalar,
        velocities: VelocityNames::Prefixed,
        description: "the circle; a scalar angle",
    },
    FactorInfo {
        keyword: "SO3",
        kind: FactorKind::SO3,
        symbol: SymbolKind::Matrix { dim: 3 },
        velocities: VelocityNames::Listed(3),
        description: "the rotation group; a 3×3 rotation matrix with body angular velocity",
    },
];

/// The table row for a keyword.
pub fn lookup(keyword: &str) -> Option<&'static FactorInfo> {
    FACTOR_TABLE.iter().find(|f| f.keyword == keyword)
}

/// The table row for a kind.
pub fn info(kind: FactorKind) -> &'static FactorInfo {
    FACTOR_TABLE
        .iter()
        .find(|f| f.kind == kind)
        .expect("every FactorKind has a FACTOR_TABLE row")
}
