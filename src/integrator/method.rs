//! The names of the direct-light estimators, as the command line and scene files spell them.

use std::fmt;
use std::str::FromStr;

/// A direct-light estimator (DESIGN.md §1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DirectMethod {
    /// Lecture method 1: rectangle rule over a (θ, φ) grid of directions.
    Grid,
    /// Lecture method 2: a spherical Fibonacci set of N directions.
    Fibonacci,
    /// Lecture method 3: the Fibonacci spiral rotated by a random u per camera sample.
    FibonacciRotated,
    /// Lecture method 4: uniform random hemisphere directions.
    Uniform,
    /// Cosine-weighted hemisphere directions (Malley's method).
    Cosine,
    /// Lecture method 5: points on the emitters, area measure.
    Area,
    /// Directions inside each emitter's spherical triangle (Arvo 1995).
    SolidAngle,
    /// Light and BSDF sampling combined by the power heuristic (Veach 1997), the light
    /// strategy's directions by [`DirectMethod::SolidAngle`].
    Mis,
    /// [`DirectMethod::Mis`] with the light strategy's points drawn uniformly by area
    /// ([`DirectMethod::Area`], its density converted to solid angle): no spherical triangle,
    /// the light strategy Mitsuba 3 uses for mesh emitters.
    MisArea,
}

/// Every method, in the order the lecture introduces them, then ours.
pub const ALL_METHODS: [DirectMethod; 9] = [
    DirectMethod::Grid,
    DirectMethod::Fibonacci,
    DirectMethod::FibonacciRotated,
    DirectMethod::Uniform,
    DirectMethod::Cosine,
    DirectMethod::Area,
    DirectMethod::SolidAngle,
    DirectMethod::Mis,
    DirectMethod::MisArea,
];

impl DirectMethod {
    pub fn name(self) -> &'static str {
        match self {
            Self::Grid => "grid",
            Self::Fibonacci => "fibonacci",
            Self::FibonacciRotated => "fibonacci-rotated",
            Self::Uniform => "uniform",
            Self::Cosine => "cosine",
            Self::Area => "area",
            Self::SolidAngle => "solid-angle",
            Self::Mis => "mis",
            Self::MisArea => "mis-area",
        }
    }

    /// The estimators that weigh light and BSDF samples by multiple importance sampling.
    pub fn is_mis(self) -> bool {
        matches!(self, Self::Mis | Self::MisArea)
    }

    /// Whether the estimator's light samples on an emitter are directions in its spherical
    /// triangle where that applies (solid-angle, MIS), not points by area (area, MIS-area).
    pub fn spherical_light_samples(self) -> bool {
        !matches!(self, Self::Area | Self::MisArea)
    }

    /// Estimators that only shoot directions and see light only where a ray hits an emitter:
    /// they cannot see point lights.
    pub fn is_direction_only(self) -> bool {
        matches!(
            self,
            Self::Grid | Self::Fibonacci | Self::FibonacciRotated | Self::Uniform | Self::Cosine
        )
    }

    /// Deterministic point sets: their error is a bias, not a variance.
    pub fn is_deterministic(self) -> bool {
        matches!(self, Self::Grid | Self::Fibonacci)
    }
}

impl fmt::Display for DirectMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An estimator name that is not one of [`ALL_METHODS`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown direct-light estimator {0:?} (expected one of: grid, fibonacci, fibonacci-rotated, uniform, cosine, area, solid-angle, mis, mis-area)")]
pub struct ParseMethodError(pub String);

impl FromStr for DirectMethod {
    type Err = ParseMethodError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ALL_METHODS
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| ParseMethodError(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for m in ALL_METHODS {
            assert_eq!(m.name().parse::<DirectMethod>().unwrap(), m);
        }
        assert!("fib"
            .parse::<DirectMethod>()
            .unwrap_err()
            .to_string()
            .contains("fibonacci-rotated"));
    }
}
