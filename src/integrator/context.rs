//! Everything an estimator reads: the scene, the tracer, the light sampler and the settings.

use super::{DirectMethod, LightSampler};
use crate::accel::Tracer;
use crate::sampling::{OnbKind, SamplerKind};
use crate::scene::Scene;

/// Integrator settings.
#[derive(Clone, Debug)]
pub struct Settings {
    pub direct: DirectMethod,
    /// N: directions or light points per shading point.
    pub samples: u32,
    /// Path length limit: 1 = direct light only.
    pub max_depth: u32,
    pub onb: OnbKind,
    pub seed: u64,
    /// End long paths by Russian roulette (unbiased; off only to verify that claim).
    pub russian_roulette: bool,
    /// Where the camera samples' numbers come from.
    pub sampler: SamplerKind,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            direct: DirectMethod::Area,
            samples: 16,
            max_depth: 1,
            onb: OnbKind::Duff,
            seed: 0,
            russian_roulette: true,
            sampler: SamplerKind::Independent,
        }
    }
}

/// The read-only state shared by every thread of a render.
pub struct Context<'a> {
    pub scene: &'a Scene,
    pub tracer: &'a dyn Tracer,
    pub lights: LightSampler,
    pub settings: Settings,
}

impl<'a> Context<'a> {
    pub fn new(scene: &'a Scene, tracer: &'a dyn Tracer, settings: Settings) -> Self {
        Self {
            scene,
            tracer,
            lights: LightSampler::new(scene),
            settings,
        }
    }
}
