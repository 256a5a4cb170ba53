//! The loaded scene: meshes and their instances, materials, lights, bounds and warnings, with the
//! per-triangle lookups shading needs.
//!
//! A scene is a set of meshes, each stored once, placed by instances (pbrt-v4 §7.1.4); a mesh file
//! is one mesh placed once with the identity. Per-triangle data stays in the mesh: its material
//! indices (none stored for a mesh of one material), offset by the mesh's material base into
//! [`Scene::materials`]. Per instance there is a transform, an optional material override and the
//! range of its emitters. Only the emitters themselves are per (instance, triangle), in world
//! space, because light sampling needs their world corners, normal and area; they are sorted by
//! (instance, triangle), so a hit finds its emitter by a binary search of its instance's range
//! ([`Scene::emitter_index_at`]), with no per-triangle table whatever the mesh size.

use std::path::PathBuf;
use std::sync::Arc;

use glam::Vec3;

use super::light::{Emitter, PointLight};
use super::material::Material;
use super::SceneError;
use crate::geometry::{mesh_bounds, Instance, Instances, Transform, TriangleMesh};
use rayon::prelude::*;

/// [`InstanceShading::material`] of an instance that keeps its mesh's materials.
pub const NO_OVERRIDE: u32 = u32::MAX;

/// The warning of a scene without any light.
const NO_LIGHT_WARNING: &str =
    "the scene has no emitters (Ke, --emit) and no point lights: the image will be black";
/// The end of the warning about emissive triangles of zero area (after their count).
const ZERO_AREA_WARNING: &str = " emissive triangle(s) of zero area dropped from the lights";

/// Whether `warning` is one that assembling a scene gives about its lights (none at all, or
/// emitters of zero area). A scene of many meshes drops these from the scenes of its single
/// meshes and gives its own.
pub(crate) fn is_light_warning(warning: &str) -> bool {
    warning == NO_LIGHT_WARNING
        || warning
            .strip_suffix(ZERO_AREA_WARNING)
            .is_some_and(|n| n.parse::<usize>().is_ok())
}

/// A mesh handed to [`Scene::instanced`]: its material indices count from `material_base` in the
/// scene's material list.
#[derive(Clone, Debug)]
pub struct MeshPart {
    pub mesh: Arc<TriangleMesh>,
    pub material_base: u32,
}

/// A placement handed to [`Scene::instanced`]: which mesh, where, and optionally one material
/// (an index into the scene's materials) for all its triangles instead of the mesh's own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub mesh: u32,
    pub transform: Transform,
    pub material: Option<u32>,
}

/// An instance's shading data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InstanceShading {
    /// The material of all its triangles, or [`NO_OVERRIDE`].
    pub material: u32,
    /// Its emitters are `emitters[emitter_start..emitter_end]` of the scene, in triangle order.
    pub emitter_start: u32,
    pub emitter_end: u32,
}

/// A scene ready to render.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The first mesh: for a scene loaded from one mesh file, the only one (placed once, with the
    /// identity). The same `Arc` as `geometry.meshes[0]`.
    pub mesh: Arc<TriangleMesh>,
    /// Every mesh, stored once, and the instances that place them.
    pub geometry: Instances,
    /// Per mesh of `geometry`: added to its triangles' material indices to index `materials`.
    pub material_bases: Vec<u32>,
    /// Per instance of `geometry`.
    pub instance_shading: Vec<InstanceShading>,
    pub materials: Vec<Material>,
    /// One emitter per emissive triangle of positive area of every instance, in world space,
    /// sorted by (instance, triangle) (which [`Scene::emitter_index_at`] searches).
    pub emitters: Vec<Emitter>,
    pub point_lights: Vec<PointLight>,
    /// Things the user should know (dropped triangles, adjusted materials, ...), for the CLI to print.
    pub warnings: Vec<String>,
    /// Axis-aligned bounds of the scene: of the mesh's vertices for one untransformed mesh, else
    /// the union of each instance's transformed mesh box (which can be larger than the tightest).
    pub bounds_min: Vec3,
    pub bounds_max: Vec3,
}

