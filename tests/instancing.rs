//! Instancing end to end (pbrt-v4 §6.2 and §7.1.4): a scene file placing meshes many times
//! renders the same image as the flattened scene (the same triangles transformed and merged into
//! one mesh) on both backends; surfaces under non-uniform scale and mirroring get the normals of
//! the transformed geometry; emitters of instances are sampled with their world-space areas and
//! light the plane below them as Lambert's closed form says, a mirrored emitter towards the side
//! its front was mirrored to; the vertex colours of an instanced PLY mesh follow its triangles
//! under rotation, stretching and mirroring.

mod common;

use common::{mean_and_sd, polygon_irradiance, radiance, square, PLANE_HALF};
use glam::{DAffine3, DMat3, DQuat, DVec3, Vec3};
use lumiere::accel::{self, Backend, EmbreeOptions, Tracer};
use lumiere::geometry::{Ray, Transform, TriangleMesh};
use lumiere::integrator::{Context, DirectMethod, LightSampler, Settings, Stats, Surface};
use lumiere::metrics::compare;
use lumiere::render::{render, RenderOptions};
use lumiere::scene::{Camera, Material, MeshPart, Placement, Scene, SceneFile};
use std::f64::consts::PI;
use std::sync::Arc;

#[path = "common/temp_dir.rs"]
mod temp_dir;
use temp_dir::TempDir;

/// Standard errors allowed between a mean and its closed form (a false failure has odds ~1e-6).
const Z: f64 = 5.0;
/// Relative floor for f32 sums against the f64 closed form.
const FLOAT_FLOOR: f64 = 1e-5;
/// Independent seeds per receiver point.
const M_SEEDS: u64 = 1500;

fn tracer(backend: Backend, scene: &Scene) -> Box<dyn Tracer> {
    accel::build_instances(backend, &scene.geometry, &EmbreeOptions::default()).unwrap()
}

fn transform(m: DAffine3) -> Transform {
    Transform::new(m).unwrap()
}

// ---------------------------------------------------------------------------------------------
// 10 instances against the flattened scene.

const QUAD_OBJ: &str = "mtllib quad.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\n\
                        usemtl grey\nf 1 4 3 2\n";
const QUAD_MTL: &str = "newmtl grey\nKd 0.6 0.6 0.6\nKs 0.1 0.1 0.1\nNs 20\n";

/// A scene file of 10 placements from three `[[mesh]]` tables (two files): 8 spheres rotated and
/// scaled non-uniformly, a floor quad, an emissive quad (override) and a point light.
fn ten_instance_scene(dir: &TempDir) -> SceneFile {
    lumiere::accel::gen::write_obj(
        &lumiere::accel::gen::displaced_sphere(1500),
        &dir.path("sphere.obj"),
    )
    .unwrap();
    dir.write("quad.obj", QUAD_OBJ);
    dir.write("quad.mtl", QUAD_MTL);
    let mut toml = String::from(
        "[[material]]\nname = \"lamp\"\nke = [6, 5, 4]\n\
         [[material]]\nname = \"clay\"\nkd = [0.7, 0.4, 0.3]\n\
         [[point_light]]\nposition = [2, 6, -3]\nintensity = [20, 20, 20]\n\
         [[mesh]]\nfile = \"quad.obj\"\nscale = [6, 1, 6]\ntranslate = [0, -1.2, 0]\n\
         [[mesh]]\nfile = \"quad.obj\"\nmaterial = \"lamp\"\n\
         rotate = { axis = [1, 0, 0.3], degrees = 160 }\nscale = [0.8, 1, 0.4]\ntranslate = [0.5, 3, 0.5]\n\
         [[mesh]]\nfile = \"sphere.obj\"\n",
    );
    for k in 0..8 {
        let (x, z) = ((k % 4) as f32 * 1.6 - 2.4, (k / 4) as f32 * 1.8 - 0.6);
        toml += &format!(
            "[[mesh.instance]]\ntranslate = [{x}, -0.4, {z}]\n\
             rotate = [{}, {}, {}]\nscale = [{}, {}, 0.6]\n{}",
            10 * k,
            37 * k,
            5 * k,
            0.5 + 0.05 * k as f32,
            0.7 - 0.04 * k as f32,
            if k == 3 { "material = \"clay\"\n" } else { "" }
        );
    }
    let path = dir.write("ten.toml", &toml);
    SceneFile::load(&path).unwrap()
}

