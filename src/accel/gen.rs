//! Procedural test meshes for the acceleration benchmarks (`lumiere gen`): a finely tessellated
//! sphere with a deterministic displacement, from 10^4 to 10^7 triangles, and a fast OBJ writer.
//! Large meshes are generated, never committed.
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

/// A displaced unit sphere with about `triangles_target` triangles (at least 16), centred at
/// the origin. The same target always gives the same mesh, bit for bit.
pub fn displaced_sphere(triangles_target: usize) -> TriangleMesh {
    // 2 · (2 r) · (r − 1) ≈ target  ⇒  r ≈ (1 + √(1 + target)) / 2.
    let rings = ((1.0 + (1.0 + triangles_target as f64).sqrt()) / 2.0).round() as usize;
    let rings = rings.max(3);
    // Then the segment count that brings 2 · segments · (rings − 1) closest to the target.
    let segments = (triangles_target as f64 / (2 * (rings - 1)) as f64).round() as usize;
    let segments = segments.max(4);
    let point = |theta: f32, phi: f32| {
        let n = Vec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        );
        n * (1.0 + displacement(n))
    };
    let mut positions = Vec::with_capacity(2 + (rings - 1) * segments);
    positions.push(point(0.0, 0.0));
    let ring_points: Vec<Vec3> = (1..rings)
        .into_par_iter()
        .flat_map_iter(|i| {
            let theta = std::f32::consts::PI * i as f32 / rings as f32;
            (0..segments)
                .map(move |j| point(theta, std::f32::consts::TAU * j as f32 / segments as f32))
        })
        .collect();
    positions.extend(ring_points);
    let south = positions.len() as u32;
    positions.push(point(std::f32::consts::PI, 0.0));

    let ring = |i: usize, j: usize| (1 + (i - 1) * segments + j % segments) as u32;
    let mut indices = Vec::with_capacity(2 * segments * (rings - 1));
    for j in 0..segments {
        indices.push([0, ring(1, j), ring(1, j + 1)]);
    }
    let bands: Vec<[u32; 3]> = (1..rings - 1)
        .into_par_iter()
        .flat_map_iter(|i| {
            (0..segments).flat_map(move |j| {
                let (a, b) = (ring(i, j), ring(i, j + 1));
                let (c, d) = (ring(i + 1, j), ring(i + 1, j + 1));
                [[a, c, d], [a, d, b]]
            })
        })
        .collect();
    indices.extend(bands);
    for j in 0..segments {
        indices.push([south, ring(rings - 1, j + 1), ring(rings - 1, j)]);
    }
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
