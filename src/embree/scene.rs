//! Scenes: a builder that attaches triangle meshes Embree reads in place (shared buffers), and
//! the committed, query-only [`Scene`] that answers closest-hit and occlusion queries, one ray at
//! a time or in packets of 8 or 16 rays.

use super::device::Device;
use super::error::Error;
use super::packet::{RayHitPacket16, RayHitPacket8, RayPacket16, RayPacket8, Valid16, Valid8};
use crate::geometry::{Hit, Ray, TriangleMesh};
use embree_sys as sys;
use glam::{Affine3A, Vec3};
use std::sync::Arc;

/// Embree's BVH build quality.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BuildQuality {
    Low,
    #[default]
    Medium,
    High,
}

impl std::str::FromStr for BuildQuality {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "low" => Ok(Self::Low),
            "medium" => Ok(Self::Medium),
            "high" => Ok(Self::High),
            _ => Err(format!(
                "unknown build quality {s:?} (expected low, medium or high)"
            )),
        }
    }
}

/// Embree's scene flags that matter for a static scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneFlags {
    /// `RTC_SCENE_FLAG_COMPACT`: smaller BVH, a little slower to trace.
    pub compact: bool,
    /// `RTC_SCENE_FLAG_ROBUST`: avoid optimizations that reduce arithmetic accuracy.
    pub robust: bool,
}

/// Triangle data Embree can read in place: positions padded so a 16-byte load at the last vertex
/// stays inside the allocation, and index triples. The owner is kept alive by the scene.
pub trait TriangleSource: Send + Sync + 'static {
    /// `vertex_count() + 1` positions or more; the extra ones are padding only.
    fn vertices_padded(&self) -> &[Vec3];
    fn vertex_count(&self) -> usize;
    fn triangles(&self) -> &[[u32; 3]];
}

impl TriangleSource for TriangleMesh {
    fn vertices_padded(&self) -> &[Vec3] {
        self.positions_padded()
    }
    fn vertex_count(&self) -> usize {
        TriangleMesh::vertex_count(self)
    }
    fn triangles(&self) -> &[[u32; 3]] {
        self.indices()
    }
}

/// Releases an Embree handle on early error paths and on drop.
struct SceneHandle(sys::RTCScene);

impl Drop for SceneHandle {
    fn drop(&mut self) {
        // SAFETY: the handle came from rtcNewScene and is owned only by this guard.
        unsafe { sys::rtcReleaseScene(self.0) };
    }
}

struct GeometryHandle(sys::RTCGeometry);

impl Drop for GeometryHandle {
    fn drop(&mut self) {
        // SAFETY: the handle came from rtcNewGeometry and is owned only by this guard (a scene
        // that attached it holds its own reference).
        unsafe { sys::rtcReleaseGeometry(self.0) };
    }
}

/// Collects meshes, then commits them into a [`Scene`]. Embree's rule: building and committing
/// are sequential, so the builder is neither `Clone` nor shared.
///
/// Field order is drop order: the scene is released before the buffers it reads, and both
/// before the device, whose callbacks (memory monitor, errors) Embree calls while releasing.
pub struct SceneBuilder {
    handle: SceneHandle,
    /// Also each geometry's: at `Low` Embree 3 builds a two-level BVH whose per-mesh builder
    /// follows the geometry's quality (Morton at `Low`, SAH otherwise).
    quality: sys::RTCBuildQuality,
    flags: SceneFlags,
    sources: Vec<Arc<dyn TriangleSource>>,
    /// Committed scenes that instance geometries of this one refer to.
    children: Vec<Arc<Scene>>,
    device: Device,
}

/// The largest geometry id the wrapper hands to `rtcAttachGeometryByID` (below Embree's
/// `RTC_INVALID_GEOMETRY_ID`).
pub const MAX_GEOMETRY_ID: u32 = u32::MAX - 1;

fn check_id(id: u32) -> Result<(), Error> {
    if id > MAX_GEOMETRY_ID {
        return Err(Error::InvalidMesh(format!(
            "geometry id {id} is Embree's invalid id"
        )));
    }
    Ok(())
}

/// `to_world` as RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR: the three columns of the linear part, then
/// the translation.
fn column_major_3x4(m: &Affine3A) -> [f32; 12] {
    let c = [
        m.matrix3.x_axis,
        m.matrix3.y_axis,
        m.matrix3.z_axis,
        m.translation,
    ];
    let mut out = [0.0; 12];
    for (k, col) in c.iter().enumerate() {
        out[3 * k..3 * k + 3].copy_from_slice(&col.to_array());
    }
    out
}

