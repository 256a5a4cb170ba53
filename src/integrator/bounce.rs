//! A path vertex about to bounce: what the BSDF sample that continues the path needs, gathered
//! so that a bounce's samples can be drawn together ([`super::bsdf_lanes`]).

use super::{Bsdf, Surface};
use glam::Vec2;

/// What a path needs to bounce off the vertex [`super::path::Path::shade`] shaded: the surface,
/// its BSDF, the BSDF sample's numbers (once resolved) and whether MIS counts that sample as its
/// own. The default, for arrays of bounces, is a placeholder (a black BSDF at the origin).
#[derive(Clone, Copy, Debug, Default)]
pub struct Bounce {
    pub s: Surface,
    pub bsdf: Bsdf,
    pub u: Vec2,
    pub(super) share: bool,
}

impl Bounce {
    /// The BSDF sample from `u` at `s` alone, for an estimator's own BSDF samples.
    pub fn sample_only(s: Surface, bsdf: Bsdf, u: Vec2) -> Bounce {
        Bounce {
            s,
            bsdf,
            u,
            share: false,
        }
    }
}