/// The scene with every instance's triangles transformed to world space and merged into one
/// mesh, each triangle with the material it has in its instance. (The scene has no mirroring
/// instance, so windings are kept as they are.)
fn flatten(s: &Scene) -> Scene {
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    let mut materials = Vec::new();
    for (i, inst) in s.geometry.instances.iter().enumerate() {
        assert!(!inst.transform.is_mirrored());
        let mesh = &s.geometry.meshes[inst.mesh as usize];
        let base = positions.len() as u32;
        positions.extend(mesh.positions().iter().map(|&p| inst.transform.point(p)));
        indices.extend(mesh.indices().iter().map(|t| t.map(|v| v + base)));
        materials.extend(
            (0..mesh.triangle_count() as u32).map(|p| s.material_index_at(i as u32, p) as u32),
        );
    }
    let mesh = TriangleMesh::new(positions, indices, None, materials).unwrap();
    Scene::new(
        mesh,
        s.materials.clone(),
        s.point_lights.clone(),
        Vec::new(),
    )
    .unwrap()
}

fn image(scene: &Scene, tracer: &dyn Tracer, settings: &Settings) -> lumiere::film::Image {
    let camera = Camera::look_at(
        Vec3::new(0.0, 4.0, -9.0),
        Vec3::new(0.0, 0.0, 0.5),
        Vec3::Y,
        45.0,
        64,
        64,
    )
    .unwrap();
    let ctx = Context::new(scene, tracer, settings.clone());
    let opts = RenderOptions {
        samples: 0..4,
        spp: 4,
        crop: None,
        threads: Some(2),
        progress: false,
        ..Default::default()
    };
    render(&ctx, &camera, &opts, None).unwrap().film.to_image()
}