impl Scene {
    /// Assembles a scene from a mesh and materials, for instance an analytic test scene built in
    /// code. Makes every material energy conserving (with a warning), builds one emitter per
    /// emissive triangle (emitters of zero area are dropped with a warning), checks the point
    /// lights and warns when there is no light at all. `warnings` are kept, new ones appended.
    ///
    /// Errors: no triangles, a triangle's material index out of range, a non-finite vertex, a
    /// negative or non-finite material colour, an invalid point light.
    pub fn new(
        mesh: TriangleMesh,
        materials: Vec<Material>,
        point_lights: Vec<PointLight>,
        warnings: Vec<String>,
    ) -> Result<Scene, SceneError> {
        Self::instanced(
            vec![MeshPart {
                mesh: Arc::new(mesh),
                material_base: 0,
            }],
            vec![Placement {
                mesh: 0,
                transform: Transform::IDENTITY,
                material: None,
            }],
            materials,
            point_lights,
            warnings,
        )
    }

    /// Assembles a scene of instances: every mesh stored once, placed by `placements`. The checks
    /// of [`Scene::new`] apply to every mesh; emitters are built per instance from the world-space
    /// triangles (see [`Emitter::new_in_instance`] for mirroring instances). An emissive triangle
    /// whose area is positive in the mesh but not in world space (a transform so small or so large
    /// that single precision loses it) is an error, as is an emitter count beyond `u32`.
    pub fn instanced(
        meshes: Vec<MeshPart>,
        placements: Vec<Placement>,
        mut materials: Vec<Material>,
        point_lights: Vec<PointLight>,
        mut warnings: Vec<String>,
    ) -> Result<Scene, SceneError> {
        if meshes.iter().all(|m| m.mesh.triangle_count() == 0) {
            return Err(SceneError::NoTriangles(PathBuf::from(
                "(scene built in memory)",
            )));
        }
        for m in &mut materials {
            for (what, c) in [("Kd", m.kd), ("Ks", m.ks), ("Ke", m.ke)] {
                if !c.is_finite() || c.min_element() < 0.0 {
                    return Err(SceneError::Invalid(format!(
                        "material {:?}: {what} {c} must be finite and not negative",
                        m.name
                    )));
                }
            }
            if !(m.ns.is_finite() && m.ns >= 0.0) {
                return Err(SceneError::Invalid(format!(
                    "material {:?}: Ns {} must be finite and not negative",
                    m.name, m.ns
                )));
            }
            warnings.extend(m.conserve_energy());
        }
        for (k, part) in meshes.iter().enumerate() {
            check_mesh(k, meshes.len(), part, materials.len())?;
        }
        for l in &point_lights {
            l.validate().map_err(SceneError::Light)?;
        }
        for (i, p) in placements.iter().enumerate() {
            if let Some(m) = p.material.filter(|&m| m as usize >= materials.len()) {
                return Err(SceneError::Invalid(format!(
                    "instance {i} uses material {m}, but there are {} materials",
                    materials.len()
                )));
            }
        }
        let geometry = Instances::new(
            meshes.iter().map(|m| Arc::clone(&m.mesh)).collect(),
            placements
                .iter()
                .map(|p| Instance {
                    mesh: p.mesh,
                    transform: p.transform,
                })
                .collect(),
        )
        .map_err(|e| SceneError::Invalid(e.to_string()))?;

        // Per mesh: the triangles that emit by their own material and have an area in the mesh's
        // space (a mesh of one material that does not emit: none, and no loop over its
        // triangles), and how many emissive ones have none.
        let uses = geometry.uses();
        let mut emissive: Vec<Vec<u32>> = Vec::with_capacity(meshes.len());
        let mut zero_area_of_mesh = Vec::with_capacity(meshes.len());
        for (k, part) in meshes.iter().enumerate() {
            let mesh = &part.mesh;
            let base = part.material_base as usize;
            let material = |prim: u32| &materials[base + mesh.material(prim) as usize];
            let any_emissive = uses[k] > 0
                && match mesh.per_triangle_materials() {
                    Some(_) => materials[base..].iter().any(Material::is_emissive),
                    None => mesh.triangle_count() > 0 && material(0).is_emissive(),
                };
            let mut prims = Vec::new();
            let mut zero_area = 0usize;
            if any_emissive {
                // The triangle count fits in u32: mesh indices and prim ids are u32.
                for prim in 0..mesh.triangle_count() as u32 {
                    let m = material(prim);
                    if !m.is_emissive() {
                        continue;
                    }
                    match Emitter::new(prim, mesh.triangle(prim), m.ke) {
                        Some(_) => prims.push(prim),
                        None => zero_area += 1,
                    }
                }
            }
            emissive.push(prims);
            zero_area_of_mesh.push(zero_area);
        }

        // Per instance: its emitters in world space, in triangle order.
        let mut emitters = Vec::new();
        let mut instance_shading = Vec::with_capacity(placements.len());
        let mut zero_area = 0usize;
        let emitter_id = |count: usize| {
            u32::try_from(count).map_err(|_| {
                SceneError::Invalid(format!(
                    "more than {} emitters (emissive triangles of all instances)",
                    u32::MAX
                ))
            })
        };
        for (i, p) in placements.iter().enumerate() {
            let emitter_start = emitter_id(emitters.len())?;
            let part = &meshes[p.mesh as usize];
            let mesh = &part.mesh;
            let mut place = |prim: u32, le: Vec3| -> Result<(), SceneError> {
                let tri = p.transform.triangle(mesh.triangle(prim));
                let e =
                    Emitter::new_in_instance(i as u32, prim, tri, le, p.transform.is_mirrored())
                        .ok_or_else(|| {
                            SceneError::Invalid(format!(
                                "instance {i}: emissive triangle {prim} has no area in single \
                                 precision after the instance's transform"
                            ))
                        })?;
                emitters.push(e);
                Ok(())
            };
            match p.material {
                Some(m) if materials[m as usize].is_emissive() => {
                    // Every triangle of the placement emits.
                    let le = materials[m as usize].ke;
                    for prim in 0..mesh.triangle_count() as u32 {
                        if Emitter::new(prim, mesh.triangle(prim), le).is_some() {
                            place(prim, le)?;
                        } else {
                            zero_area += 1;
                        }
                    }
                }
                Some(_) => {}
                None => {
                    let base = part.material_base as usize;
                    for &prim in &emissive[p.mesh as usize] {
                        place(prim, materials[base + mesh.material(prim) as usize].ke)?;
                    }
                    zero_area += zero_area_of_mesh[p.mesh as usize];
                }
            }
            instance_shading.push(InstanceShading {
                material: p.material.unwrap_or(NO_OVERRIDE),
                emitter_start,
                emitter_end: emitter_id(emitters.len())?,
            });
        }
        if zero_area > 0 {
            warnings.push(format!("{zero_area}{ZERO_AREA_WARNING}"));
        }
        if emitters.is_empty() && point_lights.is_empty() {
            warnings.push(NO_LIGHT_WARNING.into());
        }

        let mut bounds = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let mesh_boxes: Vec<_> = geometry.meshes.iter().map(|m| mesh_bounds(m)).collect();
        for inst in &geometry.instances {
            if let Some((lo, hi)) = mesh_boxes[inst.mesh as usize] {
                let (lo, hi) = inst.transform.bounds(lo, hi);
                bounds = (bounds.0.min(lo), bounds.1.max(hi));
            }
        }
        Ok(Scene {
            mesh: Arc::clone(&geometry.meshes[0]),
            material_bases: meshes.iter().map(|m| m.material_base).collect(),
            geometry,
            instance_shading,
            materials,
            emitters,
            point_lights,
            warnings,
            bounds_min: bounds.0,
            bounds_max: bounds.1,
        })
    }

