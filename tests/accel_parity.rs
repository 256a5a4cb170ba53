//! Backend parity: the same seeded rays (coherent camera rays, incoherent bounce rays, shadow
//! segments with `tfar`, and rays aimed exactly at shared edges and vertices) through Embree, the
//! pure-Rust BVH and a brute-force loop over every triangle with the same watertight test.
//!
//! Agreement means: both hit or both miss; the same primitive, or, where two triangles tie at a
//! shared edge or vertex, the same `t`; `t` within [`T_REL`]; for the same primitive, the same
//! barycentrics, normal and ids; the same occlusion answers.

use glam::Vec3;
use lumiere::accel::gen::displaced_sphere;
use lumiere::accel::{
    self, AccelError, Backend, BruteForceTracer, BvhQuality, EmbreeOptions, EmbreeTracer,
    ObvhsTracer, Tracer,
};
use lumiere::accel_bench::{camera_rays, random_rays, shadow_rays};
use lumiere::embree::SceneFlags;
use lumiere::geometry::{Hit, Ray, TriangleMesh};
use lumiere::sampling::Rng;
use std::sync::Arc;

/// Relative tolerance on `t` between backends (Embree's Plücker test rounds differently). It is
/// relative to `max(t, |o| / |d|)`: a hit just off the ray's origin carries the rounding of
/// coordinates of size `|o|`, not of `t` (bounce rays leave surfaces at t ≈ 1e-5 and less).
const T_REL: f32 = 1e-5;
/// Absolute tolerance on barycentrics for the same primitive.
const UV_ABS: f32 = 1e-4;
/// Relative tolerance on the unnormalized normal: edge vectors of small triangles lose digits
/// to cancellation (Embree's robust mode computes them in another order).
const NG_REL: f32 = 1e-4;
/// Rays per set: enough to cross every small mesh many times, fast in a debug build.
const RAYS: usize = 2_500;
const SEED: u64 = 7;

fn sphere() -> Arc<TriangleMesh> {
    Arc::new(displaced_sphere(2_000))
}

/// Random triangles in the unit cube, of all sizes and orientations; many overlap.
fn soup() -> Arc<TriangleMesh> {
    let mut rng = Rng::new(SEED, 99, 0);
    let mut p = Vec::new();
    for _ in 0..300 {
        let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
        let s = 0.02 + 0.3 * rng.next_f32();
        for _ in 0..3 {
            let q = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5;
            p.push(c + s * q);
        }
    }
    let n = p.len() / 3;
    let idx = (0..n as u32)
        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect();
    Arc::new(TriangleMesh::new(p, idx, None, vec![0; n]).unwrap())
}

/// An n × n grid of unit quads in the plane z = 0, two triangles each, all edges shared.
const GRID: u32 = 16;
fn grid() -> Arc<TriangleMesh> {
    let v = |i: u32, j: u32| i * (GRID + 1) + j;
    let p = (0..=GRID)
        .flat_map(|i| (0..=GRID).map(move |j| Vec3::new(j as f32, i as f32, 0.0)))
        .collect();
    let mut idx = Vec::new();
    for i in 0..GRID {
        for j in 0..GRID {
            idx.push([v(i, j), v(i, j + 1), v(i + 1, j + 1)]);
            idx.push([v(i, j), v(i + 1, j + 1), v(i + 1, j)]);
        }
    }
    let n = idx.len();
    Arc::new(TriangleMesh::new(p, idx, None, vec![0; n]).unwrap())
}

