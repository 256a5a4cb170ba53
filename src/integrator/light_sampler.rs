//! Choosing a light for a light sample: every emissive triangle and every point light, picked in
//! proportion to its power with an alias table (Walker 1977, Vose 1991), so that with a single
//! emitter `--samples N` is the lecture's "N points per source".

use crate::sampling::AliasTable;
use crate::scene::Scene;
use crate::simd::lanes::{F32s, Mask, V3s};
use glam::Vec3;

/// The plane test of [`LightSampler::any_above`] counts a corner within this fraction of the
/// coordinates' magnitude as on the plane: 2^-20, 8 to 16 ulps of the largest coordinate, above the
/// few ulps that recomputing a hit point from its barycentrics can be off by. A light that lies
/// that little above a shading point's horizon would arrive at a grazing cosine of the same order.
pub const ABOVE_TOLERANCE: f32 = 1.0 / 1_048_576.0;

/// A light: an emissive triangle (index into `Scene::emitters`) or a point light.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightRef {
    Emitter(u32),
    Point(u32),
}

/// Power-proportional light selection. Empty when the scene has no light at all.
#[derive(Clone, Debug)]
pub struct LightSampler {
    lights: Vec<LightRef>,
    table: Option<AliasTable>,
    /// Probability of each emitter triangle, by emitter index (for MIS on BSDF-sampled hits).
    emitter_pmf: Vec<f32>,
    /// Bounding box of every light (emitter vertices, point-light positions).
    bounds: (Vec3, Vec3),
}

impl LightSampler {
    pub fn new(scene: &Scene) -> Self {
        let mut lights = Vec::new();
        let mut weights = Vec::new();
        for (i, e) in scene.emitters.iter().enumerate() {
            lights.push(LightRef::Emitter(i as u32));
            weights.push(e.power());
        }
        for (i, l) in scene.point_lights.iter().enumerate() {
            lights.push(LightRef::Point(i as u32));
            weights.push(l.power());
        }
        // The loader rejects non-finite and negative emission; an all-zero table means no light.
        let table = AliasTable::new(&weights).ok();
        let mut emitter_pmf = vec![0.0; scene.emitters.len()];
        if let Some(t) = &table {
            for (i, p) in emitter_pmf.iter_mut().enumerate() {
                *p = t.pmf(i);
            }
        }
        let mut bounds = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let emitter_points = scene.emitters.iter().flat_map(|e| e.p);
        let point_lights = scene.point_lights.iter().map(|l| l.position);
        for p in emitter_points.chain(point_lights) {
            bounds = (bounds.0.min(p), bounds.1.max(p));
        }
        Self {
            lights,
            table,
            emitter_pmf,
            bounds,
        }
    }

    /// Whether there is anything to sample.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.table.is_none()
    }

    /// A light and its selection probability, or `None` when the scene has no light.
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(LightRef, f32)> {
        let (i, pmf) = self.table.as_ref()?.sample(u);
        Some((self.lights[i], pmf))
    }

    /// A light chosen by `u.x` and its probability, with `u.x` remapped to a fresh uniform
    /// number ([`AliasTable::sample_reuse`]): the 2D point left for sampling the light, so that
    /// one stratified 2D sample covers the choice and the point together.
    #[inline]
    pub fn sample_2d(&self, u: glam::Vec2) -> Option<(LightRef, f32, glam::Vec2)> {
        let (i, pmf, rest) = self.table.as_ref()?.sample_reuse(u.x);
        Some((self.lights[i], pmf, glam::Vec2::new(rest, u.y)))
    }

    /// The lanes whose plane through `p` with normal `n` may have a light above it: false where
    /// every corner of the lights' bounding box is on or below it, so no light sample or
    /// light-seeking direction can carry light there. Only the corner farthest along `n` needs
    /// testing.
    ///
    /// "On" has the width of `p`'s rounding error: `scale` is the magnitude of the coordinates `p`
    /// was computed from ([`Surface::scale`](crate::integrator::Surface::scale)), and a corner
    /// within [`ABOVE_TOLERANCE`]` · scale` of the plane counts as on it. A shading point on a
    /// light itself then decides the same way whichever backend's barycentrics (which differ in
    /// the last bits) placed it, instead of by the sign of a rounding error.
    #[inline(always)]
    pub fn any_above<const W: usize>(&self, p: V3s<W>, n: V3s<W>, scale: F32s<W>) -> Mask<W> {
        let (lo, hi) = self.bounds;
        let zero = F32s::splat(0.0);
        let corner = |n: F32s<W>, lo: f32, hi: f32| {
            F32s::select(n.gt(zero), F32s::splat(hi), F32s::splat(lo))
        };
        let c = V3s::new(
            corner(n.x, lo.x, hi.x),
            corner(n.y, lo.y, hi.y),
            corner(n.z, lo.z, hi.z),
        );
        (c - p).dot(n).gt(F32s::splat(ABOVE_TOLERANCE) * scale)
    }

    /// The probability of choosing emitter triangle `emitter`.
    #[inline]
    pub fn emitter_pmf(&self, emitter: usize) -> f32 {
        self.emitter_pmf.get(emitter).copied().unwrap_or(0.0)
    }
}
