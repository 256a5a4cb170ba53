//! The safe Embree wrapper against known answers: exact hits, occlusion, ray intervals,
//! watertightness, errors, threads and packets.

use glam::Vec3;
use lumiere::embree::{BuildQuality, Device, Error, Scene, SceneBuilder, SceneFlags};
use lumiere::geometry::{Ray, TriangleMesh};
use rayon::prelude::*;
use std::sync::Arc;

/// The flags of the exactness and watertightness tests: robust, as the renderer builds by
/// default. Embree's fast triangle test is not watertight: with Embree 3.13.5's AVX2 kernels (a
/// machine without AVX-512) it missed 150 of the 1 800 edge rays below.
const ROBUST: SceneFlags = SceneFlags {
    compact: false,
    robust: true,
};

/// One triangle in the plane z = 0: (0,0,0), (1,0,0), (0,1,0), robust.
fn unit_triangle() -> Scene {
    let mesh = TriangleMesh::new(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        vec![[0, 1, 2]],
        None,
        vec![0],
    )
    .unwrap();
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::with_options(&device, BuildQuality::default(), ROBUST).unwrap();
    b.attach_triangles(Arc::new(mesh)).unwrap();
    b.commit().unwrap()
}

/// An n×n grid of quads (2 triangles each) on [0,1]² at z = 0, sharing every edge.
fn grid_mesh(n: u32) -> TriangleMesh {
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            p.push(Vec3::new(i as f32 / n as f32, j as f32 / n as f32, 0.0));
        }
    }
    let mut idx = Vec::new();
    let w = n + 1;
    for j in 0..n {
        for i in 0..n {
            let a = j * w + i;
            idx.push([a, a + 1, a + w + 1]);
            idx.push([a, a + w + 1, a + w]);
        }
    }
    let m = vec![0; idx.len()];
    TriangleMesh::new(p, idx, None, m).unwrap()
}

/// `mesh` built with quality `q`, robust.
fn commit(mesh: TriangleMesh, q: BuildQuality) -> Scene {
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::with_options(&device, q, ROBUST).unwrap();
    b.attach_triangles(Arc::new(mesh)).unwrap();
    b.commit().unwrap()
}

#[test]
fn hit_has_t_to_the_ulp_barycentrics_ids_and_normal() {
    let s = unit_triangle();
    let ray = Ray::new(Vec3::new(0.25, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0));
    let h = s.intersect(&ray).expect("the ray hits the triangle");
    // Embree divides by the determinant through a refined reciprocal, so t is exact on some
    // ISAs (AVX-512) and one ulp low on others (AVX2, robust or not: 1.9999999).
    let ulp = 2.0 * f32::EPSILON;
    assert!((h.t - 2.0).abs() <= 2.0 * ulp, "t = {}", h.t);
    assert!((h.u - 0.25).abs() < 1e-6, "u = {}", h.u);
    assert!((h.v - 0.5).abs() < 1e-6, "v = {}", h.v);
    assert_eq!((h.geom_id, h.prim_id), (0, 0));
    // Embree's Ng is (p1 - p0) × (p2 - p0) for this winding: +z.
    let n = h.ng.normalize();
    assert!((n - Vec3::Z).length() < 1e-6, "ng = {:?}", h.ng);
}

#[test]
fn miss_returns_none() {
    let s = unit_triangle();
    assert!(s
        .intersect(&Ray::new(Vec3::new(0.8, 0.8, 1.0), -Vec3::Z))
        .is_none());
    assert!(s
        .intersect(&Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::Z))
        .is_none());
}

#[test]
fn occlusion_true_and_false() {
    let s = unit_triangle();
    assert!(s.occluded(&Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z)));
    assert!(!s.occluded(&Ray::new(Vec3::new(0.9, 0.9, 1.0), -Vec3::Z)));
}