/// Rays that pass exactly through the grid's interior vertices, edge midpoints and diagonal
/// midpoints, from above and below, straight and slanted: where a non-watertight test leaks.
/// (The outer border is left out: a ray exactly on a mesh's silhouette may go either way.)
fn edge_rays() -> Vec<Ray> {
    let mut rays = Vec::new();
    for k in 1..(2 * GRID) {
        for l in 1..(2 * GRID) {
            let target = Vec3::new(k as f32 * 0.5, l as f32 * 0.5, 0.0);
            for d in [
                Vec3::new(0.0, 0.0, -1.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(0.3, -0.2, -1.0),
                Vec3::new(-0.25, 0.5, 1.0),
            ] {
                rays.push(Ray::new(target - 3.0 * d, d));
            }
        }
    }
    rays
}

/// Named ray sets.
type RaySets = Vec<(&'static str, Vec<Ray>)>;

fn all_sets(mesh: &TriangleMesh) -> RaySets {
    vec![
        ("camera", camera_rays(mesh, 48, 48)),
        ("random", random_rays(mesh, RAYS, SEED)),
        ("shadow", shadow_rays(mesh, RAYS, SEED)),
    ]
}

/// Whether two hit distances along `ray` agree within [`T_REL`] of the ray's scale.
fn close(ray: &Ray, a: f32, b: f32) -> bool {
    let scale = a.abs().max(b.abs()).max(ray.o.length() / ray.d.length());
    (a - b).abs() <= T_REL * scale
}

/// Why `got` disagrees with `want`, or `None` if it agrees.
fn disagreement(ray: &Ray, want: Option<&Hit>, got: Option<&Hit>) -> Option<String> {
    match (want, got) {
        (None, None) => None,
        (Some(w), Some(g)) => {
            if !close(ray, w.t, g.t) {
                return Some(format!("t {} vs {}", w.t, g.t));
            }
            if g.geom_id != 0 {
                return Some(format!("geom_id {}", g.geom_id));
            }
            if w.prim_id != g.prim_id {
                return None; // a tie on a shared edge or vertex: t agrees, either is right
            }
            if (w.u - g.u).abs() > UV_ABS || (w.v - g.v).abs() > UV_ABS {
                return Some(format!("uv ({}, {}) vs ({}, {})", w.u, w.v, g.u, g.v));
            }
            if (w.ng - g.ng).length() > NG_REL * w.ng.length() {
                return Some(format!("ng {:?} vs {:?}", w.ng, g.ng));
            }
            None
        }
        (w, g) => Some(format!(
            "hit {:?} vs {:?}",
            w.map(|h| h.prim_id),
            g.map(|h| h.prim_id)
        )),
    }
}

/// Traces every set through `reference` and `tracer`, single and batched, and returns the
/// disagreements (at most a few, formatted) and how many rays hit.
fn compare(
    mesh_name: &str,
    sets: &[(&str, Vec<Ray>)],
    reference: &dyn Tracer,
    tracer: &dyn Tracer,
) -> (Vec<String>, usize) {
    let mut problems = Vec::new();
    let mut hits = 0;
    for (set, rays) in sets {
        let mut batch = vec![None; rays.len()];
        tracer.intersect_batch(rays, &mut batch, *set == "camera");
        let mut occ = vec![false; rays.len()];
        tracer.occluded_batch(rays, &mut occ, false);
        for (i, ray) in rays.iter().enumerate() {
            let want = reference.intersect(ray);
            hits += usize::from(want.is_some());
            let got = tracer.intersect(ray);
            let what = format!("{mesh_name}/{set} ray {i} ({ray:?}) {}", tracer.name());
            if let Some(why) = disagreement(ray, want.as_ref(), got.as_ref()) {
                problems.push(format!("{what}: {why}"));
            }
            if let Some(why) = disagreement(ray, got.as_ref(), batch[i].as_ref()) {
                problems.push(format!("{what} batched: {why}"));
            }
            let want_occ = reference.occluded(ray);
            if tracer.occluded(ray) != want_occ || occ[i] != want_occ {
                problems.push(format!("{what}: occluded should be {want_occ}"));
            }
            if want.is_some() != want_occ {
                problems.push(format!("{what}: reference hit and occlusion disagree"));
            }
        }
    }
    (problems, hits)
}

/// Embree with `RTC_SCENE_FLAG_ROBUST`, which (unlike its default) promises watertight edges.
fn robust() -> EmbreeOptions {
    EmbreeOptions {
        flags: SceneFlags {
            robust: true,
            compact: false,
        },
        ..EmbreeOptions::default()
    }
}

/// Compares Embree (default and robust), the BVH (default and spatial-split presets) with brute
/// force on `sets`; `watertight_sets` are traced only by the tracers that promise watertightness
/// (Embree's default build does not: it leaks on some rays through shared edges).
fn check(mesh_name: &str, mesh: Arc<TriangleMesh>, sets: RaySets, watertight_sets: RaySets) {
    let reference = BruteForceTracer::new(Arc::clone(&mesh));
    let all: Vec<_> = sets.iter().chain(&watertight_sets).cloned().collect();
    let tracers: Vec<(Box<dyn Tracer>, &RaySets)> = vec![
        (
            accel::build(
                Backend::Embree,
                Arc::clone(&mesh),
                &EmbreeOptions::default(),
            )
            .unwrap(),
            &sets,
        ),
        (
            Box::new(EmbreeTracer::build(Arc::clone(&mesh), &robust()).unwrap()),
            &all,
        ),
        (
            Box::new(ObvhsTracer::build_with(Arc::clone(&mesh), BvhQuality::Slow).unwrap()),
            &all,
        ),
    ]
    .into_iter()
    .chain(Backend::ALL[1..].iter().map(|&b| {
        (
            accel::build(b, Arc::clone(&mesh), &EmbreeOptions::default()).unwrap(),
            &all,
        )
    }))
    .collect();
    for (tracer, sets) in &tracers {
        let total: usize = sets.iter().map(|(_, r)| r.len()).sum();
        let (problems, hits) = compare(mesh_name, sets, &reference, tracer.as_ref());
        // The sets must exercise both answers, or agreement would prove little.
        assert!(
            hits > total / 20 && hits < total,
            "{mesh_name}: {hits} of {total} rays hit"
        );
        assert!(
            problems.is_empty(),
            "{} disagreements, first ones:\n{}",
            problems.len(),
            problems[..problems.len().min(10)].join("\n")
        );
    }
}

#[test]
fn sphere_agrees() {
    let mesh = sphere();
    let sets = all_sets(&mesh);
    check("sphere", mesh, sets, Vec::new());
}

#[test]
fn soup_agrees() {
    let mesh = soup();
    let sets = all_sets(&mesh);
    check("soup", mesh, sets, Vec::new());
}

#[test]
fn grid_with_shared_edges_agrees_and_never_leaks() {
    let mesh = grid();
    let sets = all_sets(&mesh);
    check(
        "grid",
        Arc::clone(&mesh),
        sets,
        vec![("edges", edge_rays())],
    );
    // Every edge ray crosses the grid's interior: none may slip through.
    let bvh = ObvhsTracer::build(mesh).unwrap();
    let leaks = edge_rays()
        .iter()
        .filter(|r| bvh.intersect(r).is_none())
        .count();
    assert_eq!(leaks, 0, "rays through shared edges missed the grid");
}

#[test]
fn shadow_rays_stop_before_tfar_and_start_after_tnear() {
    let mesh = grid();
    let bvh = ObvhsTracer::build(Arc::clone(&mesh)).unwrap();
    let embree = accel::build(Backend::Embree, mesh, &EmbreeOptions::default()).unwrap();
    let o = Vec3::new(3.3, 4.6, 2.0);
    let d = Vec3::new(0.0, 0.0, -4.0); // the plane is at t = 0.5
    for (tnear, tfar, blocked) in [
        (0.0, 0.49, false),
        (0.0, 0.51, true),
        (0.51, 1.0, false),
        (0.49, 1.0, true),
    ] {
        let ray = Ray::segment(o, d, tnear, tfar);
        assert_eq!(bvh.occluded(&ray), blocked, "bvh [{tnear}, {tfar}]");
        assert_eq!(embree.occluded(&ray), blocked, "embree [{tnear}, {tfar}]");
        assert_eq!(bvh.intersect(&ray).is_some(), blocked);
    }
}

/// The comparison itself must be able to fail: a tracer that shifts `t` or swaps primitives is
/// caught.
#[test]
fn the_comparison_catches_a_wrong_tracer() {
    struct Wrong(BruteForceTracer);
    impl Tracer for Wrong {
        fn intersect(&self, ray: &Ray) -> Option<Hit> {
            self.0.intersect(ray).map(|mut h| {
                h.t *= 1.0 + 1e-4;
                h
            })
        }
        fn occluded(&self, ray: &Ray) -> bool {
            self.0.occluded(ray)
        }
        fn name(&self) -> String {
            "wrong".into()
        }
    }
    let mesh = sphere();
    let sets = all_sets(&mesh);
    let reference = BruteForceTracer::new(Arc::clone(&mesh));
    let (problems, _) = compare(
        "sphere",
        &sets,
        &reference,
        &Wrong(BruteForceTracer::new(mesh)),
    );
    assert!(!problems.is_empty());
}

#[test]
fn backend_names_parse_and_unknown_ones_list_the_valid_values() {
    for b in Backend::ALL {
        assert_eq!(b.name().parse::<Backend>().unwrap(), b);
    }
    let err = "optix".parse::<Backend>().unwrap_err();
    assert!(matches!(err, AccelError::UnknownBackend(_)));
    let msg = err.to_string();
    assert!(
        msg.contains("embree") && msg.contains("bvh") && msg.contains("optix"),
        "{msg}"
    );
}

/// A scene of instances: the sphere six times (rotated, stretched, one mirrored), the soup twice
/// and the grid once untransformed (Embree attaches that one directly).
fn instanced_scene() -> lumiere::geometry::Instances {
    use glam::{DAffine3, DQuat, DVec3};
    use lumiere::geometry::{Instance, Instances, Transform};
    let t = |s: DVec3, axis: DVec3, angle: f64, at: DVec3| {
        Transform::new(DAffine3::from_scale_rotation_translation(
            s,
            DQuat::from_axis_angle(axis.normalize(), angle),
            at,
        ))
        .unwrap()
    };
    let mut instances = Vec::new();
    for k in 0..6 {
        let kf = k as f64;
        let mirror = if k == 4 { -1.0 } else { 1.0 };
        instances.push(Instance {
            mesh: 0,
            transform: t(
                DVec3::new(0.5 + 0.2 * kf, 1.0, 0.7) * DVec3::new(mirror, 1.0, 1.0),
                DVec3::new(1.0, kf, 2.0),
                0.5 * kf,
                DVec3::new(2.5 * (kf - 2.5), 0.3 * kf, 1.0),
            ),
        });
    }
    for k in 0..2 {
        instances.push(Instance {
            mesh: 1,
            transform: t(
                DVec3::splat(1.5),
                DVec3::Y,
                1.0 + k as f64,
                DVec3::new(-3.0 + 6.0 * k as f64, -3.0, 0.0),
            ),
        });
    }
    instances.push(Instance {
        mesh: 2,
        transform: Transform::IDENTITY,
    });
    Instances::new(vec![sphere(), soup(), grid()], instances).unwrap()
}

/// Every instance's triangles in world space, merged, with each flattened triangle's (instance,
/// triangle).
fn flattened(g: &lumiere::geometry::Instances) -> (Arc<TriangleMesh>, Vec<(u32, u32)>) {
    let (mut p, mut idx, mut ids) = (Vec::new(), Vec::new(), Vec::new());
    for (i, inst) in g.instances.iter().enumerate() {
        let mesh = &g.meshes[inst.mesh as usize];
        let base = p.len() as u32;
        p.extend(mesh.positions().iter().map(|&v| inst.transform.point(v)));
        idx.extend(mesh.indices().iter().map(|t| t.map(|v| v + base)));
        ids.extend((0..mesh.triangle_count() as u32).map(|prim| (i as u32, prim)));
    }
    let n = idx.len();
    (
        Arc::new(TriangleMesh::new(p, idx, None, vec![0; n]).unwrap()),
        ids,
    )
}

/// Embree's instances and the BVH's two levels against brute force over the flattened scene:
/// the same (instance, triangle), the same `t` and hit point (within [`T_REL`] of the ray's
/// scale); between the two backends also the same object-space normal; single and batched; the
/// same occlusion.
#[test]
fn instanced_scenes_agree_on_instance_primitive_and_t() {
    let g = instanced_scene();
    let (flat, ids) = flattened(&g);
    let reference = BruteForceTracer::new(Arc::clone(&flat));
    let sets = all_sets(&flat);
    let tracers: Vec<Box<dyn Tracer>> = vec![
        accel::build_instances(Backend::Embree, &g, &EmbreeOptions::default()).unwrap(),
        Box::new(EmbreeTracer::build_instances(&g, &robust()).unwrap()),
        accel::build_instances(Backend::Obvhs, &g, &EmbreeOptions::default()).unwrap(),
    ];
    let mut hits_total = 0;
    let mut problems = Vec::new();
    for (set, rays) in &sets {
        let mut batches = Vec::new();
        for t in &tracers {
            let mut hits = vec![None; rays.len()];
            t.intersect_batch(rays, &mut hits, *set == "camera");
            let mut occ = vec![false; rays.len()];
            t.occluded_batch(rays, &mut occ, false);
            batches.push((hits, occ));
        }
        for (i, ray) in rays.iter().enumerate() {
            let want = reference.intersect(ray);
            hits_total += usize::from(want.is_some());
            let want_occ = reference.occluded(ray);
            let mut answers = Vec::new();
            for (k, t) in tracers.iter().enumerate() {
                let what = format!("{set} ray {i} ({ray:?}) {}", t.name());
                let got = t.intersect(ray);
                if got != batches[k].0[i] {
                    problems.push(format!("{what}: batched {:?} vs {got:?}", batches[k].0[i]));
                }
                if t.occluded(ray) != want_occ || batches[k].1[i] != want_occ {
                    problems.push(format!("{what}: occluded should be {want_occ}"));
                }
                match (want, got) {
                    (None, None) => {}
                    (Some(w), Some(g)) => {
                        if !close(ray, w.t, g.t) {
                            problems.push(format!("{what}: t {} vs {}", w.t, g.t));
                        }
                        let (inst, prim) = ids[w.prim_id as usize];
                        if (g.inst_id, g.prim_id) == (inst, prim) {
                            // The same point of the world triangle: barycentrics of small
                            // triangles far from the origin carry the rounding of the
                            // coordinates, so the points are compared, within t's tolerance.
                            let [a, b, c] = flat.triangle(w.prim_id);
                            let at = |u: f32, v: f32| (1.0 - u - v) * a + u * b + v * c;
                            let gap = (at(w.u, w.v) - at(g.u, g.v)).length();
                            let scale = (w.t.abs() * ray.d.length()).max(ray.o.length());
                            if gap > T_REL * scale {
                                problems.push(format!(
                                    "{what}: uv ({}, {}) vs ({}, {}): points {gap} apart",
                                    w.u, w.v, g.u, g.v
                                ));
                            }
                            answers.push(g);
                        }
                        // Else a tie on a shared edge: t agrees, either is right.
                    }
                    (w, g) => problems.push(format!(
                        "{what}: hit {:?} vs {:?}",
                        w.map(|h| ids[h.prim_id as usize]),
                        g.map(|h| (h.inst_id, h.prim_id))
                    )),
                }
            }
            // Object-space normals agree between the backends (the reference's are in world space).
            if let Some(first) = answers.first() {
                for a in &answers[1..] {
                    if (a.inst_id, a.prim_id) == (first.inst_id, first.prim_id)
                        && (a.ng - first.ng).length() > NG_REL * first.ng.length()
                    {
                        problems.push(format!("{set} ray {i}: ng {} vs {}", a.ng, first.ng));
                    }
                }
            }
        }
    }
    let total: usize = sets.iter().map(|(_, r)| r.len()).sum();
    assert!(
        hits_total > total / 20 && hits_total < total,
        "{hits_total} of {total} rays hit"
    );
    assert!(
        problems.is_empty(),
        "{} disagreements, first ones:\n{}",
        problems.len(),
        problems[..problems.len().min(10)].join("\n")
    );
}

/// Bad input through one backend: it must build or refuse with an error (never panic), and
/// answer exactly as brute force does (a correct miss where nothing can be hit).
fn bad_input(backend: Backend) {
    let build = |mesh: &Arc<TriangleMesh>| {
        accel::build(backend, Arc::clone(mesh), &EmbreeOptions::default())
            .unwrap_or_else(|e| panic!("{backend}: building failed: {e}"))
    };
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    // Rays a renderer must survive: NaN or infinite origins and directions, a zero direction,
    // an empty or NaN range, and ordinary rays.
    let down = Vec3::new(0.0, 0.0, -1.0);
    let mut rays = vec![
        Ray::new(Vec3::new(0.3, 0.3, 1.0), down),
        Ray::new(Vec3::new(5.0, 5.0, 1.0), down),
        Ray::new(Vec3::splat(nan), down),
        Ray::new(Vec3::new(0.3, 0.3, 1.0), Vec3::splat(nan)),
        Ray::new(Vec3::new(0.3, inf, 1.0), down),
        Ray::new(Vec3::new(0.3, 0.3, 1.0), Vec3::new(0.0, inf, -1.0)),
        Ray::new(Vec3::new(0.3, 0.3, 1.0), Vec3::ZERO),
        Ray::segment(Vec3::new(0.3, 0.3, 1.0), down, 2.0, 1.0),
        Ray::segment(Vec3::new(0.3, 0.3, 1.0), down, nan, 5.0),
        Ray::segment(Vec3::new(0.3, 0.3, 1.0), down, 0.0, nan),
    ];
    rays.extend(random_rays(&grid(), 200, SEED));
    let check = |what: &str, mesh: Arc<TriangleMesh>| {
        let tracer = build(&mesh);
        let reference = BruteForceTracer::new(Arc::clone(&mesh));
        let mut batch = vec![None; rays.len()];
        tracer.intersect_batch(&rays, &mut batch, false);
        let mut occ = vec![false; rays.len()];
        tracer.occluded_batch(&rays, &mut occ, false);
        for (i, ray) in rays.iter().enumerate() {
            let (want, got) = (reference.intersect(ray), tracer.intersect(ray));
            let ctx = format!("{backend} {what} ray {i} {ray:?}");
            // Finite rays must agree with brute force; for non-finite ones any answer that
            // does not panic is acceptable only if it is a miss or a real hit.
            if let Some(why) = disagreement(ray, want.as_ref(), got.as_ref()) {
                let finite = ray.o.is_finite() && ray.d.is_finite() && !ray.tnear.is_nan();
                assert!(!finite, "{ctx}: {why}");
                if let Some(g) = got {
                    assert!(g.t.is_finite() && g.ng.is_finite(), "{ctx}: {g:?}");
                }
            }
            assert_eq!(got.is_some(), batch[i].is_some(), "{ctx}: batched");
            assert_eq!(tracer.occluded(ray), occ[i], "{ctx}: occluded batched");
        }
    };

    // Empty: no triangles at all.
    let empty = Arc::new(TriangleMesh::new(Vec::new(), Vec::new(), None, Vec::new()).unwrap());
    check("empty", empty);
    // Only degenerate triangles: repeated corners, collinear corners, all one point.
    let p = vec![
        Vec3::ZERO,
        Vec3::X,
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(0.3, 0.3, 0.0),
    ];
    let degenerate = vec![[0, 0, 1], [0, 1, 2], [3, 3, 3], [1, 1, 1]];
    let n = degenerate.len();
    check(
        "degenerate",
        Arc::new(TriangleMesh::new(p, degenerate, None, vec![0; n]).unwrap()),
    );
    // Only NaN and infinite triangles.
    let p = vec![Vec3::splat(nan), Vec3::X, Vec3::Y, Vec3::new(inf, 0.0, 0.0)];
    let bad = vec![[0, 1, 2], [3, 1, 2], [0, 3, 0]];
    check(
        "non-finite",
        Arc::new(TriangleMesh::new(p, bad, None, vec![0; 3]).unwrap()),
    );
    // The grid with NaN, infinite and degenerate triangles mixed in: the good ones still hit.
    let g = grid();
    let mut p = g.positions().to_vec();
    let mut idx = g.indices().to_vec();
    let base = p.len() as u32;
    p.extend([
        Vec3::splat(nan),
        Vec3::new(1.0, inf, 0.0),
        Vec3::new(3.5, 3.5, 0.5),
    ]);
    idx.extend([
        [base, 0, 1],
        [base + 1, 2, 3],
        [base + 2, base + 2, base + 2],
        [5, 5, 6],
    ]);
    let n = idx.len();
    check(
        "mixed",
        Arc::new(TriangleMesh::new(p, idx, None, vec![0; n]).unwrap()),
    );
    // 2^31 and u32::MAX as vertex indices: the mesh refuses them before any backend sees them.
    for index in [1u32 << 31, u32::MAX] {
        let e = TriangleMesh::new(vec![Vec3::ZERO; 3], vec![[0, 1, index]], None, vec![0])
            .unwrap_err()
            .to_string();
        assert!(e.contains(&index.to_string()), "{e}");
    }
}

/// One bad-input test per backend (item by item in [`bad_input`]).
macro_rules! bad_input_tests {
    ($($name:ident: $backend:expr,)*) => {$(
        #[test]
        fn $name() {
            bad_input($backend);
        }
    )*};
}

bad_input_tests! {
    bad_input_embree: Backend::Embree,
    bad_input_obvhs: Backend::Obvhs,
    bad_input_obvhs_bvh2: Backend::ObvhsBvh2,
    bad_input_bvh: Backend::Bvh,
    bad_input_parry: Backend::Parry,
    bad_input_parry_ploc: Backend::ParryPloc,
}

/// Triangle counts whose ids do not fit a `u32` are a clear error for every pure-Rust backend
/// (2^31 triangles fit; building them needs ~200 GiB, so only the count check is run).
#[test]
fn triangle_counts_beyond_u32_are_refused() {
    use lumiere::accel::leaves::check_triangle_count;
    assert!(check_triangle_count(1 << 31).is_ok());
    let e = check_triangle_count(u32::MAX as usize)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&u32::MAX.to_string()) && e.contains("at most"),
        "{e}"
    );
}

