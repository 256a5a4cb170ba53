//! The Embree backend: shared-buffer triangle geometries over the renderer's own mesh arrays.
//!
//! A scene of instances ([`EmbreeTracer::build_instances`]) becomes Embree's two-level structure:
//! each mesh that is placed more than once, or moved, is committed once into its own Embree scene,
//! and the top-level scene holds one `RTC_GEOMETRY_TYPE_INSTANCE` geometry per placement, with
//! the placement's transform (Embree's instancing documentation; pbrt-v4 §7.1.4). A mesh placed
//! once with the identity is attached to the top level directly. Either way the top-level
//! geometry id is the instance's index, so a hit's instance is Embree's `instID[0]`, or its
//! `geomID` for a directly attached mesh.

use super::{HitLanes, RayLanes, Tracer};
use crate::embree::{self as rtc, BuildQuality, Device, Scene, SceneBuilder, SceneFlags};
use crate::geometry::{Hit, Instances, Ray, TriangleMesh, NO_INSTANCE};
use crate::simd::lanes::{F32s, Mask};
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

/// The renderer's ids for an Embree hit: the instance is `instID[0]`, or the top-level `geomID`
/// of a mesh attached directly (both are the instance's index); `geom_id` is 0, as each mesh is
/// one geometry. The normal's zero components are made `+0.0` ([`canonical_zeros`]).
#[inline(always)]
fn renderer_ids(mut h: Hit) -> Hit {
    if h.inst_id == NO_INSTANCE {
        h.inst_id = h.geom_id;
    }
    h.geom_id = 0;
    h.ng = canonical_zeros(h.ng);
    h
}

/// `v` with every `-0.0` component replaced by `+0.0` (`-0 + 0 = +0` in round-to-nearest). The
/// sign of a zero normal component is an accident of each triangle test's arithmetic (Embree's
/// fused cross product and ours give different ones for axis-aligned walls), and frames that
/// branch on a sign (Duff et al. 2017's `copysign(1, n.z)`) then turn the same sample into
/// different directions: every backend hands out `+0.0`, so their paths stay the same.
#[inline(always)]
pub fn canonical_zeros(v: glam::Vec3) -> glam::Vec3 {
    v + glam::Vec3::ZERO
}

impl EmbreeTracer {
    /// Builds the BVH over `mesh` (read in place; the tracer keeps the `Arc` alive).
    pub fn build(mesh: Arc<TriangleMesh>, options: &EmbreeOptions) -> Result<Self, rtc::Error> {
        let device = Self::device(options)?;
        let mut builder = SceneBuilder::with_options(&device, options.quality, options.flags)?;
        builder.attach_triangles(mesh)?;
        Self::finish(builder, options)
    }

    /// Builds the two-level structure over `geometry` (see the module doc): one Embree scene per
    /// mesh that is instanced, shared by all its instances, and one top-level geometry per
    /// instance. Every scene gets `options`' quality and flags.
    pub fn build_instances(
        geometry: &Instances,
        options: &EmbreeOptions,
    ) -> Result<Self, rtc::Error> {
        let device = Self::device(options)?;
        let uses = geometry.uses();
        let mut prototypes: Vec<Option<Arc<Scene>>> = vec![None; geometry.meshes.len()];
        let mut builder = SceneBuilder::with_options(&device, options.quality, options.flags)?;
        for (i, inst) in geometry.instances.iter().enumerate() {
            let id = u32::try_from(i)
                .ok()
                .filter(|&id| id <= rtc::MAX_GEOMETRY_ID)
                .ok_or_else(|| rtc::Error::InvalidInstance(format!("{i} instances")))?;
            let m = inst.mesh as usize;
            let mesh = &geometry.meshes[m];
            if inst.transform.is_identity() && uses[m] == 1 {
                builder.attach_triangles_with_id(Arc::clone(mesh), id)?;
                continue;
            }
            let prototype = match &prototypes[m] {
                Some(p) => Arc::clone(p),
                None => {
                    let mut b =
                        SceneBuilder::with_options(&device, options.quality, options.flags)?;
                    b.attach_triangles_with_id(Arc::clone(mesh), 0)?;
                    let p = Arc::new(b.commit()?);
                    prototypes[m] = Some(Arc::clone(&p));
                    p
                }
            };
            builder.attach_instance(&prototype, &inst.transform.to_world(), id)?;
        }
        drop(prototypes);
        Self::finish(builder, options)
    }