impl SceneBuilder {
    pub fn new(device: &Device) -> Result<Self, Error> {
        Self::with_options(device, BuildQuality::default(), SceneFlags::default())
    }

    pub fn with_options(
        device: &Device,
        quality: BuildQuality,
        flags: SceneFlags,
    ) -> Result<Self, Error> {
        // SAFETY: the device is alive (we hold a clone for the scene's lifetime).
        let raw = unsafe { sys::rtcNewScene(device.raw()) };
        device.check("rtcNewScene")?;
        if raw.is_null() {
            return Err(Error::InvalidMesh("rtcNewScene returned no scene".into()));
        }
        let handle = SceneHandle(raw);
        let quality = match quality {
            BuildQuality::Low => sys::RTCBuildQuality::RTC_BUILD_QUALITY_LOW,
            BuildQuality::Medium => sys::RTCBuildQuality::RTC_BUILD_QUALITY_MEDIUM,
            BuildQuality::High => sys::RTCBuildQuality::RTC_BUILD_QUALITY_HIGH,
        };
        let mut raw_flags = sys::RTCSceneFlags::RTC_SCENE_FLAG_NONE;
        if flags.compact {
            raw_flags |= sys::RTCSceneFlags::RTC_SCENE_FLAG_COMPACT;
        }
        if flags.robust {
            raw_flags |= sys::RTCSceneFlags::RTC_SCENE_FLAG_ROBUST;
        }
        // SAFETY: `raw` is a live scene not yet committed.
        unsafe {
            sys::rtcSetSceneBuildQuality(raw, quality);
            sys::rtcSetSceneFlags(raw, raw_flags);
        }
        device.check("scene options")?;
        Ok(Self {
            device: device.clone(),
            handle,
            quality,
            flags,
            sources: Vec::new(),
            children: Vec::new(),
        })
    }

    /// Attaches a triangle mesh that Embree reads in place (no copy); returns its geometry id.
    pub fn attach_triangles<T: TriangleSource>(&mut self, mesh: Arc<T>) -> Result<u32, Error> {
        let geometry = self.triangle_geometry(&*mesh)?;
        // SAFETY: scene and geometry are alive; the scene takes its own reference.
        let id = unsafe { sys::rtcAttachGeometry(self.handle.0, geometry.0) };
        self.device.check("rtcAttachGeometry")?;
        self.sources.push(mesh);
        Ok(id)
    }

    /// Attaches a triangle mesh as [`SceneBuilder::attach_triangles`] does, under the geometry id
    /// `id` (`rtcAttachGeometryByID`); an id already taken is an Embree error.
    pub fn attach_triangles_with_id<T: TriangleSource>(
        &mut self,
        mesh: Arc<T>,
        id: u32,
    ) -> Result<(), Error> {
        check_id(id)?;
        let geometry = self.triangle_geometry(&*mesh)?;
        // SAFETY: scene and geometry are alive; the scene takes its own reference.
        unsafe { sys::rtcAttachGeometryByID(self.handle.0, geometry.0, id) };
        self.device.check("rtcAttachGeometryByID")?;
        self.sources.push(mesh);
        Ok(())
    }

    /// Attaches an instance of the committed scene `child` (built on the same device) under the
    /// geometry id `id`, placed by the object-to-world map `to_world` (Embree's
    /// `RTC_GEOMETRY_TYPE_INSTANCE`, given as a 3×4 column-major matrix). A hit on it reports
    /// `inst_id` = `id` and the child's own geometry and primitive ids; its `ng` is in the child's
    /// space, its `t` in the world ray's units. The transform must be finite and invertible.
    ///
    /// The child is shared, not copied: every instance of it reads the same BVH and buffers.
    pub fn attach_instance(
        &mut self,
        child: &Arc<Scene>,
        to_world: &Affine3A,
        id: u32,
    ) -> Result<(), Error> {
        check_id(id)?;
        if !child.device.same(&self.device) {
            return Err(Error::InvalidInstance(
                "the instanced scene was built on another device".into(),
            ));
        }
        let xfm = column_major_3x4(to_world);
        let det = to_world.matrix3.determinant();
        if !(xfm.iter().all(|x| x.is_finite()) && det.is_finite() && det != 0.0) {
            return Err(Error::InvalidInstance(format!(
                "the transform {xfm:?} is not finite and invertible (determinant {det})"
            )));
        }
        let device = &self.device;
        // SAFETY: the device is alive.
        let raw = unsafe {
            sys::rtcNewGeometry(
                device.raw(),
                sys::RTCGeometryType::RTC_GEOMETRY_TYPE_INSTANCE,
            )
        };
        device.check("rtcNewGeometry (instance)")?;
        if raw.is_null() {
            return Err(Error::InvalidInstance(
                "rtcNewGeometry returned no instance geometry".into(),
            ));
        }
        let geometry = GeometryHandle(raw);
        // SAFETY: `raw` is a live instance geometry not yet committed; the child scene is
        // committed (a `Scene` exists only after commit) and kept alive by `self.children` (then
        // by the committed parent) for as long as the instance may be traversed; `xfm` holds the
        // 12 floats that RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR reads and outlives the call (Embree
        // copies it).
        unsafe {
            sys::rtcSetGeometryInstancedScene(raw, child.handle.0);
            sys::rtcSetGeometryTransform(
                raw,
                0,
                sys::RTCFormat::RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR,
                xfm.as_ptr().cast(),
            );
            sys::rtcCommitGeometry(raw);
        }
        device.check("instance geometry")?;
        // SAFETY: scene and geometry are alive; the scene takes its own reference.
        unsafe { sys::rtcAttachGeometryByID(self.handle.0, geometry.0, id) };
        device.check("rtcAttachGeometryByID (instance)")?;
        self.children.push(Arc::clone(child));
        Ok(())
    }