#[test]
fn tnear_and_tfar_are_respected() {
    let s = unit_triangle();
    let o = Vec3::new(0.2, 0.2, 1.0);
    assert!(s
        .intersect(&Ray::segment(o, -Vec3::Z, 0.0, 0.999))
        .is_none());
    assert!(s
        .intersect(&Ray::segment(o, -Vec3::Z, 1.001, 5.0))
        .is_none());
    assert!(s
        .intersect(&Ray::segment(o, -Vec3::Z, 0.5, 1.001))
        .is_some());
    assert!(!s.occluded(&Ray::segment(o, -Vec3::Z, 0.0, 0.999)));
    assert!(!s.occluded(&Ray::segment(o, -Vec3::Z, 1.001, 5.0)));
    assert!(s.occluded(&Ray::segment(o, -Vec3::Z, 0.5, 1.5)));
}

#[test]
fn rays_through_shared_edges_and_vertices_are_never_missed() {
    // Every ray aimed exactly at a grid line or vertex (shared by 2 to 6 triangles) must hit.
    let n = 16;
    let s = commit(grid_mesh(n), BuildQuality::High);
    let mut misses = 0;
    let mut total = 0;
    for j in 1..n {
        for i in 1..n {
            for (dx, dy) in [(0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5)] {
                let x = (i as f32 + dx) / n as f32;
                let y = (j as f32 + dy) / n as f32;
                // Slanted rays so the hit point lands exactly on the edge in the plane z = 0.
                for d in [Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.3, -0.2, -1.0)] {
                    let o = Vec3::new(x, y, 0.0) - d;
                    total += 1;
                    if s.intersect(&Ray::new(o, d)).is_none() {
                        misses += 1;
                    }
                }
            }
        }
    }
    assert_eq!(misses, 0, "{misses} of {total} edge rays missed");
}

#[test]
fn invalid_device_config_is_an_error_with_the_config() {
    let err = Device::with_config("threads=abc").unwrap_err();
    assert!(matches!(err, Error::DeviceCreation { .. }), "{err:?}");
    let text = err.to_string();
    assert!(
        text.contains("threads=abc") && text.contains("RTC_ERROR"),
        "{text}"
    );
}

#[test]
fn embree_errors_after_attach_are_reported() {
    // An index past the vertex count is refused before Embree sees it.
    struct Bad;
    impl lumiere::embree::TriangleSource for Bad {
        fn vertices_padded(&self) -> &[Vec3] {
            &[Vec3::ZERO; 4]
        }
        fn vertex_count(&self) -> usize {
            3
        }
        fn triangles(&self) -> &[[u32; 3]] {
            &[[0, 1, 7]]
        }
    }
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::new(&device).unwrap();
    assert!(matches!(
        b.attach_triangles(Arc::new(Bad)),
        Err(Error::InvalidMesh(_))
    ));
}

#[test]
fn memory_limit_turns_a_large_build_into_an_error() {
    let device = Device::with_memory_limit("", 64 * 1024).unwrap();
    let mut b = SceneBuilder::new(&device).unwrap();
    let result = b
        .attach_triangles(Arc::new(grid_mesh(200)))
        .and_then(|_| b.commit().map(|_| ()));
    assert!(
        matches!(result, Err(Error::MemoryLimit { limit: 65536 })),
        "{:?}",
        result.err()
    );
}

fn random_rays(n: usize, seed: u64) -> Vec<Ray> {
    // A tiny LCG: the test needs reproducible rays, not good randomness.
    let mut s = seed;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let o = Vec3::new(next() * 1.4 - 0.2, next() * 1.4 - 0.2, 1.0 + next());
            let target = Vec3::new(next(), next(), 0.0);
            Ray::new(o, (target - o).normalize())
        })
        .collect()
}

#[test]
fn many_threads_agree_with_one() {
    let s = commit(grid_mesh(32), BuildQuality::Medium);
    let rays = random_rays(20_000, 7);
    let serial: Vec<_> = rays
        .iter()
        .map(|r| (s.intersect(r), s.occluded(r)))
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(4)
        .build()
        .unwrap();
    let parallel: Vec<_> = pool.install(|| {
        rays.par_iter()
            .map(|r| (s.intersect(r), s.occluded(r)))
            .collect()
    });
    assert_eq!(serial, parallel);
}

