//! Procedural test meshes for the acceleration benchmarks (`lumiere gen`): a finely tessellated
//! sphere with a deterministic displacement, from 10^4 to 10^8 triangles and more, a fast OBJ
//! writer and a streaming binary PLY writer. Large meshes are generated, never committed.
//!
//! The sphere is a latitude-longitude grid with shared vertices (one per pole, `rings - 1`
//! rings of `segments ≈ 2 rings` vertices), so every interior edge is shared by exactly two
//! triangles: rays across it test watertightness. Triangle count: `2 segments (rings - 1)`.

#![forbid(unsafe_code)]

use crate::geometry::TriangleMesh;
use glam::Vec3;
use rayon::prelude::*;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// Relative amplitude of the displacement: bumps of ±8 % of the radius, large enough to make
/// rays hit the mesh several times, small enough to keep it star-shaped around the centre.
const DISPLACEMENT: f32 = 0.08;
/// Output buffer of the OBJ writer: large writes, few system calls.
const OBJ_BUFFER: usize = 1 << 20;

/// The deterministic displacement along the unit direction `n`: a few incommensurate sinusoids.
fn displacement(n: Vec3) -> f32 {
    let a = (7.0 * n.x).sin() * (9.0 * n.y).sin() * (11.0 * n.z).sin();
    let b = (23.0 * (n.x + 0.5 * n.y - 0.7 * n.z)).sin();
    let c = (61.0 * (0.3 * n.x - n.y + 0.2 * n.z)).cos();
    DISPLACEMENT * (0.6 * a + 0.3 * b + 0.1 * c)
}

/// The latitude-longitude grid of [`displaced_sphere`]: every vertex and every triangle in
/// closed form, so that a writer can stream a mesh of any size without holding it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SphereGrid {
    rings: usize,
    segments: usize,
}

impl SphereGrid {
    /// The grid whose triangle count is closest to `triangles_target` (at least 16 triangles).
    pub fn new(triangles_target: usize) -> Self {
        // 2 · (2 r) · (r − 1) ≈ target  ⇒  r ≈ (1 + √(1 + target)) / 2.
        let rings = ((1.0 + (1.0 + triangles_target as f64).sqrt()) / 2.0).round() as usize;
        let rings = rings.max(3);
        // Then the segment count that brings 2 · segments · (rings − 1) closest to the target.
        let segments = (triangles_target as f64 / (2 * (rings - 1)) as f64).round() as usize;
        let segments = segments.max(4);
        Self { rings, segments }
    }

    /// One vertex per pole and `rings - 1` rings of `segments` vertices.
    pub fn vertex_count(&self) -> usize {
        2 + (self.rings - 1) * self.segments
    }

    /// `2 segments (rings - 1)`.
    pub fn triangle_count(&self) -> usize {
        2 * self.segments * (self.rings - 1)
    }

    /// Vertex `k`: the north pole, the rings from north to south, each from φ = 0, then the
    /// south pole.
    pub fn vertex(&self, k: usize) -> Vec3 {
        let point = |theta: f32, phi: f32| {
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            n * (1.0 + displacement(n))
        };
        if k == 0 {
            return point(0.0, 0.0);
        }
        if k + 1 == self.vertex_count() {
            return point(std::f32::consts::PI, 0.0);
        }
        let (i, j) = (1 + (k - 1) / self.segments, (k - 1) % self.segments);
        let theta = std::f32::consts::PI * i as f32 / self.rings as f32;
        point(
            theta,
            std::f32::consts::TAU * j as f32 / self.segments as f32,
        )
    }

    /// Triangle `t` (0-based vertex indices, counter-clockwise seen from outside): the
    /// northern cap's fan, the bands between rings (two triangles per quad), the southern cap.
    pub fn triangle(&self, t: usize) -> [u32; 3] {
        let s = self.segments;
        let ring = |i: usize, j: usize| (1 + (i - 1) * s + j % s) as u32;
        if t < s {
            return [0, ring(1, t), ring(1, t + 1)];
        }
        let band = t - s;
        if band < 2 * s * (self.rings - 2) {
            let (i, j) = (1 + band / (2 * s), (band % (2 * s)) / 2);
            let (a, b) = (ring(i, j), ring(i, j + 1));
            let (c, d) = (ring(i + 1, j), ring(i + 1, j + 1));
            return if band.is_multiple_of(2) {
                [a, c, d]
            } else {
                [a, d, b]
            };
        }
        let j = band - 2 * s * (self.rings - 2);
        let south = (self.vertex_count() - 1) as u32;
        [south, ring(self.rings - 1, j + 1), ring(self.rings - 1, j)]
    }
}