    /// The index in [`Scene::materials`] of triangle `prim` of instance `inst`.
    #[inline(always)]
    pub fn material_index_at(&self, inst: u32, prim: u32) -> usize {
        let shading = &self.instance_shading[inst as usize];
        if shading.material != NO_OVERRIDE {
            return shading.material as usize;
        }
        let m = self.geometry.instances[inst as usize].mesh as usize;
        let mid = self.geometry.meshes[m].material(prim);
        self.material_bases[m] as usize + mid as usize
    }

    /// The material of triangle `prim` of instance `inst`. Panics if either is out of range.
    #[inline(always)]
    pub fn material_at(&self, inst: u32, prim: u32) -> &Material {
        &self.materials[self.material_index_at(inst, prim)]
    }

    /// The index in `emitters` of triangle `prim` of instance `inst`, if it emits: a binary search
    /// of the instance's emitters (sorted by triangle), none at all for an instance without.
    #[inline]
    pub fn emitter_index_at(&self, inst: u32, prim: u32) -> Option<usize> {
        let shading = self.instance_shading.get(inst as usize)?;
        let (start, end) = (shading.emitter_start as usize, shading.emitter_end as usize);
        if start == end {
            return None;
        }
        self.emitters[start..end]
            .binary_search_by_key(&prim, |e| e.prim)
            .ok()
            .map(|k| start + k)
    }