#[test]
fn batched_queries_agree_with_single_rays() {
    let mut s = commit(grid_mesh(32), BuildQuality::Medium);
    // 1003 rays: the last packet is partial. Some rays start below the plane and miss.
    let mut rays = random_rays(1003, 11);
    for r in rays.iter_mut().step_by(5) {
        r.d = -r.d;
    }
    // Both packet widths where the CPU has 16-wide packets; 16 must be refused where it has not.
    let widths: &[usize] = if s.device().native_ray16() {
        &[8, 16]
    } else {
        assert!(s.set_packet_width(16).is_err());
        &[8]
    };
    assert!(s.set_packet_width(4).is_err(), "only 8 and 16 exist");
    for (&width, coherent) in widths.iter().flat_map(|w| [(w, false), (w, true)]) {
        s.set_packet_width(width).unwrap();
        assert_eq!(s.packet_width(), width);
        let mut hits = vec![None; rays.len()];
        s.intersect_batch(&rays, &mut hits, coherent);
        let mut occ = vec![false; rays.len()];
        s.occluded_batch(&rays, &mut occ, coherent);
        for (i, r) in rays.iter().enumerate() {
            let single = s.intersect(r);
            match (single, hits[i]) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    assert_eq!(a.prim_id, b.prim_id, "ray {i}");
                    assert!(
                        (a.t - b.t).abs() <= 1e-6 * a.t.abs(),
                        "ray {i}: {} vs {}",
                        a.t,
                        b.t
                    );
                }
                (a, b) => panic!("ray {i}: single {a:?} vs batch {b:?}"),
            }
            assert_eq!(occ[i], s.occluded(r), "ray {i}");
        }
    }
}

#[test]
fn scene_is_send_and_sync() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<Scene>();
    assert_send_sync::<Device>();
}

#[test]
fn many_devices_and_scenes_are_created_and_dropped_cleanly() {
    // Releasing a scene calls the device's memory monitor; the device's callback state must
    // outlive every scene (this crashed when the device was dropped first).
    for _ in 0..50 {
        let s = commit(grid_mesh(8), BuildQuality::Low);
        assert!(s
            .intersect(&Ray::new(Vec3::new(0.5, 0.5, 1.0), -Vec3::Z))
            .is_some());
        drop(s);
    }
}

/// Embree 3.13.5's `rtcOccluded16` never returns on a compact and robust scene (found on the
/// 14M-triangle render): such scenes must fall back to 8-wide packets and answer like single
/// rays. Traced on a helper thread so that a regression fails here instead of hanging the suite.
#[test]
fn compact_robust_scenes_answer_batched_occlusion() {
    for quality in [BuildQuality::Low, BuildQuality::Medium, BuildQuality::High] {
        let device = Device::new().unwrap();
        let flags = SceneFlags {
            compact: true,
            robust: true,
        };
        let mut b = SceneBuilder::with_options(&device, quality, flags).unwrap();
        b.attach_triangles(Arc::new(grid_mesh(16))).unwrap();
        let mut s = b.commit().unwrap();
        assert_eq!(s.packet_width(), 8, "{quality:?}");
        if device.native_ray16() {
            let e = s.set_packet_width(16).unwrap_err();
            assert!(matches!(e, Error::Unsupported(_)), "{e}");
        }
        let s = Arc::new(s);
        let rays = random_rays(997, 5);
        let (tx, rx) = std::sync::mpsc::channel();
        let (s2, r2) = (Arc::clone(&s), rays.clone());
        std::thread::spawn(move || {
            let mut occ = vec![false; r2.len()];
            s2.occluded_batch(&r2, &mut occ, true);
            let _ = tx.send(occ);
        });
        let occ = rx
            .recv_timeout(std::time::Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("{quality:?}: batched occlusion did not return in 60 s"));
        for (i, r) in rays.iter().enumerate() {
            assert_eq!(occ[i], s.occluded(r), "{quality:?} ray {i}");
        }
    }
}