#[test]
fn ten_instances_render_the_flattened_image_on_both_backends() {
    let dir = TempDir::new("instancing", "ten");
    let file = ten_instance_scene(&dir);
    let scene = file.load_scene(&file.load_options()).unwrap();
    assert_eq!(scene.geometry.instances.len(), 10);
    assert_eq!(scene.geometry.meshes.len(), 2, "quad.obj is loaded once");
    let flat = flatten(&scene);
    assert_eq!(flat.emitters.len(), scene.emitters.len());
    assert_eq!(flat.emitters.len(), 2);
    for (a, b) in scene.emitters.iter().zip(&flat.emitters) {
        assert_eq!((a.p, a.n, a.area, a.le), (b.p, b.n, b.area, b.le));
    }
    for (direct, max_depth) in [(DirectMethod::Area, 1), (DirectMethod::Mis, 2)] {
        let settings = Settings {
            direct,
            samples: 2,
            max_depth,
            ..Settings::default()
        };
        for backend in Backend::ALL {
            let inst = image(&scene, tracer(backend, &scene).as_ref(), &settings);
            let reference = image(&flat, tracer(backend, &flat).as_ref(), &settings);
            let m = compare(&inst, &reference).unwrap();
            let mean: f64 = reference.data.iter().map(|p| p.x as f64).sum::<f64>()
                / reference.data.len() as f64;
            assert!(
                mean > 0.01,
                "{backend} {direct}: the image is black ({mean})"
            );
            assert!(
                m.rel_mse <= 1e-6,
                "{backend} {direct} depth {max_depth}: relMSE {} against the flattened scene",
                m.rel_mse
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Normals under non-uniform scale and mirroring.

/// One triangle with tilted vertex normals, in the plane z = 0.
fn normal_triangle() -> TriangleMesh {
    let n = [
        Vec3::new(0.3, 0.0, 1.0).normalize(),
        Vec3::new(0.0, -0.4, 1.0).normalize(),
        Vec3::new(-0.2, 0.2, 1.0).normalize(),
    ];
    TriangleMesh::new(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        vec![[0, 1, 2]],
        Some(n.to_vec()),
        vec![0],
    )
    .unwrap()
}

fn one_instance(mesh: TriangleMesh, t: Transform, material: Material) -> Scene {
    Scene::instanced(
        vec![MeshPart {
            mesh: Arc::new(mesh),
            material_base: 0,
        }],
        vec![Placement {
            mesh: 0,
            transform: t,
            material: None,
        }],
        vec![material],
        vec![],
        vec![],
    )
    .unwrap()
}

#[test]
fn normals_follow_non_uniform_scale_and_mirroring() {
    let grey = Material {
        kd: Vec3::splat(0.5),
        ..Material::new("grey")
    };
    let rot = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    for mirror in [1.0, -1.0] {
        let m = DAffine3::from_scale_rotation_translation(
            DVec3::new(3.0 * mirror, 1.0, 0.25),
            rot,
            DVec3::new(1.0, -2.0, 0.5),
        );
        let scene = one_instance(normal_triangle(), transform(m), grey.clone());
        let normal_matrix: DMat3 = m.matrix3.inverse().transpose();
        let world = |p: DVec3| m.transform_point3(p);
        let [a, b, c] = [DVec3::ZERO, DVec3::X, DVec3::Y].map(world);
        let winding = (b - a).cross(c - a).normalize();
        // The transformed object normal (+z) points against the world winding when mirrored.
        let carried = (normal_matrix * DVec3::Z).normalize();
        assert!((winding.dot(carried) - mirror).abs() < 1e-9);
        for backend in Backend::ALL {
            let t = tracer(backend, &scene);
            for side in [1.0, -1.0] {
                let target = world(DVec3::new(0.25, 0.35, 0.0));
                let o = target + side * 2.0 * winding + DVec3::new(0.1, 0.0, 0.0);
                let ray = Ray::new(o.as_vec3(), (target - o).as_vec3());
                let hit = t.intersect(&ray).expect("the ray hits the triangle");
                assert_eq!((hit.inst_id, hit.prim_id), (0, 0));
                let s = Surface::new(&scene, &ray, &hit);
                let p = s.p.as_dvec3();
                assert!((p - target).length() < 1e-5, "{backend}: {p} vs {target}");
                // ng: the world triangle's normal, towards the viewer.
                let ng = s.ng.as_dvec3();
                assert!((ng - side * winding).length() < 1e-5, "{backend}: {ng}");
                assert!(ng.dot(b - a).abs() < 1e-5 && ng.dot(c - a).abs() < 1e-5);
                // ns: the inverse transpose of the interpolated vertex normal, on ng's side.
                let (u, v) = (f64::from(hit.u), f64::from(hit.v));
                let nv = normal_triangle().normals().unwrap().to_vec();
                let n_obj = ((1.0 - u - v) * nv[0].as_dvec3()
                    + u * nv[1].as_dvec3()
                    + v * nv[2].as_dvec3())
                .normalize();
                let mut ns = (normal_matrix * n_obj).normalize();
                if ns.dot(ng) < 0.0 {
                    ns = -ns;
                }
                assert!(
                    (s.ns.as_dvec3() - ns).length() < 1e-5,
                    "{backend}: {}",
                    s.ns
                );
                // The front is the side the object's +z was carried to.
                assert_eq!(s.front, carried.dot(-ray.d.as_dvec3()) > 0.0, "{backend}");
                assert_eq!(s.front, side * mirror > 0.0, "{backend}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Emitters of instances.

/// The receiver plane (mesh 0, material 0) and a square lamp of edge `side` in the plane z = 0
/// emitting along `n` in its own space (mesh 1, material 1), placed by `lamps`.
fn lamp_scene(lamps: &[DAffine3], n: Vec3, side: f32, le: Vec3, albedo: Vec3) -> Scene {
    let s = PLANE_HALF;
    let plane = TriangleMesh::new(
        vec![
            Vec3::new(-s, -s, 0.0),
            Vec3::new(s, -s, 0.0),
            Vec3::new(s, s, 0.0),
            Vec3::new(-s, s, 0.0),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
        None,
        vec![0, 0],
    )
    .unwrap();
    let q = square(Vec3::ZERO, n, side);
    let lamp = TriangleMesh::new(q.to_vec(), vec![[0, 1, 2], [0, 2, 3]], None, vec![0, 0]).unwrap();
    let mut placements = vec![Placement {
        mesh: 0,
        transform: Transform::IDENTITY,
        material: None,
    }];
    placements.extend(lamps.iter().map(|&m| Placement {
        mesh: 1,
        transform: transform(m),
        material: None,
    }));
    Scene::instanced(
        vec![
            MeshPart {
                mesh: Arc::new(plane),
                material_base: 0,
            },
            MeshPart {
                mesh: Arc::new(lamp),
                material_base: 1,
            },
        ],
        placements,
        vec![
            Material {
                kd: albedo,
                ..Material::new("plane")
            },
            Material {
                ke: le,
                ..Material::new("light")
            },
        ],
        vec![],
        vec![],
    )
    .unwrap()
}

/// The world corners of lamp instance `k` (instance `k + 1` of the scene).
fn lamp_corners(scene: &Scene, m: &DAffine3, side: f32, n: Vec3) -> Vec<DVec3> {
    let _ = scene;
    square(Vec3::ZERO, n, side)
        .iter()
        .map(|p| m.transform_point3(p.as_dvec3()))
        .collect()
}

/// Checks the renderer's radiance at receiver points (camera ray straight down) against
/// ρ/π · L_e · E(p) with `exact_e`, within Z standard errors.
fn check_radiance(
    scene: &Scene,
    method: DirectMethod,
    le: Vec3,
    albedo: Vec3,
    exact_e: impl Fn(DVec3) -> f64,
) {
    for backend in Backend::ALL {
        let t = tracer(backend, scene);
        let ctx = Context::new(
            scene,
            t.as_ref(),
            Settings {
                direct: method,
                samples: 16,
                seed: 3,
                ..Settings::default()
            },
        );
        for p in [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.7, 0.4, 0.0),
            Vec3::new(-1.5, 1.0, 0.0),
        ] {
            let mut stats = Stats::default();
            let (mean, sd) = mean_and_sd(&ctx, p, M_SEEDS, &mut stats);
            let exact = albedo.as_dvec3() * le.as_dvec3() * (exact_e(p.as_dvec3()) / PI);
            for ch in 0..3 {
                let tol = Z * sd[ch] / (M_SEEDS as f64).sqrt() + FLOAT_FLOOR * exact[ch].abs();
                assert!(
                    (mean[ch] - exact[ch]).abs() <= tol,
                    "{backend} {method} at {p}: channel {ch}: {} vs exact {} (tolerance {tol})",
                    mean[ch],
                    exact[ch]
                );
            }
        }
    }
}

#[test]
fn instanced_emitters_have_world_areas_and_light_the_plane_as_lambert_says() {
    let (le, albedo) = (Vec3::new(2.0, 3.0, 1.0), Vec3::new(0.8, 0.5, 0.2));
    let side = 0.5;
    // Two placements of one lamp facing down; the second stretched 2× along x (non-uniform).
    let lamps = [
        DAffine3::from_translation(DVec3::new(-0.6, 0.0, 1.0)),
        DAffine3::from_scale_rotation_translation(
            DVec3::new(2.0, 1.0, 1.0),
            DQuat::from_rotation_z(0.4),
            DVec3::new(0.8, 0.3, 1.2),
        ),
    ];
    let scene = lamp_scene(&lamps, Vec3::NEG_Z, side, le, albedo);
    assert_eq!(scene.emitters.len(), 4, "two triangles per placement");
    let quarter = f64::from(side * side) / 2.0;
    for (e, (inst, area)) in scene.emitters.iter().zip([
        (1, quarter),
        (1, quarter),
        (2, 2.0 * quarter),
        (2, 2.0 * quarter),
    ]) {
        assert_eq!(e.instance, inst);
        assert!((f64::from(e.area) - area).abs() < 1e-6 * area, "{e:?}");
        assert!(e.n.abs_diff_eq(Vec3::NEG_Z, 1e-6), "{e:?}");
    }
    // Power-proportional selection: the stretched lamp's triangles twice as often.
    let lights = LightSampler::new(&scene);
    let pmf: Vec<f64> = (0..4).map(|i| f64::from(lights.emitter_pmf(i))).collect();
    assert!((pmf.iter().sum::<f64>() - 1.0).abs() < 1e-6);
    for (i, want) in [1.0 / 6.0, 1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0]
        .iter()
        .enumerate()
    {
        assert!((pmf[i] - want).abs() < 1e-6, "pmf {pmf:?}");
    }
    let corners: Vec<Vec<DVec3>> = lamps
        .iter()
        .map(|m| lamp_corners(&scene, m, side, Vec3::NEG_Z))
        .collect();
    let exact_e = |p: DVec3| {
        corners
            .iter()
            .map(|q| polygon_irradiance(p, DVec3::Z, q))
            .sum::<f64>()
    };
    for method in [
        DirectMethod::Area,
        DirectMethod::SolidAngle,
        DirectMethod::Mis,
    ] {
        check_radiance(&scene, method, le, albedo, exact_e);
    }
}

#[test]
fn a_mirrored_emitter_emits_towards_the_side_its_front_was_mirrored_to() {
    let (le, albedo) = (Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.6, 0.6, 0.6));
    let side = 0.8;
    // The lamp emits along +z in its own space. Mirrored in z and lifted to z = 1 its corners do
    // not move in x and y, so its world winding normal is still +z, but its front now faces the
    // plane below: it lights the plane. Merely lifted, it faces up and the plane stays dark.
    let mirrored = DAffine3::from_translation(DVec3::new(0.0, 0.0, 1.0))
        * DAffine3::from_scale(DVec3::new(1.0, 1.0, -1.0));
    let lifted = DAffine3::from_translation(DVec3::new(0.0, 0.0, 1.0));
    let scene = lamp_scene(&[mirrored], Vec3::Z, side, le, albedo);
    assert!(scene
        .emitters
        .iter()
        .all(|e| e.n.abs_diff_eq(Vec3::NEG_Z, 1e-6)));
    let corners = lamp_corners(&scene, &mirrored, side, Vec3::Z);
    let winding = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
    assert!(winding.z > 0.0, "the world winding still points up");
    for method in [DirectMethod::Area, DirectMethod::Cosine, DirectMethod::Mis] {
        check_radiance(&scene, method, le, albedo, |p| {
            polygon_irradiance(p, DVec3::Z, &corners)
        });
    }
    // Seen from below it glows, from above it is dark.
    for backend in Backend::ALL {
        let t = tracer(backend, &scene);
        for (o, d, glows) in [
            (Vec3::new(0.1, 0.1, 0.5), Vec3::Z, true),
            (Vec3::new(0.1, 0.1, 2.0), Vec3::NEG_Z, false),
        ] {
            let ray = Ray::new(o, d);
            let hit = t.intersect(&ray).unwrap();
            assert_eq!(hit.inst_id, 1);
            let s = Surface::new(&scene, &ray, &hit);
            let want = if glows { le } else { Vec3::ZERO };
            assert_eq!(s.le(&scene), want, "{backend} from {o}");
        }
    }
    let up = lamp_scene(&[lifted], Vec3::Z, side, le, albedo);
    check_radiance(&up, DirectMethod::Area, le, albedo, |_| 0.0);
}

// ---------------------------------------------------------------------------------------------
// Vertex colours of instanced meshes.

/// The albedo at object-space x = -1 and x = +1 of the coloured quad (linear in between).
const RHO_LEFT: Vec3 = Vec3::new(0.9, 0.1, 0.3);
const RHO_RIGHT: Vec3 = Vec3::new(0.1, 0.8, 0.3);

fn rho(x_object: f64) -> DVec3 {
    let t = (x_object + 1.0) / 2.0;
    RHO_LEFT.as_dvec3() * (1.0 - t) + RHO_RIGHT.as_dvec3() * t
}

#[test]
fn vertex_colours_of_an_instanced_ply_follow_their_triangles() {
    let dir = TempDir::new("instancing", "colours");
    // The quad [-1, 1]² in z = 0, facing +z, its colours a gradient along its own x.
    let mut ply = String::from(
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
         property float z\nproperty float red\nproperty float green\nproperty float blue\n\
         element face 2\nproperty list uchar int vertex_indices\nend_header\n",
    );
    for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let c = rho(x).as_vec3();
        ply += &format!("{x} {y} 0 {} {} {}\n", c.x, c.y, c.z);
    }
    ply += "3 0 1 2\n3 0 2 3\n";
    dir.write("c.ply", &ply);
    // An uncoloured mesh first, out of the way: colours are looked up in the hit instance's mesh.
    dir.write("quad.obj", QUAD_OBJ);
    dir.write("quad.mtl", QUAD_MTL);
    let light = (Vec3::new(0.3, 0.2, 3.0), Vec3::new(10.0, 20.0, 30.0));
    // Instance 0 turned by 90° about z after a (1.5, 0.5) stretch: object x runs along world y.
    // Instance 1 mirrored in x, with an override material whose kd the colours replace.
    let path = dir.write(
        "colours.toml",
        &format!(
            "[[material]]\nname = \"clay\"\nkd = [0.2, 0.2, 0.2]\nks = [0.1, 0.1, 0.1]\nns = 10\n\
             [[point_light]]\nposition = [{}, {}, {}]\nintensity = [{}, {}, {}]\n\
             [[mesh]]\nfile = \"quad.obj\"\ntranslate = [10, 0, -1]\n\
             [[mesh]]\nfile = \"c.ply\"\n\
             [[mesh.instance]]\ntranslate = [-2, 0, 0]\n\
             rotate = {{ axis = [0, 0, 1], degrees = 90 }}\nscale = [1.5, 0.5, 1]\n\
             [[mesh.instance]]\ntranslate = [2, 0, 0]\nscale = [-1, 1, 1]\n\
             material = \"clay\"\n",
            light.0.x, light.0.y, light.0.z, light.1.x, light.1.y, light.1.z
        ),
    );
    let file = SceneFile::load(&path).unwrap();
    let scene = file.load_scene(&file.load_options()).unwrap();
    assert_eq!(scene.geometry.meshes.len(), 2);
    assert!(scene.geometry.meshes[0].colors().is_none());
    assert!(scene.geometry.meshes[1].colors().is_some());
    assert!(scene.geometry.instances[2].transform.is_mirrored());
    // The object-space x of world point w on each instance.
    let x_object = [|w: DVec3| w.y / 1.5, |w: DVec3| -(w.x - 2.0)];
    let points: [Vec<Vec3>; 2] = [
        (0..25)
            .map(|k| {
                Vec3::new(
                    -2.0 + 0.18 * (k % 5) as f32 - 0.36,
                    0.28 * (k / 5) as f32 - 0.56,
                    0.0,
                )
            })
            .map(|p| p * Vec3::new(1.0, 2.4, 1.0))
            .collect(),
        (0..25)
            .map(|k| {
                Vec3::new(
                    2.0 + 0.4 * (k % 5) as f32 - 0.8,
                    0.4 * (k / 5) as f32 - 0.8,
                    0.0,
                )
            })
            .collect(),
    ];
    for backend in Backend::ALL {
        let t = tracer(backend, &scene);
        for direct in [DirectMethod::Area, DirectMethod::Mis] {
            let ctx = Context::new(
                &scene,
                t.as_ref(),
                Settings {
                    direct,
                    samples: 4,
                    max_depth: 1,
                    ..Settings::default()
                },
            );
            let mut stats = Stats::default();
            // Colour instances 1 and 2 of the scene.
            for (inst, pts) in points.iter().enumerate() {
                for (k, &p) in pts.iter().enumerate() {
                    let got = radiance(&ctx, p, k as u64, &mut stats);
                    let d = light.0.as_dvec3() - p.as_dvec3();
                    let r2 = d.length_squared();
                    let cos = d.z / r2.sqrt();
                    let albedo = rho(x_object[inst](p.as_dvec3()));
                    // Instance 1's override adds a glossy lobe: f = ρ/π + ks (n+2)/(2π) cos^n α.
                    let glossy = if inst == 1 {
                        let wo = DVec3::Z;
                        let wi = d / r2.sqrt();
                        let r = DVec3::new(-wo.x, -wo.y, wo.z);
                        0.1 * 12.0 / (2.0 * PI) * r.dot(wi).max(0.0).powi(10)
                    } else {
                        0.0
                    };
                    let exact =
                        (albedo / PI + DVec3::splat(glossy)) * light.1.as_dvec3() * (cos / r2);
                    let err = ((got - exact).abs() / exact).max_element();
                    assert!(
                        err < 2e-5,
                        "{backend} {direct} colour instance {inst} at {p}: {got} vs {exact}"
                    );
                }
            }
        }
    }
}
