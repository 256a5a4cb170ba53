//! Instancing (pbrt-v4 §7.1.4, "Object Instancing"): every distinct mesh is stored once, and each
//! [`Instance`] places one of them in the scene with its own [`Transform`]. A thousand instances of
//! a mesh cost a thousand transforms, not a thousand copies of its triangles. A hit names the
//! instance (`Hit::inst_id`, its index in [`Instances::instances`]) and the triangle of that
//! instance's mesh (`Hit::prim_id`).

use std::sync::Arc;

use glam::Vec3;

use super::{Transform, TriangleMesh};

/// One placement of a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    /// Index into [`Instances::meshes`].
    pub mesh: u32,
    /// Object (the mesh's own space) to world.
    pub transform: Transform,
}

/// Why a set of instances is inconsistent.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InstanceError {
    #[error("there are no instances")]
    Empty,
    #[error("instance {instance} refers to mesh {mesh}, but there are {count} meshes")]
    MeshOutOfRange {
        instance: usize,
        mesh: u32,
        count: usize,
    },
    #[error("{0} instances; at most {max} are supported", max = u32::MAX - 1)]
    TooMany(usize),
}

/// The meshes of a scene, each stored once, and the instances that place them.
#[derive(Clone, Debug)]
pub struct Instances {
    pub meshes: Vec<Arc<TriangleMesh>>,
    pub instances: Vec<Instance>,
}

impl Instances {
    /// One mesh placed once, untransformed: the scene of an OBJ file.
    pub fn single(mesh: Arc<TriangleMesh>) -> Self {
        Self {
            meshes: vec![mesh],
            instances: vec![Instance {
                mesh: 0,
                transform: Transform::IDENTITY,
            }],
        }
    }

    /// Checks that there is an instance, that every instance names a mesh, and that instance
    /// indices fit in a hit's `u32` id.
    pub fn new(
        meshes: Vec<Arc<TriangleMesh>>,
        instances: Vec<Instance>,
    ) -> Result<Self, InstanceError> {
        if instances.is_empty() {
            return Err(InstanceError::Empty);
        }
        if instances.len() >= (u32::MAX - 1) as usize {
            return Err(InstanceError::TooMany(instances.len()));
        }
        if let Some((i, inst)) = instances
            .iter()
            .enumerate()
            .find(|(_, inst)| inst.mesh as usize >= meshes.len())
        {
            return Err(InstanceError::MeshOutOfRange {
                instance: i,
                mesh: inst.mesh,
                count: meshes.len(),
            });
        }
        Ok(Self { meshes, instances })
    }

    /// The mesh when this is one mesh placed once with the identity, which tracers build as a
    /// plain mesh.
    pub fn as_single(&self) -> Option<&Arc<TriangleMesh>> {
        match self.instances.as_slice() {
            [only] if only.transform.is_identity() && self.meshes.len() == 1 => {
                self.meshes.get(only.mesh as usize)
            }
            _ => None,
        }
    }

    /// How many instances use each mesh.
    pub fn uses(&self) -> Vec<u32> {
        let mut uses = vec![0u32; self.meshes.len()];
        for inst in &self.instances {
            uses[inst.mesh as usize] += 1;
        }
        uses
    }

    /// Triangles stored: the sum over the distinct meshes.
    pub fn stored_triangles(&self) -> usize {
        self.meshes.iter().map(|m| m.triangle_count()).sum()
    }

    /// Triangles placed in the scene: the sum over the instances (what a flattened copy would hold).
    pub fn instanced_triangles(&self) -> u64 {
        self.instances
            .iter()
            .map(|i| self.meshes[i.mesh as usize].triangle_count() as u64)
            .sum()
    }

    /// The mesh and transform of instance `inst`.
    #[inline(always)]
    pub fn get(&self, inst: u32) -> (&TriangleMesh, &Transform) {
        let i = &self.instances[inst as usize];
        (&self.meshes[i.mesh as usize], &i.transform)
    }

    /// The corners of triangle `prim` of instance `inst` in world space.
    #[inline(always)]
    pub fn world_triangle(&self, inst: u32, prim: u32) -> [Vec3; 3] {
        let (mesh, t) = self.get(inst);
        t.triangle(mesh.triangle(prim))
    }
}

/// Axis-aligned bounds of a mesh's finite vertices (`None` when it has none), folded in parallel.
pub fn mesh_bounds(mesh: &TriangleMesh) -> Option<(Vec3, Vec3)> {
    use rayon::prelude::*;
    let empty = || (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let (lo, hi) = mesh
        .positions()
        .par_iter()
        .filter(|p| p.is_finite())
        .fold(empty, |(lo, hi), &p| (lo.min(p), hi.max(p)))
        .reduce(empty, |(a, b), (c, d)| (a.min(c), b.max(d)));
    (lo.cmple(hi).all()).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DAffine3;

    fn tri() -> Arc<TriangleMesh> {
        Arc::new(
            TriangleMesh::new(
                vec![Vec3::ZERO, Vec3::X, Vec3::Y],
                vec![[0, 1, 2]],
                None,
                vec![0],
            )
            .unwrap(),
        )
    }

    #[test]
    fn single_plain_and_counts() {
        let s = Instances::single(tri());
        assert!(s.as_single().is_some());
        assert_eq!((s.stored_triangles(), s.instanced_triangles()), (1, 1));
        let moved = Transform::new(DAffine3::from_translation(glam::DVec3::X)).unwrap();
        let two = Instances::new(
            vec![tri()],
            vec![
                Instance {
                    mesh: 0,
                    transform: Transform::IDENTITY,
                },
                Instance {
                    mesh: 0,
                    transform: moved,
                },
            ],
        )
        .unwrap();
        assert!(two.as_single().is_none());
        assert_eq!(two.uses(), vec![2]);
        assert_eq!((two.stored_triangles(), two.instanced_triangles()), (1, 2));
        assert_eq!(two.world_triangle(1, 0)[1], Vec3::new(2.0, 0.0, 0.0));
    }

    #[test]
    fn refuses_empty_and_dangling() {
        assert_eq!(
            Instances::new(vec![tri()], vec![]).unwrap_err(),
            InstanceError::Empty
        );
        let e = Instances::new(
            vec![tri()],
            vec![Instance {
                mesh: 1,
                transform: Transform::IDENTITY,
            }],
        )
        .unwrap_err();
        assert!(matches!(e, InstanceError::MeshOutOfRange { mesh: 1, .. }));
    }

    #[test]
    fn bounds_skip_non_finite_vertices() {
        let m = TriangleMesh::new(
            vec![Vec3::NAN, Vec3::X, Vec3::Y],
            vec![[0, 1, 2]],
            None,
            vec![0],
        )
        .unwrap();
        assert_eq!(
            mesh_bounds(&m),
            Some((Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0)))
        );
    }
}