/// A displaced unit sphere with about `triangles_target` triangles (at least 16), centred at
/// the origin. The same target always gives the same mesh, bit for bit.
pub fn displaced_sphere(triangles_target: usize) -> TriangleMesh {
    let grid = SphereGrid::new(triangles_target);
    let positions: Vec<Vec3> = (0..grid.vertex_count())
        .into_par_iter()
        .map(|k| grid.vertex(k))
        .collect();
    let indices: Vec<[u32; 3]> = (0..grid.triangle_count())
        .into_par_iter()
        .map(|t| grid.triangle(t))
        .collect();
    let materials = vec![0; indices.len()];
    TriangleMesh::new(positions, indices, None, materials)
        .expect("the generator's indices are in range by construction")
}

/// Writes `mesh` as a Wavefront OBJ (`v` and `f` lines only), buffered, through a temporary
/// file beside `path` that is renamed into place, so a reader never sees a half-written file.
pub fn write_obj(mesh: &TriangleMesh, path: &Path) -> io::Result<()> {
    if path.file_name().is_none() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{}: no file name", path.display()),
        ));
    }
    crate::fsutil::write_atomic_with(path, |file| {
        let mut w = BufWriter::with_capacity(OBJ_BUFFER, file);
        writeln!(
            w,
            "# lumiere gen: {} vertices, {} triangles",
            mesh.vertex_count(),
            mesh.triangle_count()
        )?;
        for p in mesh.positions() {
            writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
        }
        for [a, b, c] in mesh.indices() {
            writeln!(w, "f {} {} {}", a + 1, b + 1, c + 1)?;
        }
        w.flush()
    })
    .map_err(|e| {
        io::Error::new(
            e.source.kind(),
            format!("{}: {}: {}", path.display(), e.step.action(), e.source),
        )
    })
}

/// Records the PLY writer computes (in parallel) before it writes them: about 13 MB of faces.
const PLY_BATCH: usize = 1 << 20;

