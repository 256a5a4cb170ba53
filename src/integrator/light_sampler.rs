//! Choosing a light for a light sample: every emissive triangle and every point light, picked in
//! proportion to its power with an alias table (Walker 1977, Vose 1991), so that with a single
//! emitter `--samples N` is the lecture's "N points per source".

use crate::sampling::AliasTable;
use crate::scene::Scene;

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
        Self {
            lights,
            table,
            emitter_pmf,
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

    /// The probability of choosing emitter triangle `emitter`.
    #[inline]
    pub fn emitter_pmf(&self, emitter: usize) -> f32 {
        self.emitter_pmf.get(emitter).copied().unwrap_or(0.0)
    }
}
