//! The renderer's triangle mesh: one array of positions, one of index triples, optional vertex
//! normals, optional vertex colours and a material index per triangle (none stored when every
//! triangle has the same material). The acceleration structures read these arrays in place
//! (Embree through shared buffers), so a large mesh is stored once.

use glam::Vec3;

/// Why a mesh could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MeshError {
    #[error("triangle {tri} refers to vertex {index}, but the mesh has {count} vertices")]
    IndexOutOfRange {
        tri: usize,
        index: u32,
        count: usize,
    },
    #[error("{what} has {got} entries, expected {expected}")]
    LengthMismatch {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("the mesh has {0} vertices; at most {max} are supported", max = u32::MAX - 1)]
    TooManyVertices(usize),
}

/// A triangle mesh with positions padded by one vertex so that SIMD loads of 16 bytes at the last
/// vertex (Embree reads vertices that way) stay inside the allocation.
#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    /// `vertex_count + 1` positions; the last one is padding (zero) and is never referenced.
    positions: Vec<Vec3>,
    indices: Vec<[u32; 3]>,
    normals: Option<Vec<Vec3>>,
    /// Per-vertex diffuse albedo (linear RGB) that replaces the material's `kd`.
    colors: Option<Vec<Vec3>>,
    /// Material index of each triangle; empty when every triangle uses `uniform_material`.
    materials: Vec<u32>,
    uniform_material: u32,
}

impl TriangleMesh {
    /// Builds a mesh, checking every index and every per-vertex and per-triangle array length.
    /// `materials` holds one index per triangle, or is empty for "material 0 everywhere"; when
    /// every triangle has the same material the array is not kept (4 bytes per triangle less).
    /// Positions with spare capacity for one more vertex (the padding) are not reallocated.
    pub fn new(
        mut positions: Vec<Vec3>,
        indices: Vec<[u32; 3]>,
        normals: Option<Vec<Vec3>>,
        materials: Vec<u32>,
    ) -> Result<Self, MeshError> {
        let count = positions.len();
        if count >= (u32::MAX - 1) as usize {
            return Err(MeshError::TooManyVertices(count));
        }
        if let Some(n) = &normals {
            if n.len() != count {
                return Err(MeshError::LengthMismatch {
                    what: "normals",
                    got: n.len(),
                    expected: count,
                });
            }
        }
        if !materials.is_empty() && materials.len() != indices.len() {
            return Err(MeshError::LengthMismatch {
                what: "materials",
                got: materials.len(),
                expected: indices.len(),
            });
        }
        use rayon::prelude::*;
        let bad = |idx: &[u32; 3]| idx.iter().any(|&i| i as usize >= count);
        // Blocks of triangles per task: a plain scan each (a per-triangle parallel search costs
        // far more than the comparisons); only a failing mesh is searched again for the first.
        if indices.par_chunks(1 << 16).any(|c| c.iter().any(bad)) {
            let tri = indices.iter().position(bad).unwrap_or(0);
            let index = *indices[tri].iter().max().unwrap_or(&0);
            return Err(MeshError::IndexOutOfRange { tri, index, count });
        }
        positions.push(Vec3::ZERO);
        let (materials, uniform_material) = match materials.first() {
            Some(&first) if materials.iter().all(|&m| m == first) => (Vec::new(), first),
            Some(_) => (materials, 0),
            None => (materials, 0),
        };
        Ok(Self {
            positions,
            indices,
            normals,
            colors: None,
            materials,
            uniform_material,
        })
    }

    /// Adds per-vertex colours (linear RGB diffuse albedo, one per vertex) that shading
    /// interpolates in place of the material's `kd`.
    pub fn with_colors(mut self, colors: Vec<Vec3>) -> Result<Self, MeshError> {
        if colors.len() != self.vertex_count() {
            return Err(MeshError::LengthMismatch {
                what: "colors",
                got: colors.len(),
                expected: self.vertex_count(),
            });
        }
        self.colors = Some(colors);
        Ok(self)
    }

