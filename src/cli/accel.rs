//! How the acceleration structure is chosen and built (`--accel`, `--embree-*`).

use anyhow::{anyhow, bail, Result};
use clap::Args;
use lumiere::accel::{self, Backend, EmbreeOptions, Tracer};
use lumiere::embree::{BuildQuality, SceneFlags};

/// How the acceleration structure is built.
#[derive(Args, Clone)]
pub(crate) struct AccelArgs {
    /// Acceleration structure: embree, or a pure-Rust BVH named after its crate: obvhs
    /// (compressed 8-wide), obvhs-bvh2, bvh, parry (binned SAH) or parry-ploc.
    #[arg(long, default_value = "embree")]
    pub(crate) accel: String,
    /// Embree build quality: low (Morton), medium, high, or auto: high, but low from
    /// 4 000 000 triangles on (a build several times faster, rays about 30 % slower).
    #[arg(long = "embree-quality", default_value = "auto")]
    pub(crate) embree_quality: String,
    /// Embree's compact BVH (less memory, slower rays): on (also the bare flag), off, or auto:
    /// on from 4 000 000 triangles on.
    #[arg(
        long = "embree-compact",
        value_name = "on|off|auto",
        default_value = "auto",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = "on"
    )]
    pub(crate) embree_compact: String,
    /// Embree's robust mode (watertight on shared edges): on (default) or off (faster).
    #[arg(long = "embree-robust", default_value = "on")]
    pub(crate) embree_robust: String,
    /// Rays per packet of batched queries: 8, or 16 (the default where Embree and the CPU
    /// support it natively).
    #[arg(long = "embree-packet", value_name = "WIDTH")]
    pub(crate) embree_packet: Option<usize>,
}

impl AccelArgs {
    /// The Embree build for a mesh of `triangles`, with the `auto` settings resolved.
    pub(crate) fn embree_options(
        &self,
        triangles: usize,
        max_memory: Option<usize>,
    ) -> Result<EmbreeOptions> {
        let quality = match self.embree_quality.as_str() {
            "auto" => None,
            q => Some(
                q.parse::<BuildQuality>()
                    .map_err(|e| anyhow!("--embree-quality: {e}"))?,
            ),
        };
        let compact = match self.embree_compact.as_str() {
            "auto" => None,
            "on" => Some(true),
            "off" => Some(false),
            other => bail!("--embree-compact={other:?}: expected on, off or auto"),
        };
        let robust = match self.embree_robust.as_str() {
            "on" => true,
            "off" => false,
            other => bail!("--embree-robust {other:?}: expected on or off"),
        };
        let (quality, compact) = accel::auto_build(triangles, quality, compact);
        Ok(EmbreeOptions {
            quality,
            flags: SceneFlags { compact, robust },
            max_memory,
            packet_width: self.embree_packet,
            ..EmbreeOptions::default()
        })
    }

    /// The chosen backend over the scene's meshes and instances.
    pub(crate) fn build(
        &self,
        geometry: &lumiere::geometry::Instances,
        options: &EmbreeOptions,
    ) -> Result<Box<dyn Tracer>> {
        let backend: Backend = self.accel.parse()?;
        Ok(accel::build_instances(backend, geometry, options)?)
    }
}

/// How an Embree build was set up, for `--stats` and `info`.
pub(crate) fn embree_settings_json(options: &EmbreeOptions) -> serde_json::Value {
    serde_json::json!({
        "quality": format!("{:?}", options.quality).to_lowercase(),
        "compact": options.flags.compact,
        "robust": options.flags.robust,
    })
}