    fn device(options: &EmbreeOptions) -> Result<Device, rtc::Error> {
        match options.max_memory {
            Some(limit) => Device::with_memory_limit(&options.config, limit),
            None => Device::with_config(&options.config),
        }
    }

    fn finish(builder: SceneBuilder, options: &EmbreeOptions) -> Result<Self, rtc::Error> {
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

/// Embree's `FLT_LARGE`: the largest ray component it accepts.
const FLT_LARGE: f32 = 1.844e18;

/// Whether Embree accepts `ray` (its `RayK::valid`): origin and direction components within
/// `FLT_LARGE` (1.844e18), `tnear` and `tfar` not NaN. Debian's Embree asserts this in its packet
/// kernels and aborts the process on an invalid ray, so such rays never reach it: they miss, as
/// they do in every other backend. Each component is compared on its own: a NaN component fails
/// its comparison (a maximum over the components would skip it, as `f32::max` ignores NaN).
#[inline(always)]
fn embree_valid(ray: &Ray) -> bool {
    let large = glam::Vec3::splat(FLT_LARGE);
    ray.o.abs().cmple(large).all()
        && ray.d.abs().cmple(large).all()
        && !ray.tnear.is_nan()
        && !ray.tfar.is_nan()
}

/// The lanes `active` whose rays Embree accepts ([`embree_valid`] of each lane), as lane
/// comparisons with no branch, so that they vectorize.
#[inline(always)]
fn valid_lanes<const W: usize>(rays: &RayLanes<W>, active: &[bool; W]) -> [bool; W] {
    let large = F32s::splat(FLT_LARGE);
    let small = |v: &[f32; W]| F32s(*v).abs().le(large);
    let (o, d) = (&rays.o, &rays.d);
    let finite = small(&o[0]) & small(&o[1]) & small(&o[2]);
    let finite = finite & small(&d[0]) & small(&d[1]) & small(&d[2]);
    // A NaN is the one value not equal to itself.
    let (tnear, tfar) = (F32s(rays.tnear), F32s(rays.tfar));
    let ranges = tnear.eq(tnear) & tfar.eq(tfar);
    (Mask::from_bools(*active) & finite & ranges).bools()
}

/// A valid ray with an empty range, in place of an invalid one in a packet: Embree misses it.
const EMPTY_RAY: Ray = Ray {
    o: glam::Vec3::ZERO,
    d: glam::Vec3::Z,
    tnear: 1.0,
    tfar: 0.0,
};

/// `rays` with every invalid ray replaced by [`EMPTY_RAY`], borrowed when all are valid.
fn valid_rays(rays: &[Ray]) -> std::borrow::Cow<'_, [Ray]> {
    if rays.iter().all(embree_valid) {
        std::borrow::Cow::Borrowed(rays)
    } else {
        rays.iter()
            .map(|r| if embree_valid(r) { *r } else { EMPTY_RAY })
            .collect()
    }
}

/// A packet query through Embree from lanes: each active lane whose ray Embree accepts
/// ([`embree_valid`]) is written into the packet and marked valid, the others stay inactive and
/// miss, as [`Tracer::intersect`] makes them miss; the hits are read back with the renderer's ids.
macro_rules! packet_query {
    ($t:expr, $rays:expr, $active:expr, $hits:expr, $coherent:expr, $packet:ident, $valid:ident, $f:ident) => {{
        let (rays, hits) = ($rays, $hits);
        let mut p = rtc::$packet::default();
        let on = valid_lanes(rays, $active);
        p.set_rays(&rays.o, &rays.d, (&rays.tnear, &rays.tfar), &on);
        $t.scene
            .$f(&mut p, &rtc::$valid::from_active(&on), $coherent);
        for (l, &on) in on.iter().enumerate() {
            hits.set(l, if on { p.hit(l).map(renderer_ids) } else { None });
        }
    }};
}

/// An occlusion packet query through Embree from lanes, as [`packet_query`].
macro_rules! occluded_query {
    ($t:expr, $rays:expr, $active:expr, $out:expr, $coherent:expr, $packet:ident, $valid:ident, $f:ident) => {{
        let (rays, out) = ($rays, $out);
        let mut p = rtc::$packet::default();
        let on = valid_lanes(rays, $active);
        p.set_rays(&rays.o, &rays.d, (&rays.tnear, &rays.tfar), &on);
        $t.scene
            .$f(&mut p, &rtc::$valid::from_active(&on), $coherent);
        for (l, &on) in on.iter().enumerate() {
            out[l] = on && p.occluded(l);
        }
    }};
}

/// The packet queries, inlined into the lane code that calls them ([`Tracer::as_embree`]):
/// the packet is filled from the lanes and read back into them in the caller's instruction set.
impl EmbreeTracer {
    #[inline(always)]
    pub fn intersect_packet8_inline(
        &self,
        rays: &RayLanes<8>,
        active: &[bool; 8],
        hits: &mut HitLanes<8>,
        coherent: bool,
    ) {
        packet_query!(
            self,
            rays,
            active,
            hits,
            coherent,
            RayHitPacket8,
            Valid8,
            intersect_packet8
        );
    }