    /// The emitter of triangle `prim` of instance `inst`, if it emits.
    #[inline]
    pub fn emitter_at(&self, inst: u32, prim: u32) -> Option<&Emitter> {
        self.emitter_index_at(inst, prim).map(|i| &self.emitters[i])
    }

    /// The world-space corners of triangle `prim` of instance `inst`.
    #[inline(always)]
    pub fn world_triangle(&self, inst: u32, prim: u32) -> [Vec3; 3] {
        self.geometry.world_triangle(inst, prim)
    }

    /// The unit winding normal of triangle `prim` of instance `inst` in world space,
    /// `(p1 - p0) × (p2 - p0)` of the world corners normalized (see [`geometric_normal`]). For a
    /// mirroring instance it points against the transformed mesh normal.
    pub fn geometric_normal_at(&self, inst: u32, prim: u32) -> Vec3 {
        geometric_normal(self.world_triangle(inst, prim))
    }

    /// The world-space shading normal of triangle `prim` of instance `inst` at barycentrics
    /// `(u, v)` (the weights of vertices 1 and 2, as in [`Hit`](crate::geometry::Hit)): the
    /// interpolated vertex normal carried by the inverse transpose of the instance's transform and
    /// normalized, when the mesh has normals; else (or where it vanishes) the world winding normal.
    /// It is not flipped towards the geometric normal's side; that is the integrator's choice.
    #[inline(always)]
    pub fn shading_normal_at(&self, inst: u32, prim: u32, u: f32, v: f32) -> Vec3 {
        let (mesh, t) = self.geometry.get(inst);
        if let Some(n) = mesh.interpolated_normal(prim, u, v) {
            if t.is_identity() {
                return n;
            }
            let w = t.normal(n);
            let len = w.length();
            if len > 1e-30 && len.is_finite() {
                return w / len;
            }
        }
        self.geometric_normal_at(inst, prim)
    }

    /// [`Scene::material_at`] of instance 0: for a scene of one mesh placed once, triangle
    /// `prim`'s material. Panics if `prim` is not a triangle of that mesh.
    pub fn material_of(&self, prim: u32) -> &Material {
        self.material_at(0, prim)
    }

    /// [`Scene::emitter_index_at`] of instance 0 (see [`Scene::material_of`]).
    #[inline]
    pub fn emitter_index(&self, prim: u32) -> Option<usize> {
        self.emitter_index_at(0, prim)
    }