/// A committed scene of the 4×4 grid on [0,1]², for instancing.
fn grid_scene(device: &Device, flags: SceneFlags) -> Arc<Scene> {
    let mut b = SceneBuilder::with_options(device, BuildQuality::Medium, flags).unwrap();
    b.attach_triangles(Arc::new(grid_mesh(4))).unwrap();
    Arc::new(b.commit().unwrap())
}

#[test]
fn instances_report_their_id_child_ids_world_t_and_object_normal() {
    use glam::Affine3A;
    let device = Device::new().unwrap();
    let child = grid_scene(&device, SceneFlags::default());
    let mut top = SceneBuilder::new(&device).unwrap();
    // Instance 7: the grid stretched 2× in x, lifted to z = 3. Instance 9: mirrored in z and
    // moved to z = -2. A plain triangle as geometry 4 at z = 1, outside the grid's [0,1]² in x.
    top.attach_instance(
        &child,
        &Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, 1.0, 1.0),
            glam::Quat::IDENTITY,
            Vec3::new(0.0, 0.0, 3.0),
        ),
        7,
    )
    .unwrap();
    top.attach_instance(
        &child,
        &Affine3A::from_scale_rotation_translation(
            Vec3::new(1.0, 1.0, -1.0),
            glam::Quat::IDENTITY,
            Vec3::new(0.0, 0.0, -2.0),
        ),
        9,
    )
    .unwrap();
    let tri = TriangleMesh::new(
        vec![
            Vec3::new(5.0, 0.0, 1.0),
            Vec3::new(6.0, 0.0, 1.0),
            Vec3::new(5.0, 1.0, 1.0),
        ],
        vec![[0, 1, 2]],
        None,
        vec![0],
    )
    .unwrap();
    top.attach_triangles_with_id(Arc::new(tri), 4).unwrap();
    let s = top.commit().unwrap();

    // Down onto the stretched grid at x = 1.5 (object x = 0.75): t = 10 - 3 = 7 in world units.
    let h = s
        .intersect(&Ray::new(Vec3::new(1.5, 0.3, 10.0), -Vec3::Z))
        .expect("hits instance 7");
    assert_eq!((h.inst_id, h.geom_id), (7, 0));
    assert!((h.t - 7.0).abs() < 1e-5, "{}", h.t);
    // Object space: the grid's own +z winding normal, not stretched.
    assert!(h.ng.normalize().abs_diff_eq(Vec3::Z, 1e-6), "{}", h.ng);
    // Up onto the mirrored instance from below.
    let h = s
        .intersect(&Ray::new(Vec3::new(0.3, 0.6, -10.0), Vec3::Z))
        .expect("hits instance 9");
    assert_eq!((h.inst_id, h.geom_id), (9, 0));
    assert!((h.t - 8.0).abs() < 1e-5, "{}", h.t);
    let h = s
        .intersect(&Ray::new(Vec3::new(5.2, 0.2, 4.0), -Vec3::Z))
        .expect("hits the plain triangle");
    assert_eq!(
        (h.inst_id, h.geom_id, h.prim_id),
        (lumiere::geometry::NO_INSTANCE, 4, 0)
    );
    assert!(s.occluded(&Ray::segment(Vec3::new(1.5, 0.3, 10.0), -Vec3::Z, 0.0, 7.5)));
    assert!(!s.occluded(&Ray::segment(Vec3::new(1.5, 0.3, 10.0), -Vec3::Z, 0.0, 6.5)));
    // Outside the stretched grid (x = 2.5 > 2): nothing.
    assert!(s
        .intersect(&Ray::new(Vec3::new(2.5, 0.3, 10.0), -Vec3::Z))
        .is_none());
}

