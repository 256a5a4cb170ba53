//! The loaders' triangle filter: a triangle with a non-finite corner or of zero area in double
//! precision never reaches the mesh, and is counted by its reason for the load's warnings.

use glam::Vec3;
use std::path::Path;

/// Triangles dropped before they reach the mesh, by reason; both OBJ paths keep and drop the same
/// triangles through [`Dropped::keep`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Dropped {
    /// A corner with a NaN or infinite coordinate.
    pub non_finite: usize,
    /// Zero area in double precision (collinear or coincident corners).
    pub zero_area: usize,
}

impl Dropped {
    /// Whether the triangle with corners `p` is kept; a dropped one is counted by its reason.
    pub(super) fn keep(&mut self, p: [Vec3; 3]) -> bool {
        if p.iter().any(|v| !v.is_finite()) {
            self.non_finite += 1;
            return false;
        }
        let [a, b, c] = p.map(|v| v.as_dvec3());
        if (b - a).cross(c - a) == glam::DVec3::ZERO {
            self.zero_area += 1;
            return false;
        }
        true
    }

    /// One warning per reason that dropped any triangle of `path`.
    pub(super) fn warn(&self, path: &Path, warnings: &mut Vec<String>) {
        let Self {
            non_finite,
            zero_area,
        } = *self;
        if non_finite > 0 {
            warnings.push(format!(
                "{}: {non_finite} triangle(s) with a non-finite (NaN or infinite) vertex coordinate dropped",
                path.display()
            ));
        }
        if zero_area > 0 {
            warnings.push(format!(
                "{}: {zero_area} zero-area triangle(s) dropped (collinear or coincident corners)",
                path.display()
            ));
        }
    }
}