    /// [`Scene::emitter_at`] of instance 0 (see [`Scene::material_of`]).
    pub fn emitter_of(&self, prim: u32) -> Option<&Emitter> {
        self.emitter_at(0, prim)
    }

    /// [`Scene::geometric_normal_at`] of instance 0 (see [`Scene::material_of`]): `+z` for a
    /// degenerate triangle, which the loaders never keep.
    pub fn geometric_normal(&self, prim: u32) -> Vec3 {
        self.geometric_normal_at(0, prim)
    }

    /// [`Scene::shading_normal_at`] of instance 0 (see [`Scene::material_of`]).
    pub fn shading_normal(&self, prim: u32, u: f32, v: f32) -> Vec3 {
        self.shading_normal_at(0, prim, u, v)
    }

    /// Number of triangles stored: of the one mesh of a mesh file, or the sum over the distinct
    /// meshes of a scene of instances (each counted once however often it is placed).
    pub fn triangle_count(&self) -> usize {
        self.geometry.stored_triangles()
    }

    /// Number of triangles placed: the sum over the instances.
    pub fn instanced_triangle_count(&self) -> u64 {
        self.geometry.instanced_triangles()
    }
}

/// Checks mesh `k` (of `count`) of a scene: every material index in range (counting from the
/// mesh's base), every vertex finite.
fn check_mesh(k: usize, count: usize, part: &MeshPart, materials: usize) -> Result<(), SceneError> {
    let mesh = &part.mesh;
    let base = part.material_base as usize;
    let bad = |m: u32| base + m as usize >= materials;
    let bad_material = match mesh.per_triangle_materials() {
        // A plain scan per block of triangles; the first bad one is searched only on failure.
        Some(per) => per
            .par_chunks(1 << 16)
            .any(|c| c.iter().any(|&m| bad(m)))
            .then(|| per.iter().position(|&m| bad(m)).unwrap_or(0)),
        None => (mesh.triangle_count() > 0 && bad(mesh.material(0))).then_some(0),
    };
    if let Some(tri) = bad_material {
        let which = if count > 1 {
            format!("mesh {k}: ")
        } else {
            String::new()
        };
        return Err(SceneError::Invalid(format!(
            "{which}triangle {tri} uses material {}, but there are {materials} materials",
            base + mesh.material(tri as u32) as usize,
        )));
    }
    if let Some(p) = mesh
        .positions()
        .par_chunks(1 << 16)
        .find_map_any(|c| c.iter().find(|p| !p.is_finite()))
    {
        return Err(SceneError::Invalid(format!("vertex {p} is not finite")));
    }
    Ok(())
}

/// The unit geometric normal of the triangle `[p0, p1, p2]`, `(p1 - p0) × (p2 - p0)` normalized:
/// in double precision when single precision underflows or overflows, `+z` when degenerate.
#[inline(always)]
pub fn geometric_normal(tri: [Vec3; 3]) -> Vec3 {
    match geometric_normal_f32(tri) {
        (n, true) => n,
        _ => geometric_normal_f64(tri),
    }
}

/// [`geometric_normal`] in single precision, with no branch (for lanes): the normal, and whether
/// it is right (false where single precision underflows or overflows, and
/// [`geometric_normal_f64`] must be used).
#[inline(always)]
pub fn geometric_normal_f32([a, b, c]: [Vec3; 3]) -> (Vec3, bool) {
    let n = (b - a).cross(c - a);
    let len2 = n.length_squared();
    (
        n * len2.sqrt().recip(),
        len2 > f32::MIN_POSITIVE && len2.is_finite(),
    )
}