    /// A committed triangle geometry over `mesh`'s arrays (not attached yet). The caller keeps the
    /// mesh alive for as long as the scene it is attached to.
    fn triangle_geometry<T: TriangleSource>(&self, mesh: &T) -> Result<GeometryHandle, Error> {
        let vertices = mesh.vertices_padded();
        let count = mesh.vertex_count();
        let triangles = mesh.triangles();
        if vertices.len() <= count {
            return Err(Error::InvalidMesh(format!(
                "{count} vertices need at least one padding vertex, got {} positions",
                vertices.len()
            )));
        }
        if let Some(bad) = triangles.iter().flatten().find(|&&i| i as usize >= count) {
            return Err(Error::InvalidMesh(format!(
                "index {bad} out of range for {count} vertices"
            )));
        }
        let device = &self.device;
        // SAFETY: the device is alive.
        let raw = unsafe {
            sys::rtcNewGeometry(
                device.raw(),
                sys::RTCGeometryType::RTC_GEOMETRY_TYPE_TRIANGLE,
            )
        };
        device.check("rtcNewGeometry")?;
        if raw.is_null() {
            return Err(Error::InvalidMesh(
                "rtcNewGeometry returned no geometry".into(),
            ));
        }
        let geometry = GeometryHandle(raw);
        // SAFETY: `raw` is a live geometry not yet committed.
        unsafe { sys::rtcSetGeometryBuildQuality(raw, self.quality) };
        device.check("geometry build quality")?;
        // SAFETY: both buffers live in `mesh`, which the caller keeps alive (in `self.sources`,
        // then the Scene) for as long as Embree may read them; the vertex array holds a padding
        // vertex past the last one Embree is told about, so its 16-byte loads stay in bounds;
        // strides and offsets are 4-byte aligned as Embree requires.
        unsafe {
            sys::rtcSetSharedGeometryBuffer(
                raw,
                sys::RTCBufferType::RTC_BUFFER_TYPE_VERTEX,
                0,
                sys::RTCFormat::RTC_FORMAT_FLOAT3,
                vertices.as_ptr().cast(),
                0,
                std::mem::size_of::<Vec3>(),
                count,
            );
            sys::rtcSetSharedGeometryBuffer(
                raw,
                sys::RTCBufferType::RTC_BUFFER_TYPE_INDEX,
                0,
                sys::RTCFormat::RTC_FORMAT_UINT3,
                triangles.as_ptr().cast(),
                0,
                std::mem::size_of::<[u32; 3]>(),
                triangles.len(),
            );
            sys::rtcCommitGeometry(raw);
        }
        device.check("triangle geometry")?;
        Ok(geometry)
    }