    /// Number of vertices (without the padding vertex).
    pub fn vertex_count(&self) -> usize {
        self.positions.len().saturating_sub(1)
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// The vertex positions (without the padding vertex).
    pub fn positions(&self) -> &[Vec3] {
        &self.positions[..self.vertex_count()]
    }

    /// The positions with the trailing padding vertex, for shared buffers that read 16 bytes.
    pub fn positions_padded(&self) -> &[Vec3] {
        &self.positions
    }

    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    pub fn normals(&self) -> Option<&[Vec3]> {
        self.normals.as_deref()
    }

    pub fn colors(&self) -> Option<&[Vec3]> {
        self.colors.as_deref()
    }

    /// Material index of triangle `prim`.
    #[inline]
    pub fn material(&self, prim: u32) -> u32 {
        match self.materials.get(prim as usize) {
            Some(&m) => m,
            None => self.uniform_material,
        }
    }

    /// The material index of each triangle, or `None` when all have [`Self::material`]`(0)`.
    pub fn per_triangle_materials(&self) -> Option<&[u32]> {
        (!self.materials.is_empty()).then_some(&self.materials[..])
    }

    /// The three corners of triangle `prim`.
    #[inline]
    pub fn triangle(&self, prim: u32) -> [Vec3; 3] {
        let [a, b, c] = self.indices[prim as usize];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// The normalized interpolated vertex normal of triangle `prim` at barycentrics `(u, v)` (the
    /// weights of vertices 1 and 2), in the mesh's own space; `None` without vertex normals or
    /// where the interpolation vanishes.
    #[inline]
    pub fn interpolated_normal(&self, prim: u32, u: f32, v: f32) -> Option<Vec3> {
        let normals = self.normals.as_deref()?;
        let [i0, i1, i2] = self.indices[prim as usize];
        let n = (1.0 - u - v) * normals[i0 as usize]
            + u * normals[i1 as usize]
            + v * normals[i2 as usize];
        let len = n.length();
        (len > 1e-12 && len.is_finite()).then(|| n / len)
    }

    /// Bytes held by the mesh arrays (capacity, not length).
    pub fn heap_bytes(&self) -> usize {
        self.positions.capacity() * 12
            + self.indices.capacity() * 12
            + self.normals.as_ref().map_or(0, |n| n.capacity() * 12)
            + self.colors.as_ref().map_or(0, |c| c.capacity() * 12)
            + self.materials.capacity() * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_out_of_range_indices() {
        let err =
            TriangleMesh::new(vec![Vec3::ZERO; 3], vec![[0, 1, 3]], None, vec![0]).unwrap_err();
        assert_eq!(
            err,
            MeshError::IndexOutOfRange {
                tri: 0,
                index: 3,
                count: 3
            }
        );
    }

    #[test]
    fn pads_positions_by_one_vertex() {
        let m = TriangleMesh::new(vec![Vec3::ONE; 3], vec![[0, 1, 2]], None, vec![0]).unwrap();
        assert_eq!(m.vertex_count(), 3);
        assert_eq!(m.positions_padded().len(), 4);
        assert_eq!(m.positions().len(), 3);
    }

    #[test]
    fn stores_no_per_triangle_materials_when_all_are_equal() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE];
        let tris = vec![[0, 1, 2], [1, 3, 2]];
        let one = TriangleMesh::new(p.clone(), tris.clone(), None, vec![2, 2]).unwrap();
        assert_eq!(one.per_triangle_materials(), None);
        assert_eq!((one.material(0), one.material(1)), (2, 2));
        let none = TriangleMesh::new(p.clone(), tris.clone(), None, vec![]).unwrap();
        assert_eq!((none.material(0), none.material(1)), (0, 0));
        let two = TriangleMesh::new(p.clone(), tris.clone(), None, vec![1, 0]).unwrap();
        assert_eq!(two.per_triangle_materials(), Some(&[1, 0][..]));
        assert_eq!((two.material(0), two.material(1)), (1, 0));
        assert!(TriangleMesh::new(p.clone(), tris.clone(), None, vec![0]).is_err());
        let c = one.with_colors(vec![Vec3::ONE; 4]).unwrap();
        assert_eq!(c.colors().map(<[Vec3]>::len), Some(4));
        assert!(c.with_colors(vec![Vec3::ONE; 3]).is_err());
    }

    #[test]
    fn keeps_the_positions_allocation_when_it_has_room_for_the_padding() {
        let mut p = Vec::with_capacity(4);
        p.extend([Vec3::ZERO, Vec3::X, Vec3::Y]);
        let before = p.as_ptr();
        let m = TriangleMesh::new(p, vec![[0, 1, 2]], None, vec![]).unwrap();
        assert_eq!(m.positions_padded().as_ptr(), before);
    }
}
