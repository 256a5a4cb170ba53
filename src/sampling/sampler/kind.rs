//! The sampler names of the command line and scene files.

use std::fmt;
use std::str::FromStr;

/// Which sampler draws a render's numbers (see the module doc of [`super`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SamplerKind {
    Independent,
    Sobol,
    ZSobol,
}

/// The renderer's sampler when none is named (`lumiere render`, `lumiere bench`): Morton-ordered
/// Owen-scrambled Sobol. On the Cornell box (512², 4 seeds) it and per-pixel sobol have the same
/// relMSE at equal spp within their standard errors, both below Mitsuba's ldsampler, and zsobol
/// reached Mitsuba ldsampler's 64-spp error sooner on both rows (docs/sampling.md); it also
/// spreads the remaining error as blue noise. The library's `Settings::default()` keeps the
/// independent sampler, whose i.i.d. samples the estimators' textbook convergence tests assume.
pub const DEFAULT_SAMPLER: SamplerKind = SamplerKind::ZSobol;

/// Every sampler, in the order the command line lists them.
pub const ALL_SAMPLERS: [SamplerKind; 3] = [
    SamplerKind::Independent,
    SamplerKind::Sobol,
    SamplerKind::ZSobol,
];

impl SamplerKind {
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::Sobol => "sobol",
            SamplerKind::ZSobol => "zsobol",
        }
    }

    /// Whether the sampler's points are a low-discrepancy sequence, whose plain sample variance
    /// overstates its error.
    pub fn is_quasi_random(self) -> bool {
        self != SamplerKind::Independent
    }
}

impl fmt::Display for SamplerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown sampler name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown sampler {0:?} (expected independent, sobol or zsobol)")]
pub struct ParseSamplerError(pub String);

impl FromStr for SamplerKind {
    type Err = ParseSamplerError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ALL_SAMPLERS
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| ParseSamplerError(s.to_string()))
    }
}