    /// Builds the BVH. The returned scene can only be queried.
    pub fn commit(self) -> Result<Scene, Error> {
        // SAFETY: the scene is alive and all attached buffers are kept alive by `sources`.
        unsafe { sys::rtcCommitScene(self.handle.0) };
        self.device.check("rtcCommitScene")?;
        let mut bounds = sys::RTCBounds::default();
        // SAFETY: committed scene; `bounds` is a valid out pointer.
        unsafe { sys::rtcGetSceneBounds(self.handle.0, &mut bounds) };
        let compact_and_robust = (self.flags.compact && self.flags.robust)
            || self.children.iter().any(|c| c.compact_and_robust);
        let narrow = if compact_and_robust {
            Some(NARROW_COMPACT_ROBUST)
        } else if !self.children.is_empty() {
            Some(NARROW_INSTANCES)
        } else {
            None
        };
        let wide16 = self.device.native_ray16() && narrow.is_none();
        Ok(Scene {
            packet_width: if wide16 { 16 } else { 8 },
            packet16: wide16,
            narrow,
            compact_and_robust,
            device: self.device,
            handle: self.handle,
            _sources: self.sources,
            _children: self.children,
            bounds: (
                Vec3::new(bounds.lower_x, bounds.lower_y, bounds.lower_z),
                Vec3::new(bounds.upper_x, bounds.upper_y, bounds.upper_z),
            ),
        })
    }
}

/// A committed Embree scene: query-only, `Send + Sync`. Field order is drop order (see
/// [`SceneBuilder`]): scene, then buffers, then device.
pub struct Scene {
    handle: SceneHandle,
    _sources: Vec<Arc<dyn TriangleSource>>,
    /// Instanced scenes, released after this one.
    _children: Vec<Arc<Scene>>,
    device: Device,
    bounds: (Vec3, Vec3),
    /// Rays per packet of the batched queries: 8 or 16.
    packet_width: usize,
    /// Whether 16-wide packets may be used (see the note below).
    packet16: bool,
    /// Why 16-wide packets are refused on this scene, if they are.
    narrow: Option<&'static str>,
    /// Whether this scene or a scene it instances is both compact and robust.
    compact_and_robust: bool,
}

// Whether a scene may trace 16-wide packets (decided in `SceneBuilder::commit`): Embree must
// support them natively, and the scene must be neither of these two kinds, where Embree 3.13.5's
// `rtcOccluded16` was measured never to return (with AVX-512), so they use 8-wide packets:
//
// - compact and robust (`RTC_SCENE_FLAG_COMPACT | RTC_SCENE_FLAG_ROBUST`), or instancing such a
//   scene: at every build quality, on the Cornell box as on 10^7 triangles; `rtcOccluded8`,
//   `rtcIntersect16` and either flag alone are fine;
// - holding instances: 25 rotated and scaled instances of a 2·10^4-triangle sphere rendered at
//   128x128 by two threads (robust or not) hung in `rtcOccluded16` on both threads; the same
//   render on one thread, or with 8-wide packets, returned, and so did random segments traced
//   from two threads. The cause is not known; 8-wide packets are the measured safe choice (also
//   applied with Embree 4, where it was not measured).

/// Why [`Scene::set_packet_width`] refuses 16 on a compact and robust scene.
const NARROW_COMPACT_ROBUST: &str = "packet width 16 on a compact and robust scene (Embree's \
    rtcOccluded16 does not return on such scenes, measured with 3.13.5; 8 works)";
/// Why it refuses 16 on a scene of instances.
const NARROW_INSTANCES: &str = "packet width 16 on a scene of instances (Embree's rtcOccluded16 \
    did not return on such a scene traced by two threads, measured with 3.13.5; 8 works)";

// SAFETY: a committed Embree scene may be queried from any number of threads at once (Embree's
// documented contract); this type exposes no mutation after commit.
unsafe impl Send for Scene {}
// SAFETY: as above.
unsafe impl Sync for Scene {}

fn to_hit(hit: &sys::RTCHit, t: f32) -> Option<Hit> {
    (hit.geomID != sys::LUMIERE_RTC_INVALID_GEOMETRY_ID).then(|| Hit {
        t,
        u: hit.u,
        v: hit.v,
        geom_id: hit.geomID,
        prim_id: hit.primID,
        inst_id: hit.instID[0],
        ng: Vec3::new(hit.Ng_x, hit.Ng_y, hit.Ng_z),
    })
}

