//! The loaded scene: mesh, materials, lights, bounds and warnings, with the per-triangle lookups
//! shading needs.

use std::path::PathBuf;
use std::sync::Arc;

use glam::Vec3;

use super::light::{Emitter, PointLight};
use super::material::Material;
use super::SceneError;
use crate::geometry::TriangleMesh;
use rayon::prelude::*;

/// A scene ready to render.
#[derive(Clone, Debug)]
pub struct Scene {
    /// One mesh for the whole scene; its per-triangle material indices index `materials`.
    pub mesh: Arc<TriangleMesh>,
    pub materials: Vec<Material>,
    /// One emitter per emissive triangle of positive area, in triangle order (ascending `prim`,
    /// which [`Scene::emitter_index`] searches: no per-triangle array, whatever the mesh size).
    pub emitters: Vec<Emitter>,
    pub point_lights: Vec<PointLight>,
    /// Things the user should know (dropped triangles, adjusted materials, ...), for the CLI to print.
    pub warnings: Vec<String>,
    /// Axis-aligned bounds of the mesh's vertices.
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
        mut materials: Vec<Material>,
        point_lights: Vec<PointLight>,
        mut warnings: Vec<String>,
    ) -> Result<Scene, SceneError> {
        if mesh.triangle_count() == 0 {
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
        let bad_material = match mesh.per_triangle_materials() {
            // A plain scan per block of triangles; the first bad one is searched only on failure.
            Some(per) => per
                .par_chunks(1 << 16)
                .any(|c| c.iter().any(|&m| m as usize >= materials.len()))
                .then(|| {
                    per.iter()
                        .position(|&m| m as usize >= materials.len())
                        .unwrap_or(0)
                }),
            None => (mesh.triangle_count() > 0 && mesh.material(0) as usize >= materials.len())
                .then_some(0),
        };
        if let Some(tri) = bad_material {
            return Err(SceneError::Invalid(format!(
                "triangle {tri} uses material {}, but there are {} materials",
                mesh.material(tri as u32),
                materials.len()
            )));
        }
        if let Some(p) = mesh
            .positions()
            .par_chunks(1 << 16)
            .find_map_any(|c| c.iter().find(|p| !p.is_finite()))
        {
            return Err(SceneError::Invalid(format!("vertex {p} is not finite")));
        }
        for l in &point_lights {
            l.validate().map_err(SceneError::Light)?;
        }

        let mut emitters = Vec::new();
        let mut zero_area = 0usize;
        // A mesh of one material that does not emit has no emitter: no loop over its triangles.
        let any_emissive = match mesh.per_triangle_materials() {
            Some(_) => materials.iter().any(Material::is_emissive),
            None => mesh.triangle_count() > 0 && materials[mesh.material(0) as usize].is_emissive(),
        };
        if any_emissive {
            // The triangle count fits in u32: TriangleMesh indices are u32 and prim ids are too.
            for prim in 0..mesh.triangle_count() as u32 {
                let m = &materials[mesh.material(prim) as usize];
                if !m.is_emissive() {
                    continue;
                }
                match Emitter::new(prim, mesh.triangle(prim), m.ke) {
                    Some(e) => emitters.push(e),
                    None => zero_area += 1,
                }
            }
        }
        if zero_area > 0 {
            warnings.push(format!(
                "{zero_area} emissive triangle(s) of zero area dropped from the lights"
            ));
        }
        if emitters.is_empty() && point_lights.is_empty() {
            warnings.push(
                "the scene has no emitters (Ke, --emit) and no point lights: the image will be black"
                    .into(),
            );
        }

        let empty = || (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let (bounds_min, bounds_max) = mesh
            .positions()
            .par_iter()
            .fold(empty, |(lo, hi), &p| (lo.min(p), hi.max(p)))
            .reduce(empty, |(a, b), (c, d)| (a.min(c), b.max(d)));
        Ok(Scene {
            mesh: Arc::new(mesh),
            materials,
            emitters,
            point_lights,
            warnings,
            bounds_min,
            bounds_max,
        })
    }

    /// The material of triangle `prim`. Panics if `prim` is not a triangle of the mesh.
    pub fn material_of(&self, prim: u32) -> &Material {
        &self.materials[self.mesh.material(prim) as usize]
    }

    /// The index in `emitters` of triangle `prim`'s emitter, if it is one: a binary search of
    /// the emitters (sorted by triangle), none at all in a scene without emitters.
    #[inline]
    pub fn emitter_index(&self, prim: u32) -> Option<usize> {
        if self.emitters.is_empty() {
            return None;
        }
        self.emitters.binary_search_by_key(&prim, |e| e.prim).ok()
    }

    /// Triangle `prim`'s emitter, if it is one.
    pub fn emitter_of(&self, prim: u32) -> Option<&Emitter> {
        self.emitter_index(prim).map(|i| &self.emitters[i])
    }

    /// The unit geometric normal of triangle `prim`, `(p1 - p0) × (p2 - p0)` normalized (computed
    /// in double precision when single precision underflows; `+z` for a degenerate triangle, which
    /// `load_obj` never keeps).
    pub fn geometric_normal(&self, prim: u32) -> Vec3 {
        geometric_normal(self.mesh.triangle(prim))
    }

    /// The shading normal at barycentrics `(u, v)` (the weights of vertices 1 and 2, as in
    /// [`Hit`](crate::geometry::Hit)): the normalized interpolated vertex normal when the mesh has
    /// normals, else (or where the interpolation vanishes) the geometric normal. It is not flipped
    /// towards the geometric normal's side; that is the integrator's choice.
    pub fn shading_normal(&self, prim: u32, u: f32, v: f32) -> Vec3 {
        if let Some(normals) = self.mesh.normals() {
            let [i0, i1, i2] = self.mesh.indices()[prim as usize];
            let n = (1.0 - u - v) * normals[i0 as usize]
                + u * normals[i1 as usize]
                + v * normals[i2 as usize];
            let len = n.length();
            if len > 1e-12 && len.is_finite() {
                return n / len;
            }
        }
        self.geometric_normal(prim)
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.mesh.triangle_count()
    }
}

/// The unit geometric normal of the triangle `[p0, p1, p2]`, `(p1 - p0) × (p2 - p0)` normalized:
/// in double precision when single precision underflows or overflows, `+z` when degenerate.
#[inline(always)]
pub fn geometric_normal([a, b, c]: [Vec3; 3]) -> Vec3 {
    let n = (b - a).cross(c - a);
    let len2 = n.length_squared();
    if len2 > f32::MIN_POSITIVE && len2.is_finite() {
        return n * len2.sqrt().recip();
    }
    geometric_normal_f64([a, b, c])
}

/// [`geometric_normal`] where single precision underflows or overflows.
#[cold]
#[inline(never)]
fn geometric_normal_f64(p: [Vec3; 3]) -> Vec3 {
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