/// Rendered images: through every backend, equal to Embree's within relMSE [`IMAGE_REL_MSE`]
/// for direct light (the Cornell box, MIS; a generated 2·10^5-triangle displaced sphere under a
/// point light) and for path tracing at depth 3 on both. Embree's barycentrics differ from the
/// shared triangle test's in the last bits; the path-traced Cornell box holds because a shading
/// point on the light counts the light as on its plane within the point's rounding error
/// (`LightSampler::any_above`; with a strict test its relMSE was 3.9e-5).
#[test]
fn rendered_images_agree() {
    use std::process::Command;
    const IMAGE_REL_MSE: f64 = 1e-6;
    let dir = std::env::temp_dir().join(format!("lumiere-accel-images-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let lumiere = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_lumiere"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "lumiere {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let rel_mse = |a: &std::path::Path, b: &std::path::Path| {
        let json = lumiere(&[
            "compare",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["rel_mse"].as_f64().unwrap()
    };
    let sphere = dir.join("sphere.ply");
    lumiere(&[
        "gen",
        "--triangles",
        "200000",
        "--out",
        sphere.to_str().unwrap(),
    ]);
    let cornell = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.toml");
    let direct: &[&str] = &["--direct", "mis", "--samples", "1", "--max-depth", "1"];
    let path: &[&str] = &["--direct", "mis", "--samples", "1", "--max-depth", "3"];
    let light: &[&str] = &["--point-light", "3,3,3,20,20,20"];
    let sphere = sphere.to_str().unwrap();
    let scenes: [(&str, &str, Vec<&str>); 4] = [
        ("cornell-direct", cornell, direct.to_vec()),
        ("sphere-direct", sphere, [light, direct].concat()),
        ("sphere-path", sphere, [light, path].concat()),
        ("cornell-path", cornell, path.to_vec()),
    ];
    for (name, scene, extra) in scenes {
        let image = |backend: Backend| {
            let out = dir.join(format!("{name}-{backend}.exr"));
            let mut args = vec![
                "render",
                scene,
                "--size",
                "64x64",
                "--spp",
                "4",
                "--quiet",
                "--accel",
                backend.name(),
                "--out",
                out.to_str().unwrap(),
            ];
            args.extend_from_slice(&extra);
            lumiere(&args);
            out
        };
        let embree = image(Backend::Embree);
        for backend in Backend::ALL[1..].iter().copied() {
            let got = image(backend);
            let e = rel_mse(&got, &embree);
            assert!(
                e <= IMAGE_REL_MSE,
                "{name} through {backend}: relMSE {e:e} against Embree's image"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