fn to_rtc_ray(ray: &Ray) -> sys::RTCRay {
    sys::RTCRay {
        org_x: ray.o.x,
        org_y: ray.o.y,
        org_z: ray.o.z,
        tnear: ray.tnear,
        dir_x: ray.d.x,
        dir_y: ray.d.y,
        dir_z: ray.d.z,
        time: 0.0,
        tfar: ray.tfar,
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}

fn empty_hit() -> sys::RTCHit {
    sys::RTCHit {
        geomID: sys::LUMIERE_RTC_INVALID_GEOMETRY_ID,
        primID: sys::LUMIERE_RTC_INVALID_GEOMETRY_ID,
        instID: [sys::LUMIERE_RTC_INVALID_GEOMETRY_ID; 1],
        ..Default::default()
    }
}

macro_rules! valid_first {
    ($ty:ident, $w:expr, $n:expr) => {
        $ty::first($n)
    };
}

macro_rules! fill_packet {
    ($p:expr, $lane:expr, $ray:expr) => {{
        let (p, i, r) = (&mut $p, $lane, $ray);
        p.org_x[i] = r.o.x;
        p.org_y[i] = r.o.y;
        p.org_z[i] = r.o.z;
        p.tnear[i] = r.tnear;
        p.dir_x[i] = r.d.x;
        p.dir_y[i] = r.d.y;
        p.dir_z[i] = r.d.z;
        p.time[i] = 0.0;
        p.tfar[i] = r.tfar;
        p.mask[i] = u32::MAX;
        p.id[i] = i as u32;
        p.flags[i] = 0;
    }};
}

/// Traces `$rays` in packets of `$w` through `call::$f`, writing each lane's hit.
macro_rules! intersect_packets {
    ($scene:expr, $rays:expr, $hits:expr, $coherent:expr, $w:expr, $ty:ident, $valid:ident, $f:ident) => {
        for (rays, hits) in $rays.chunks($w).zip($hits.chunks_mut($w)) {
            let mut p = sys::$ty::default();
            for (i, r) in rays.iter().enumerate() {
                fill_packet!(p.ray, i, r);
            }
            p.hit.geomID = [sys::LUMIERE_RTC_INVALID_GEOMETRY_ID; $w];
            p.hit.primID = [sys::LUMIERE_RTC_INVALID_GEOMETRY_ID; $w];
            p.hit.instID[0] = [sys::LUMIERE_RTC_INVALID_GEOMETRY_ID; $w];
            let valid = valid_first!($valid, $w, rays.len());
            // SAFETY: committed scene; `valid` has the alignment the packet call requires;
            // inactive lanes are ignored.
            unsafe { call::$f(&valid.0, $scene.handle.0, &mut p, $coherent) };
            for (i, h) in hits.iter_mut().enumerate() {
                *h = (p.hit.geomID[i] != sys::LUMIERE_RTC_INVALID_GEOMETRY_ID).then(|| Hit {
                    t: p.ray.tfar[i],
                    u: p.hit.u[i],
                    v: p.hit.v[i],
                    geom_id: p.hit.geomID[i],
                    prim_id: p.hit.primID[i],
                    inst_id: p.hit.instID[0][i],
                    ng: Vec3::new(p.hit.Ng_x[i], p.hit.Ng_y[i], p.hit.Ng_z[i]),
                });
            }
        }
    };
}

/// Occlusion of `$rays` in packets of `$w` through `call::$f`.
macro_rules! occluded_packets {
    ($scene:expr, $rays:expr, $out:expr, $coherent:expr, $w:expr, $ty:ident, $valid:ident, $f:ident) => {
        for (rays, out) in $rays.chunks($w).zip($out.chunks_mut($w)) {
            let mut p = sys::$ty::default();
            for (i, r) in rays.iter().enumerate() {
                fill_packet!(p, i, r);
            }
            let valid = valid_first!($valid, $w, rays.len());
            // SAFETY: committed scene; `valid` has the alignment the packet call requires;
            // inactive lanes are ignored.
            unsafe { call::$f(&valid.0, $scene.handle.0, &mut p, $coherent) };
            for (i, o) in out.iter_mut().enumerate() {
                // Embree sets tfar to -inf when the ray is occluded.
                *o = p.tfar[i] == f32::NEG_INFINITY;
            }
        }
    };
}

/// The Embree 3 call forms: every query takes an `RTCIntersectContext`.
#[cfg(not(embree4))]
mod call {
    use super::sys;

    fn context(coherent: bool) -> sys::RTCIntersectContext {
        let mut ctx = sys::RTCIntersectContext {
            flags: sys::RTCIntersectContextFlags::RTC_INTERSECT_CONTEXT_FLAG_NONE,
            filter: None,
            instID: [0; 1],
        };
        // SAFETY: the shim initializes every field of the context as the header's inline does.
        unsafe { sys::lumiere_rtcInitIntersectContext(&mut ctx) };
        if coherent {
            ctx.flags = sys::RTCIntersectContextFlags::RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        }
        ctx
    }

    /// # Safety
    /// `scene` must be a committed scene.
    pub unsafe fn intersect1(scene: sys::RTCScene, rh: &mut sys::RTCRayHit) {
        let mut ctx = context(false);
        // SAFETY: caller guarantees a committed scene; ctx and rh are valid for the call.
        unsafe { sys::rtcIntersect1(scene, &mut ctx, rh) }
    }

    /// # Safety
    /// `scene` must be a committed scene.
    pub unsafe fn occluded1(scene: sys::RTCScene, r: &mut sys::RTCRay) {
        let mut ctx = context(false);
        // SAFETY: as above.
        unsafe { sys::rtcOccluded1(scene, &mut ctx, r) }
    }

    /// # Safety
    /// `scene` must be committed; `valid` 32-byte aligned.
    pub unsafe fn intersect8(
        valid: &[i32; 8],
        scene: sys::RTCScene,
        rh: &mut sys::RTCRayHit8,
        coherent: bool,
    ) {
        let mut ctx = context(coherent);
        // SAFETY: as above; RTCRayHit8 is 32-byte aligned by its bindgen repr.
        unsafe { sys::rtcIntersect8(valid.as_ptr(), scene, &mut ctx, rh) }
    }

    /// # Safety
    /// `scene` must be committed; `valid` 32-byte aligned.
    pub unsafe fn occluded8(
        valid: &[i32; 8],
        scene: sys::RTCScene,
        r: &mut sys::RTCRay8,
        coherent: bool,
    ) {
        let mut ctx = context(coherent);
        // SAFETY: as above.
        unsafe { sys::rtcOccluded8(valid.as_ptr(), scene, &mut ctx, r) }
    }

    /// # Safety
    /// `scene` must be committed; `valid` 64-byte aligned.
    pub unsafe fn intersect16(
        valid: &[i32; 16],
        scene: sys::RTCScene,
        rh: &mut sys::RTCRayHit16,
        coherent: bool,
    ) {
        let mut ctx = context(coherent);
        // SAFETY: as above; RTCRayHit16 is 64-byte aligned by its bindgen repr.
        unsafe { sys::rtcIntersect16(valid.as_ptr(), scene, &mut ctx, rh) }
    }

    /// # Safety
    /// `scene` must be committed; `valid` 64-byte aligned.
    pub unsafe fn occluded16(
        valid: &[i32; 16],
        scene: sys::RTCScene,
        r: &mut sys::RTCRay16,
        coherent: bool,
    ) {
        let mut ctx = context(coherent);
        // SAFETY: as above.
        unsafe { sys::rtcOccluded16(valid.as_ptr(), scene, &mut ctx, r) }
    }
}

/// The Embree 4 call forms: optional `RTCIntersectArguments` / `RTCOccludedArguments`.
#[cfg(embree4)]
mod call {
    use super::sys;

    fn intersect_args(coherent: bool) -> sys::RTCIntersectArguments {
        let mut args = sys::RTCIntersectArguments::default();
        // SAFETY: the shim initializes every field as the header's inline does.
        unsafe { sys::lumiere_rtcInitIntersectArguments(&mut args) };
        if coherent {
            args.flags = sys::RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_COHERENT;
        }
        args
    }

    fn occluded_args(coherent: bool) -> sys::RTCOccludedArguments {
        let mut args = sys::RTCOccludedArguments::default();
        // SAFETY: as above.
        unsafe { sys::lumiere_rtcInitOccludedArguments(&mut args) };
        if coherent {
            args.flags = sys::RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_COHERENT;
        }
        args
    }

    /// # Safety
    /// `scene` must be a committed scene.
    pub unsafe fn intersect1(scene: sys::RTCScene, rh: &mut sys::RTCRayHit) {
        let mut args = intersect_args(false);
        // SAFETY: caller guarantees a committed scene; args and rh are valid for the call.
        unsafe { sys::rtcIntersect1(scene, rh, &mut args) }
    }

    /// # Safety
    /// `scene` must be a committed scene.
    pub unsafe fn occluded1(scene: sys::RTCScene, r: &mut sys::RTCRay) {
        let mut args = occluded_args(false);
        // SAFETY: as above.
        unsafe { sys::rtcOccluded1(scene, r, &mut args) }
    }

    /// # Safety
    /// `scene` must be committed; `valid` 32-byte aligned.
    pub unsafe fn intersect8(
        valid: &[i32; 8],
        scene: sys::RTCScene,
        rh: &mut sys::RTCRayHit8,
        coherent: bool,
    ) {
        let mut args = intersect_args(coherent);
        // SAFETY: as above; RTCRayHit8 is 32-byte aligned by its bindgen repr.
        unsafe { sys::rtcIntersect8(valid.as_ptr(), scene, rh, &mut args) }
    }

    /// # Safety
    /// `scene` must be committed; `valid` 32-byte aligned.
    pub unsafe fn occluded8(
        valid: &[i32; 8],
        scene: sys::RTCScene,
        r: &mut sys::RTCRay8,
        coherent: bool,
    ) {
        let mut args = occluded_args(coherent);
        // SAFETY: as above.
        unsafe { sys::rtcOccluded8(valid.as_ptr(), scene, r, &mut args) }
    }

    /// # Safety
    /// `scene` must be committed; `valid` 64-byte aligned.
    pub unsafe fn intersect16(
        valid: &[i32; 16],
        scene: sys::RTCScene,
        rh: &mut sys::RTCRayHit16,
        coherent: bool,
    ) {
        let mut args = intersect_args(coherent);
        // SAFETY: as above; RTCRayHit16 is 64-byte aligned by its bindgen repr.
        unsafe { sys::rtcIntersect16(valid.as_ptr(), scene, rh, &mut args) }
    }

    /// # Safety
    /// `scene` must be committed; `valid` 64-byte aligned.
    pub unsafe fn occluded16(
        valid: &[i32; 16],
        scene: sys::RTCScene,
        r: &mut sys::RTCRay16,
        coherent: bool,
    ) {
        let mut args = occluded_args(coherent);
        // SAFETY: as above.
        unsafe { sys::rtcOccluded16(valid.as_ptr(), scene, r, &mut args) }
    }
}

impl Scene {
    /// The device this scene was built on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Axis-aligned bounds of everything attached.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.bounds
    }

    /// The closest hit along `ray` within `[tnear, tfar]`, if any.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let mut rh = sys::RTCRayHit {
            ray: to_rtc_ray(ray),
            hit: empty_hit(),
        };
        // SAFETY: the scene is committed (Scene exists only after commit); rh is a valid local.
        unsafe { call::intersect1(self.handle.0, &mut rh) };
        to_hit(&rh.hit, rh.ray.tfar)
    }

    /// Whether anything blocks `ray` within `[tnear, tfar]`: the visibility V(p, s) = 1 − occluded.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        let mut r = to_rtc_ray(ray);
        // SAFETY: committed scene; r is a valid local.
        unsafe { call::occluded1(self.handle.0, &mut r) };
        // Embree sets tfar to -inf when the ray is occluded.
        r.tfar == f32::NEG_INFINITY
    }

    /// Closest hits for many rays, traced in packets of [`Scene::packet_width`]. `coherent`
    /// tells Embree the rays of a packet are similar (camera rays of a tile).
    pub fn intersect_batch(&self, rays: &[Ray], hits: &mut [Option<Hit>], coherent: bool) {
        assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
        if self.packet_width == 16 {
            intersect_packets!(
                self,
                rays,
                hits,
                coherent,
                16,
                RTCRayHit16,
                Valid16,
                intersect16
            );
        } else {
            intersect_packets!(self, rays, hits, coherent, 8, RTCRayHit8, Valid8, intersect8);
        }
    }

    /// Occlusion for many rays, traced in packets of [`Scene::packet_width`].
    pub fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool], coherent: bool) {
        assert_eq!(rays.len(), occluded.len(), "one answer slot per ray");
        if self.packet_width == 16 {
            occluded_packets!(self, rays, occluded, coherent, 16, RTCRay16, Valid16, occluded16);
        } else {
            occluded_packets!(self, rays, occluded, coherent, 8, RTCRay8, Valid8, occluded8);
        }
    }

    /// The closest hits of the active lanes of `p` (`valid`), through `rtcIntersect8`.
    /// `coherent` sets Embree's COHERENT flag (camera rays), else INCOHERENT.
    #[inline]
    pub fn intersect_packet8(&self, p: &mut RayHitPacket8, valid: &Valid8, coherent: bool) {
        if valid.is_empty() {
            return;
        }
        // SAFETY: committed scene; `Valid8` and `RTCRayHit8` are 32-byte aligned by their
        // representation; inactive lanes are ignored.
        unsafe { call::intersect8(&valid.0, self.handle.0, &mut p.0, coherent) };
    }

    /// Occlusion of the active lanes of `p` (`valid`), through `rtcOccluded8`.
    #[inline]
    pub fn occluded_packet8(&self, p: &mut RayPacket8, valid: &Valid8, coherent: bool) {
        if valid.is_empty() {
            return;
        }
        // SAFETY: committed scene; `Valid8` and `RTCRay8` are 32-byte aligned by their
        // representation; inactive lanes are ignored.
        unsafe { call::occluded8(&valid.0, self.handle.0, &mut p.0, coherent) };
    }

    /// Whether [`Scene::intersect_packet16`] and [`Scene::occluded_packet16`] use Embree's
    /// 16-wide kernels on this scene ([`Scene::packet_width`] is 16); where they do not, they
    /// trace the lanes as two packets of 8.
    pub fn uses_packet16(&self) -> bool {
        self.packet_width == 16
    }

    /// The closest hits of the active lanes of `p` (`valid`), through `rtcIntersect16` where
    /// [`Scene::uses_packet16`], else as two packets of 8.
    #[inline]
    pub fn intersect_packet16(&self, p: &mut RayHitPacket16, valid: &Valid16, coherent: bool) {
        if valid.is_empty() {
            return;
        }
        if self.uses_packet16() {
            // SAFETY: committed scene; `Valid16` and `RTCRayHit16` are 64-byte aligned by
            // their representation; inactive lanes are ignored.
            unsafe { call::intersect16(&valid.0, self.handle.0, &mut p.0, coherent) };
            return;
        }
        for half in 0..2 {
            let mut q = RayHitPacket8::default();
            let lanes = 8 * half..8 * half + 8;
            let v = Valid8(std::array::from_fn(|l| valid.0[8 * half + l]));
            let r = &p.0.ray;
            for (l, k) in lanes.clone().enumerate() {
                let o = Vec3::new(r.org_x[k], r.org_y[k], r.org_z[k]);
                let d = Vec3::new(r.dir_x[k], r.dir_y[k], r.dir_z[k]);
                q.set_ray(l, o, d, r.tnear[k], r.tfar[k]);
            }
            self.intersect_packet8(&mut q, &v, coherent);
            for (l, k) in lanes.enumerate() {
                let (h, qh) = (&mut p.0.hit, &q.0.hit);
                p.0.ray.tfar[k] = q.0.ray.tfar[l];
                (h.u[k], h.v[k]) = (qh.u[l], qh.v[l]);
                (h.Ng_x[k], h.Ng_y[k], h.Ng_z[k]) = (qh.Ng_x[l], qh.Ng_y[l], qh.Ng_z[l]);
                (h.geomID[k], h.primID[k]) = (qh.geomID[l], qh.primID[l]);
                h.instID[0][k] = qh.instID[0][l];
            }
        }
    }

    /// Occlusion of the active lanes of `p` (`valid`), through `rtcOccluded16` where
    /// [`Scene::uses_packet16`], else as two packets of 8.
    #[inline]
    pub fn occluded_packet16(&self, p: &mut RayPacket16, valid: &Valid16, coherent: bool) {
        if valid.is_empty() {
            return;
        }
        if self.uses_packet16() {
            // SAFETY: committed scene; `Valid16` and `RTCRay16` are 64-byte aligned by their
            // representation; inactive lanes are ignored.
            unsafe { call::occluded16(&valid.0, self.handle.0, &mut p.0, coherent) };
            return;
        }
        for half in 0..2 {
            let mut q = RayPacket8::default();
            let lanes = 8 * half..8 * half + 8;
            let v = Valid8(std::array::from_fn(|l| valid.0[8 * half + l]));
            let r = &p.0;
            for (l, k) in lanes.clone().enumerate() {
                let o = Vec3::new(r.org_x[k], r.org_y[k], r.org_z[k]);
                let d = Vec3::new(r.dir_x[k], r.dir_y[k], r.dir_z[k]);
                q.set_ray(l, o, d, r.tnear[k], r.tfar[k]);
            }
            self.occluded_packet8(&mut q, &v, coherent);
            for (l, k) in lanes.enumerate() {
                p.0.tfar[k] = q.0.tfar[l];
            }
        }
    }

    /// Rays per packet of the batched queries: 16 where the CPU and this Embree trace 16-wide
    /// packets natively (AVX-512), else 8.
    pub fn packet_width(&self) -> usize {
        self.packet_width
    }

    /// Chooses the packet width of the batched queries: 8, or 16 where
    /// [`Device::native_ray16`] says Embree supports it and the scene is neither compact and
    /// robust nor a scene of instances (see the note on the type). Any other width is refused.
    pub fn set_packet_width(&mut self, width: usize) -> Result<(), Error> {
        match width {
            8 => {}
            16 if self.packet16 => {}
            16 if self.device.native_ray16() => {
                return Err(Error::Unsupported(
                    self.narrow.unwrap_or("packet width 16").into(),
                ))
            }
            _ => {
                return Err(Error::Unsupported(format!(
                    "packet width {width} (this Embree and CPU trace 8{})",
                    if self.device.native_ray16() {
                        " or 16"
                    } else {
                        ""
                    }
                )))
            }
        }
        self.packet_width = width;
        Ok(())
    }
}