/// Streams the mesh of `grid` as a binary little-endian PLY (`float x y z`, then
/// `list uchar int vertex_indices`), through a temporary file beside `path` that is renamed into
/// place. Vertices and faces are computed in batches of [`PLY_BATCH`] records and written
/// through a buffer as they are made: memory stays a few tens of MB whatever the size, so meshes
/// of 10^8 and more triangles can be written.
pub fn write_ply(grid: &SphereGrid, path: &Path) -> io::Result<()> {
    if path.file_name().is_none() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{}: no file name", path.display()),
        ));
    }
    let (nv, nt) = (grid.vertex_count(), grid.triangle_count());
    if i32::try_from(nv).is_err() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{nv} vertices do not fit the PLY file's int indices"),
        ));
    }
    crate::fsutil::write_atomic_with(path, |file| {
        let mut w = BufWriter::with_capacity(OBJ_BUFFER, file);
        write!(
            w,
            "ply\nformat binary_little_endian 1.0\ncomment lumiere gen: displaced sphere\n\
             element vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n\
             element face {nt}\nproperty list uchar int vertex_indices\nend_header\n"
        )?;
        let mut batch = Vec::new();
        for start in (0..nv).step_by(PLY_BATCH) {
            let end = (start + PLY_BATCH).min(nv);
            batch.resize((end - start) * 12, 0);
            batch
                .par_chunks_mut(12)
                .zip(start..end)
                .for_each(|(out, k)| {
                    let p = grid.vertex(k);
                    for (o, c) in out.chunks_exact_mut(4).zip(p.to_array()) {
                        o.copy_from_slice(&c.to_le_bytes());
                    }
                });
            w.write_all(&batch)?;
        }
        for start in (0..nt).step_by(PLY_BATCH) {
            let end = (start + PLY_BATCH).min(nt);
            batch.resize((end - start) * 13, 0);
            batch
                .par_chunks_mut(13)
                .zip(start..end)
                .for_each(|(out, t)| {
                    out[0] = 3;
                    for (o, i) in out[1..].chunks_exact_mut(4).zip(grid.triangle(t)) {
                        // In range of i32: checked above.
                        o.copy_from_slice(&(i as i32).to_le_bytes());
                    }
                });
            w.write_all(&batch)?;
        }
        w.flush()
    })
    .map_err(|e| {
        io::Error::new(
            e.source.kind(),
            format!("{}: {}: {}", path.display(), e.step.action(), e.source),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_the_target_count_and_is_closed() {
        for target in [10_000usize, 123_456] {
            let m = displaced_sphere(target);
            let n = m.triangle_count();
            assert!(n.abs_diff(target) * 50 < target, "{n} vs {target}");
            // Closed 2-manifold of genus 0: V − E + F = 2 with E = 3F/2.
            assert_eq!(m.vertex_count() as i64 - (3 * n / 2) as i64 + n as i64, 2);
        }
    }

    #[test]
    fn every_edge_is_shared_by_two_triangles_in_opposite_directions() {
        let m = displaced_sphere(2_000);
        let mut edges = std::collections::HashMap::new();
        for [a, b, c] in m.indices() {
            for (x, y) in [(a, b), (b, c), (c, a)] {
                *edges.entry((*x, *y)).or_insert(0) += 1;
            }
        }
        for (&(x, y), &k) in &edges {
            assert_eq!(k, 1, "edge {x}-{y} used twice in the same direction");
            assert_eq!(edges.get(&(y, x)), Some(&1), "edge {x}-{y} is a border");
        }
    }

    #[test]
    fn normals_point_outwards_and_mesh_is_deterministic() {
        let m = displaced_sphere(5_000);
        let outward = (0..m.triangle_count() as u32)
            .filter(|&t| {
                let [a, b, c] = m.triangle(t);
                (b - a).cross(c - a).dot(a + b + c) > 0.0
            })
            .count();
        assert!(outward * 100 > m.triangle_count() * 99, "{outward}");
        assert_eq!(displaced_sphere(5_000).positions(), m.positions());
    }

    /// The grid's closed forms against the loops that built the sphere before them.
    #[test]
    fn closed_forms_match_the_ring_by_ring_construction() {
        for target in [16usize, 1_000, 33_333] {
            let grid = SphereGrid::new(target);
            let (rings, segments) = (grid.rings, grid.segments);
            let point = |theta: f32, phi: f32| {
                let n = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                n * (1.0 + displacement(n))
            };
            let mut positions = vec![point(0.0, 0.0)];
            for i in 1..rings {
                let theta = std::f32::consts::PI * i as f32 / rings as f32;
                for j in 0..segments {
                    positions.push(point(
                        theta,
                        std::f32::consts::TAU * j as f32 / segments as f32,
                    ));
                }
            }
            let south = positions.len() as u32;
            positions.push(point(std::f32::consts::PI, 0.0));
            let ring = |i: usize, j: usize| (1 + (i - 1) * segments + j % segments) as u32;
            let mut indices = Vec::new();
            for j in 0..segments {
                indices.push([0, ring(1, j), ring(1, j + 1)]);
            }
            for i in 1..rings - 1 {
                for j in 0..segments {
                    let (a, b) = (ring(i, j), ring(i, j + 1));
                    let (c, d) = (ring(i + 1, j), ring(i + 1, j + 1));
                    indices.extend([[a, c, d], [a, d, b]]);
                }
            }
            for j in 0..segments {
                indices.push([south, ring(rings - 1, j + 1), ring(rings - 1, j)]);
            }
            let m = displaced_sphere(target);
            let bits = |v: &[Vec3]| -> Vec<[u32; 3]> {
                v.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
            };
            assert_eq!(bits(m.positions()), bits(&positions), "{target}");
            assert_eq!(m.indices(), &indices[..], "{target}");
        }
    }

    #[test]
    fn writes_a_ply_with_the_meshs_records() {
        let dir = std::env::temp_dir().join(format!("lumiere-gen-ply-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("sphere.ply");
        let grid = SphereGrid::new(1_000);
        write_ply(&grid, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let end = b"end_header\n";
        let at = bytes.windows(end.len()).position(|w| w == end).unwrap() + end.len();
        let header = std::str::from_utf8(&bytes[..at]).unwrap();
        let (nv, nt) = (grid.vertex_count(), grid.triangle_count());
        assert!(
            header.contains(&format!("element vertex {nv}\n")),
            "{header}"
        );
        assert!(header.contains(&format!("element face {nt}\n")), "{header}");
        assert_eq!(bytes.len(), at + 12 * nv + 13 * nt);
        let m = displaced_sphere(1_000);
        let f32_at = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        let i32_at = |o: usize| i32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        for (k, p) in m.positions().iter().enumerate() {
            let o = at + 12 * k;
            assert_eq!([f32_at(o), f32_at(o + 4), f32_at(o + 8)], p.to_array());
        }
        for (t, tri) in m.indices().iter().enumerate() {
            let o = at + 12 * nv + 13 * t;
            assert_eq!(bytes[o], 3);
            let got = [i32_at(o + 1), i32_at(o + 5), i32_at(o + 9)];
            assert_eq!(got, tri.map(|i| i as i32));
        }
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn writes_an_obj_that_tobj_reads_back() {
        let dir = std::env::temp_dir().join(format!("lumiere-gen-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("sphere.obj");
        let m = displaced_sphere(1_000);
        write_obj(&m, &path).unwrap();
        let (models, _) = tobj::load_obj(&path, &tobj::GPU_LOAD_OPTIONS).unwrap();
        let mesh = &models[0].mesh;
        assert_eq!(mesh.indices.len(), 3 * m.triangle_count());
        assert_eq!(mesh.positions.len(), 3 * m.vertex_count());
        assert_eq!(mesh.positions[3], m.positions()[1].x);
        let leftovers = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(leftovers, 1, "the temporary file was renamed away");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