#[test]
fn instances_refuse_bad_transforms_foreign_scenes_and_taken_ids() {
    use glam::Affine3A;
    let device = Device::new().unwrap();
    let child = grid_scene(&device, SceneFlags::default());
    let mut top = SceneBuilder::new(&device).unwrap();
    for bad in [
        Affine3A::from_scale(Vec3::new(1.0, 0.0, 1.0)),
        Affine3A::from_translation(Vec3::new(f32::NAN, 0.0, 0.0)),
    ] {
        let e = top.attach_instance(&child, &bad, 0).unwrap_err();
        assert!(matches!(e, Error::InvalidInstance(_)), "{e}");
    }
    let other = Device::new().unwrap();
    let foreign = grid_scene(&other, SceneFlags::default());
    let e = top
        .attach_instance(&foreign, &Affine3A::IDENTITY, 0)
        .unwrap_err();
    assert!(e.to_string().contains("another device"), "{e}");
    top.attach_instance(&child, &Affine3A::IDENTITY, 0).unwrap();
    let e = top
        .attach_instance(&child, &Affine3A::IDENTITY, 0)
        .unwrap_err();
    assert!(matches!(e, Error::Embree { .. }), "{e}");
    assert!(top
        .attach_instance(&child, &Affine3A::IDENTITY, u32::MAX)
        .is_err());
}

/// Scenes of instances trace 8-wide packets (Embree 3.13.5's `rtcOccluded16` hung on one traced
/// by two threads) and refuse 16; their batched answers from several threads agree with single
/// rays. Traced on helper threads so that a regression fails here instead of hanging the suite.
#[test]
fn instanced_scenes_answer_batched_queries_from_many_threads() {
    use glam::Affine3A;
    let device = Device::new().unwrap();
    let flags = SceneFlags {
        robust: true,
        compact: false,
    };
    let child = grid_scene(&device, flags);
    let mut top = SceneBuilder::with_options(&device, BuildQuality::Medium, flags).unwrap();
    for k in 0..9u32 {
        let t = Affine3A::from_scale_rotation_translation(
            Vec3::new(1.0, 1.0 + 0.1 * k as f32, 1.0),
            glam::Quat::from_rotation_z(0.2 * k as f32),
            Vec3::new((k % 3) as f32 * 0.4, (k / 3) as f32 * 0.4, 0.05 * k as f32),
        );
        top.attach_instance(&child, &t, k).unwrap();
    }
    let mut s = top.commit().unwrap();
    assert_eq!(s.packet_width(), 8);
    if device.native_ray16() {
        let e = s.set_packet_width(16).unwrap_err();
        assert!(e.to_string().contains("instances"), "{e}");
    }
    let s = Arc::new(s);
    let rays = random_rays(3001, 13);
    let (tx, rx) = std::sync::mpsc::channel();
    for _ in 0..2 {
        let (s2, r2, tx) = (Arc::clone(&s), rays.clone(), tx.clone());
        std::thread::spawn(move || {
            let mut occ = vec![false; r2.len()];
            let mut hits = vec![None; r2.len()];
            for round in 0..20 {
                s2.occluded_batch(&r2, &mut occ, round % 2 == 0);
                s2.intersect_batch(&r2, &mut hits, round % 2 == 1);
            }
            let _ = tx.send((occ, hits));
        });
    }
    for _ in 0..2 {
        let (occ, hits) = rx
            .recv_timeout(std::time::Duration::from_secs(120))
            .expect("batched queries on instances did not return in 120 s");
        let mut hit_count = 0;
        for (i, r) in rays.iter().enumerate() {
            let single = s.intersect(r);
            hit_count += usize::from(single.is_some());
            assert_eq!(occ[i], s.occluded(r), "ray {i}");
            assert_eq!(
                single.map(|h| (h.inst_id, h.prim_id)),
                hits[i].map(|h| (h.inst_id, h.prim_id)),
                "ray {i}"
            );
        }
        assert!(hit_count > 100, "{hit_count} hits");
    }
}