/// [`geometric_normal`] where single precision underflows or overflows.
#[cold]
#[inline(never)]
pub fn geometric_normal_f64(p: [Vec3; 3]) -> Vec3 {
    let [a, b, c] = p.map(|v| v.as_dvec3());
    (b - a)
        .cross(c - a)
        .normalize_or_zero()
        .as_vec3()
        .normalize_or(Vec3::Z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad(normals: Option<Vec<Vec3>>, mats: Vec<u32>) -> TriangleMesh {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        TriangleMesh::new(p, vec![[0, 1, 2], [0, 2, 3]], normals, mats).unwrap()
    }

    #[test]
    fn emitters_lookup_and_normals() {
        let mut light = Material::new("light");
        light.ke = Vec3::ONE;
        let s = Scene::new(
            quad(None, vec![0, 1]),
            vec![Material::default_grey(), light],
            vec![],
            vec![],
        )
        .unwrap();
        assert_eq!(s.emitters.len(), 1);
        assert_eq!(s.emitters[0].prim, 1);
        assert_eq!(s.emitter_index(0), None);
        assert_eq!(s.emitter_index(1), Some(0));
        assert_eq!(s.emitter_of(1).map(|e| e.prim), Some(1));
        assert_eq!(s.material_of(1).name, "light");
        assert_eq!(s.shading_normal(0, 0.3, 0.3), Vec3::Z);
        assert_eq!(s.bounds_min, Vec3::ZERO);
        assert_eq!(s.bounds_max, Vec3::new(1.0, 1.0, 0.0));
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    }

    #[test]
    fn finds_every_emitter_among_many_triangles() {
        // A strip of 40 triangles; every third one, and the last, emits.
        let n = 40u32;
        let mut p = Vec::new();
        for i in 0..=n / 2 {
            p.extend([Vec3::new(i as f32, 0.0, 0.0), Vec3::new(i as f32, 1.0, 0.0)]);
        }
        let tris: Vec<[u32; 3]> = (0..n)
            .map(|t| {
                let b = t / 2 * 2;
                if t % 2 == 0 {
                    [b, b + 2, b + 1]
                } else {
                    [b + 1, b + 2, b + 3]
                }
            })
            .collect();
        let mats: Vec<u32> = (0..n)
            .map(|t| u32::from(t % 3 == 0 || t == n - 1))
            .collect();
        let mut light = Material::new("light");
        light.ke = Vec3::ONE;
        let mesh = TriangleMesh::new(p, tris, None, mats.clone()).unwrap();
        let s = Scene::new(mesh, vec![Material::default_grey(), light], vec![], vec![]).unwrap();
        let mut next = 0;
        for t in 0..n {
            if mats[t as usize] == 1 {
                assert_eq!(s.emitter_index(t), Some(next), "{t}");
                assert_eq!(s.emitters[next].prim, t);
                next += 1;
            } else {
                assert_eq!(s.emitter_index(t), None, "{t}");
            }
        }
        assert_eq!(next, s.emitters.len());
    }

    #[test]
    fn interpolates_vertex_normals() {
        let n = vec![Vec3::Z, Vec3::X, Vec3::X, Vec3::Z];
        let s = Scene::new(
            quad(Some(n), vec![0, 0]),
            vec![Material::default_grey()],
            vec![],
            vec![],
        )
        .unwrap();
        let got = s.shading_normal(0, 0.5, 0.0);
        assert!((got - Vec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-6);
        assert!(s.warnings.iter().any(|w| w.contains("black")));
    }

    #[test]
    fn emitters_of_zero_area_in_single_precision_are_dropped() {
        // Area 0.5e-60: not zero in double precision, so the loader keeps the triangle, but it
        // underflows in f32.
        let p = vec![
            Vec3::ZERO,
            Vec3::X * 1e-30,
            Vec3::Y * 1e-30,
            Vec3::X,
            Vec3::Y,
        ];
        let mesh = TriangleMesh::new(p, vec![[0, 1, 2], [0, 3, 4]], None, vec![0, 0]).unwrap();
        let mut light = Material::new("light");
        light.ke = Vec3::ONE;
        let s = Scene::new(mesh, vec![light], vec![], vec![]).unwrap();
        assert_eq!(s.emitters.len(), 1);
        assert_eq!((s.emitter_index(0), s.emitter_index(1)), (None, Some(0)));
        assert!(
            s.warnings
                .iter()
                .any(|w| w.contains("1 emissive triangle(s) of zero area")),
            "{:?}",
            s.warnings
        );
    }

    #[test]
    fn instanced_emitters_are_sorted_by_instance_and_found_by_binary_search() {
        use glam::{DAffine3, DVec3};
        let mut light = Material::new("light");
        light.ke = Vec3::ONE;
        // Mesh 0: the quad of one material (no per-triangle array), the light. Mesh 1: the quad
        // with a grey and a light triangle, its materials from base 2.
        let one = Arc::new(quad(None, vec![1, 1]));
        assert!(one.per_triangle_materials().is_none());
        let two = Arc::new(quad(None, vec![0, 1]));
        let moved = Transform::new(DAffine3::from_translation(DVec3::Z)).unwrap();
        let mirrored = Transform::new(DAffine3::from_scale(DVec3::new(1.0, 1.0, -1.0))).unwrap();
        let place = |mesh, transform, material| Placement {
            mesh,
            transform,
            material,
        };
        let s = Scene::instanced(
            vec![
                MeshPart {
                    mesh: one,
                    material_base: 0,
                },
                MeshPart {
                    mesh: two,
                    material_base: 2,
                },
            ],
            vec![
                place(0, moved, None),
                place(0, Transform::IDENTITY, Some(0)),
                place(1, Transform::IDENTITY, None),
                place(0, mirrored, None),
            ],
            vec![
                Material::default_grey(),
                light.clone(),
                Material::default_grey(),
                light,
            ],
            vec![],
            vec![],
        )
        .unwrap();
        let ids: Vec<_> = s.emitters.iter().map(|e| (e.instance, e.prim)).collect();
        assert_eq!(ids, vec![(0, 0), (0, 1), (2, 1), (3, 0), (3, 1)]);
        for (k, &(inst, prim)) in ids.iter().enumerate() {
            assert_eq!(s.emitter_index_at(inst, prim), Some(k), "{inst} {prim}");
        }
        assert_eq!(
            s.emitter_index_at(1, 0),
            None,
            "a grey override emits nothing"
        );
        assert_eq!(s.emitter_index_at(2, 0), None);
        assert_eq!(s.emitter_index_at(4, 0), None, "no such instance");
        assert_eq!(s.material_at(1, 1).name, Material::default_grey().name);
        assert_eq!(s.material_index_at(2, 1), 3);
        assert_eq!(s.material_index_at(0, 0), 1);
        // World corners, and the mirrored quad emits towards -z, where its front went.
        assert_eq!(s.emitters[0].p[1], Vec3::new(1.0, 0.0, 1.0));
        assert_eq!(s.emitters[3].n, -Vec3::Z);
        assert_eq!(s.emitters[0].n, Vec3::Z);
        assert_eq!((s.triangle_count(), s.instanced_triangle_count()), (4, 8));
        // Transformed boxes are widened by a relative 2^-20.
        assert!(
            (s.bounds_max - Vec3::ONE).abs().max_element() < 1e-5,
            "{}",
            s.bounds_max
        );
    }

    #[test]
    fn rejects_bad_material_index_and_colours() {
        let r = Scene::new(
            quad(None, vec![0, 1]),
            vec![Material::default_grey()],
            vec![],
            vec![],
        );
        assert!(matches!(r, Err(SceneError::Invalid(_))));
        let mut m = Material::default_grey();
        m.kd.x = f32::NAN;
        assert!(matches!(
            Scene::new(quad(None, vec![0, 0]), vec![m], vec![], vec![]),
            Err(SceneError::Invalid(_))
        ));
    }
}
