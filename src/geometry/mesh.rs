//! The renderer's triangle mesh: one array of positions, one of index triples, optional vertex
//! normals and a material index per triangle. The acceleration structures read these arrays in
//! place (Embree through shared buffers), so a large mesh is stored once.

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
    materials: Vec<u32>,
}

impl TriangleMesh {
    /// Builds a mesh, checking every index and every per-vertex and per-triangle array length.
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
        if materials.len() != indices.len() {
            return Err(MeshError::LengthMismatch {
                what: "materials",
                got: materials.len(),
                expected: indices.len(),
            });
        }
        for (tri, idx) in indices.iter().enumerate() {
            if let Some(&index) = idx.iter().find(|&&i| i as usize >= count) {
                return Err(MeshError::IndexOutOfRange { tri, index, count });
            }
        }
        positions.push(Vec3::ZERO);
        Ok(Self {
            positions,
            indices,
            normals,
            materials,
        })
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

    /// Material index of each triangle.
    pub fn materials(&self) -> &[u32] {
        &self.materials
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

    /// Bytes held by the mesh arrays (capacity, not length).
    pub fn heap_bytes(&self) -> usize {
        self.positions.capacity() * 12
            + self.indices.capacity() * 12
            + self.normals.as_ref().map_or(0, |n| n.capacity() * 12)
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
}
