//! The Embree backend: one shared-buffer triangle geometry over the renderer's own mesh arrays.

use super::Tracer;
use crate::embree::{self as rtc, BuildQuality, Device, Scene, SceneBuilder, SceneFlags};
use crate::geometry::{Hit, Ray, TriangleMesh};
use std::sync::Arc;

/// How to build the Embree scene.
#[derive(Clone, Debug, Default)]
pub struct EmbreeOptions {
    /// Embree device config string (e.g. `"threads=2"`); empty for Embree's defaults.
    pub config: String,
    pub quality: BuildQuality,
    pub flags: SceneFlags,
    /// Refuse builds that need more than this many bytes (Embree's memory monitor).
    pub max_memory: Option<usize>,
    /// Rays per packet of the batched queries (8 or 16); the widest native one when `None`.
    pub packet_width: Option<usize>,
}

/// From this many triangles on, the `auto` build settings switch to the large-mesh build (see
/// [`auto_build`]).
pub const LARGE_MESH_TRIANGLES: usize = 4_000_000;

/// The build quality and the compact flag that `auto` means for a mesh of `triangles`, each
/// unless given (`Some`) explicitly:
///
/// - below [`LARGE_MESH_TRIANGLES`]: `high`, not compact (the command line's long-standing
///   default; with the robust flag Embree 3 builds `high` as `medium`, a binned SAH BVH8);
/// - from it on: `low` (Embree's Morton builder) and compact (a BVH4 whose leaves hold indices):
///   at 1.4·10^7 triangles the build takes about a quarter of the CPU time of `medium`'s and
///   the peak memory drops from 124 to about 85 bytes per triangle, for rays about 30 % slower
///   (see `docs/large-meshes.md`), which a short render recovers many times over.
///
/// The robust flag is not part of the choice: it stays as given (on by default).
pub fn auto_build(
    triangles: usize,
    quality: Option<BuildQuality>,
    compact: Option<bool>,
) -> (BuildQuality, bool) {
    let large = triangles >= LARGE_MESH_TRIANGLES;
    let default_quality = if large {
        BuildQuality::Low
    } else {
        BuildQuality::High
    };
    (quality.unwrap_or(default_quality), compact.unwrap_or(large))
}

impl EmbreeOptions {
    /// What `lumiere render` builds for a mesh of `triangles` without `--embree-*` options: the
    /// [`auto_build`] quality and compact flag, robust traversal, the widest native packets.
    /// Benchmarks use it so that they time the renderer's own configuration.
    pub fn render_default(triangles: usize) -> Self {
        let (quality, compact) = auto_build(triangles, None, None);
        Self {
            quality,
            flags: SceneFlags {
                compact,
                robust: true,
            },
            ..Self::default()
        }
    }
}

/// Embree behind the [`Tracer`] interface.
pub struct EmbreeTracer {
    scene: Scene,
}

impl EmbreeTracer {
    /// Builds the BVH over `mesh` (read in place; the tracer keeps the `Arc` alive).
    pub fn build(mesh: Arc<TriangleMesh>, options: &EmbreeOptions) -> Result<Self, rtc::Error> {
        let device = match options.max_memory {
            Some(limit) => Device::with_memory_limit(&options.config, limit)?,
            None => Device::with_config(&options.config)?,
        };
        let mut builder = SceneBuilder::with_options(&device, options.quality, options.flags)?;
        builder.attach_triangles(mesh)?;
        let mut scene = builder.commit()?;
        if let Some(w) = options.packet_width {
            scene.set_packet_width(w)?;
        }
        Ok(Self { scene })
    }

    /// Rays per packet of the batched queries (8 or 16).
    pub fn packet_width(&self) -> usize {
        self.scene.packet_width()
    }

    /// Bytes Embree reports for the built scene (BVH and internal buffers).
    pub fn memory_bytes(&self) -> usize {
        self.scene.device().memory_in_use()
    }
}

impl Tracer for EmbreeTracer {
    #[inline]
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.scene.intersect(ray)
    }

    #[inline]
    fn occluded(&self, ray: &Ray) -> bool {
        self.scene.occluded(ray)
    }

    fn intersect_batch(&self, rays: &[Ray], hits: &mut [Option<Hit>], coherent: bool) {
        self.scene.intersect_batch(rays, hits, coherent)
    }

    fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool], coherent: bool) {
        self.scene.occluded_batch(rays, occluded, coherent)
    }

    fn name(&self) -> String {
        format!("embree {}", rtc::version())
    }
}