    #[inline(always)]
    pub fn intersect_packet16_inline(
        &self,
        rays: &RayLanes<16>,
        active: &[bool; 16],
        hits: &mut HitLanes<16>,
        coherent: bool,
    ) {
        packet_query!(
            self,
            rays,
            active,
            hits,
            coherent,
            RayHitPacket16,
            Valid16,
            intersect_packet16
        );
    }

    #[inline(always)]
    pub fn occluded_packet8_inline(
        &self,
        rays: &RayLanes<8>,
        active: &[bool; 8],
        occluded: &mut [bool; 8],
        coherent: bool,
    ) {
        occluded_query!(
            self,
            rays,
            active,
            occluded,
            coherent,
            RayPacket8,
            Valid8,
            occluded_packet8
        );
    }

    #[inline(always)]
    pub fn occluded_packet16_inline(
        &self,
        rays: &RayLanes<16>,
        active: &[bool; 16],
        occluded: &mut [bool; 16],
        coherent: bool,
    ) {
        occluded_query!(
            self,
            rays,
            active,
            occluded,
            coherent,
            RayPacket16,
            Valid16,
            occluded_packet16
        );
    }
}

impl Tracer for EmbreeTracer {
    #[inline]
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if !embree_valid(ray) {
            return None;
        }
        self.scene.intersect(ray).map(renderer_ids)
    }

    #[inline]
    fn occluded(&self, ray: &Ray) -> bool {
        embree_valid(ray) && self.scene.occluded(ray)
    }

    fn intersect_batch(&self, rays: &[Ray], hits: &mut [Option<Hit>], coherent: bool) {
        self.scene
            .intersect_batch(&valid_rays(rays), hits, coherent);
        for h in hits.iter_mut() {
            *h = h.map(renderer_ids);
        }
    }

    fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool], coherent: bool) {
        self.scene
            .occluded_batch(&valid_rays(rays), occluded, coherent)
    }

    fn intersect_packet8(
        &self,
        rays: &RayLanes<8>,
        active: &[bool; 8],
        hits: &mut HitLanes<8>,
        coherent: bool,
    ) {
        self.intersect_packet8_inline(rays, active, hits, coherent);
    }

    fn intersect_packet16(
        &self,
        rays: &RayLanes<16>,
        active: &[bool; 16],
        hits: &mut HitLanes<16>,
        coherent: bool,
    ) {
        self.intersect_packet16_inline(rays, active, hits, coherent);
    }

    fn occluded_packet8(
        &self,
        rays: &RayLanes<8>,
        active: &[bool; 8],
        occluded: &mut [bool; 8],
        coherent: bool,
    ) {
        self.occluded_packet8_inline(rays, active, occluded, coherent);
    }

    fn occluded_packet16(
        &self,
        rays: &RayLanes<16>,
        active: &[bool; 16],
        occluded: &mut [bool; 16],
        coherent: bool,
    ) {
        self.occluded_packet16_inline(rays, active, occluded, coherent);
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(EmbreeTracer::memory_bytes(self))
    }

    fn as_embree(&self) -> Option<&EmbreeTracer> {
        Some(self)
    }

    fn name(&self) -> String {
        format!("embree {}", rtc::version())
    }
}
