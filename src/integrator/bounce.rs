//! A path vertex about to bounce: what the BSDF sample that continues the path needs, gathered
//! so that a bounce's samples can be drawn together ([`super::bsdf_lanes`]).

use super::{Bsdf, Surface};
use glam::{Vec2, Vec3};

/// What a path needs to bounce off the vertex [`Path::shade`] shaded: the surface, its BSDF, the
/// BSDF sample's numbers (once resolved) and whether MIS counts that sample as its own.
#[derive(Clone, Copy, Debug)]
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

impl Default for Bounce {
    /// A placeholder for arrays of bounces (a black BSDF at the origin).
    fn default() -> Self {
        let s = Surface {
            p: Vec3::ZERO,
            ng: Vec3::Z,
            ns: Vec3::Z,
            wo: Vec3::Z,
            prim: 0,
            inst: 0,
            scale: 0.0,
            front: true,
            albedo: None,
        };
        Bounce {
            s,
            bsdf: Bsdf {
                kd: Vec3::ZERO,
                ks: Vec3::ZERO,
                ns: 0.0,
                n: Vec3::Z,
            },
            u: Vec2::ZERO,
            share: false,
        }
    }
}
