//! Many views from one load (`--cameras`, `--orbit`, `--layers`, `--frames`, `--resume`):
//! camera files against the `.toml` camera and their round trip, axis conventions, the first-hit
//! layers against closed forms and against Embree's own hits, shards, resume after Ctrl-C, and
//! every bad input with its message.

#[path = "common/cli.rs"]
mod cli;
use cli::lumiere;

mod common;
#[path = "common/temp_dir.rs"]
mod temp_dir;

use glam::Vec3;
use lumiere::accel::{build_instances, Backend, EmbreeOptions, EmbreeTracer};
use lumiere::dataset::exr_layers::{read_channels, write_layers, ChannelData};
use lumiere::dataset::layers::NO_ID;
use lumiere::dataset::{CameraList, LayerFilm, ALL_LAYERS};
use lumiere::film::read_image;
use lumiere::geometry::TriangleMesh;
use lumiere::integrator::{Context, DirectMethod, Settings};
use lumiere::render::{render_with_layers, RenderOptions};
use lumiere::scene::{load_scene_file, Camera, Material, Scene, SceneFile};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use temp_dir::TempDir;

fn ok(args: &[&str]) {
    let o = lumiere(args);
    assert!(
        o.status.success(),
        "lumiere {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Runs and expects a failure whose message contains every one of `needles`.
fn fails_with(args: &[&str], needles: &[&str]) -> String {
    let o = lumiere(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "lumiere {args:?} succeeded");
    for n in needles {
        assert!(err.contains(n), "lumiere {args:?}: {n:?} not in {err:?}");
    }
    err
}

fn cornell() -> String {
    format!("{}/scenes/cornell-box.toml", env!("CARGO_MANIFEST_DIR"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// relMSE of `a` against `b` over every channel: mean of (a − b)² / (b² + 1e-2).
fn rel_mse(a: &Path, b: &Path) -> f64 {
    let (a, b) = (read_image(a).unwrap(), read_image(b).unwrap());
    assert_eq!((a.width, a.height), (b.width, b.height));
    let mut sum = 0.0;
    for (p, q) in a.data.iter().zip(&b.data) {
        for c in 0..3 {
            let (p, q) = (f64::from(p[c]), f64::from(q[c]));
            sum += (p - q).powi(2) / (q * q + 1e-2);
        }
    }
    sum / (3 * a.data.len()) as f64
}

/// The Cornell box camera of `scenes/cornell-box.toml` as a transforms.json frame: the eye at
/// (278, 273, −800) looking towards +z with +y up, so the camera's right is −x and its back
/// (OpenGL +Z) is −z; square image, so the horizontal field of view is the vertical one.
const CORNELL_FOV_DEGREES: f64 = 39.3077;
fn cornell_transforms(file_path: &str) -> String {
    let angle_x = CORNELL_FOV_DEGREES.to_radians();
    format!(
        r#"{{"camera_angle_x": {angle_x}, "frames": [{{"file_path": "{file_path}",
        "transform_matrix": [[-1, 0, 0, 278], [0, 1, 0, 273], [0, 0, -1, -800], [0, 0, 0, 1]]}}]}}"#
    )
}

#[test]
fn a_transforms_frame_and_the_toml_camera_render_the_same_image() {
    let t = TempDir::new("dataset", "toml-json");
    let json = t.write("transforms.json", &cornell_transforms("./view"));
    let toml = t.write(
        "cameras.toml",
        &format!("[[camera]]\neye = [278, 273, -800]\nlook_at = [278, 273, 0]\nup = [0, 1, 0]\nfov = {CORNELL_FOV_DEGREES}\nfile_path = \"view\"\n"),
    );
    let common = [
        "--size",
        "96x96",
        "--spp",
        "8",
        "--view-format",
        "exr",
        "--quiet",
    ];
    for (cams, dir) in [(&json, "a"), (&toml, "b")] {
        let mut args = vec![
            "render",
            &*cornell().leak(),
            "--cameras",
            s(cams),
            "--out-dir",
        ];
        let d = t.path(dir);
        args.push(Box::leak(d.to_str().unwrap().to_string().into_boxed_str()));
        args.extend(common);
        ok(&args);
    }
    let e = rel_mse(&t.path("a/view.exr"), &t.path("b/view.exr"));
    eprintln!("relMSE transforms.json against .toml camera: {e:e}");
    assert!(
        e <= 1e-6,
        "relMSE {e:e} between the transforms.json and the .toml camera"
    );
    // And both are the scene's own camera, rendered the usual way.
    let single = t.path("single.exr");
    ok(&[
        "render",
        &cornell(),
        "--size",
        "96x96",
        "--spp",
        "8",
        "--out",
        s(&single),
        "--quiet",
    ]);
    let e = rel_mse(&t.path("a/view.exr"), &single);
    eprintln!("relMSE transforms.json against the scene's camera: {e:e}");
    assert!(e <= 1e-6, "relMSE {e:e} against the single-camera render");
}

#[test]
fn transforms_json_round_trips_exactly() {
    let t = TempDir::new("dataset", "round-trip");
    // Global camera_angle_x, a frame with its own fl_x / cx / w / h, NeRF-style paths without
    // extensions, a uniform scale and values that need all 17 digits.
    let src = t.write(
        "in.json",
        r#"{"camera_angle_x": 0.6911112070083618, "camera_model": "OPENCV", "k1": 0, "w": 40, "h": 30,
        "frames": [
          {"file_path": "./train/r_0", "transform_matrix": [[-0.9999021887779236, 0.004192245192825794, -0.013345719315111637, -0.05379832163453102], [-0.013988681137561798, -0.2996590733528137, 0.95394366979599, 3.845470428466797], [-4.656612873077393e-10, 0.9540371894836426, 0.29968830943107605, 1.2080823183059692], [0, 0, 0, 1]]},
          {"file_path": "./train/r_1", "fl_x": 52.25, "fl_y": 51.5, "cx": 19.75, "cy": 15.125, "w": 40, "h": 30,
           "transform_matrix": [[0, 0, 2, 8], [2, 0, 0, 1], [0, 2, 0, 0.1], [0, 0, 0, 1]]}
        ]}"#,
    );
    let a = CameraList::read(&src, None, (512, 512)).unwrap();
    assert_eq!(a.views.len(), 2);
    assert_eq!(a.views[1].intrinsics.fl_y, 51.5);
    let out = t.path("out.json");
    let outputs = vec![
        (
            "./train/r_0.png".to_string(),
            Some("./train/r_0.layers.exr".to_string()),
        ),
        ("./train/r_1.png".to_string(), None),
    ];
    a.write(&out, &outputs).unwrap();
    let b = CameraList::read(&out, None, (512, 512)).unwrap();
    for (va, vb) in a.views.iter().zip(&b.views) {
        assert_eq!(va.transform, vb.transform);
        assert_eq!(va.intrinsics, vb.intrinsics);
        assert_eq!(va.camera, vb.camera);
    }
    assert_eq!(b.views[0].file_path, "./train/r_0.png");
    // Reading what was written and writing it again changes nothing.
    let again = t.path("again.json");
    b.write(&again, &outputs).unwrap();
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(
        doc["frames"][0]["layers_file_path"],
        "./train/r_0.layers.exr"
    );
    assert_eq!(doc["k1"], 0);
}

/// A unit square at `centre`, facing +z (towards a camera on the +z axis).
fn quad(
    positions: &mut Vec<Vec3>,
    indices: &mut Vec<[u32; 3]>,
    materials: &mut Vec<u32>,
    centre: Vec3,
    half: Vec3,
    m: u32,
) {
    let b = positions.len() as u32;
    let (hx, hy) = (Vec3::new(half.x, 0.0, 0.0), Vec3::new(0.0, half.y, 0.0));
    positions.extend([
        centre - hx - hy,
        centre + hx - hy,
        centre + hx + hy,
        centre - hx + hy,
    ]);
    indices.extend([[b, b + 1, b + 2], [b, b + 2, b + 3]]);
    materials.extend([m, m]);
}

#[test]
fn axes_a_marker_at_plus_x_is_on_the_right_and_plus_y_is_up() {
    let t = TempDir::new("dataset", "axes");
    // Emissive markers: red at +X, green at +Y, on the plane z = 0, seen from (0, 0, 5).
    t.write(
        "m.mtl",
        "newmtl red\nKd 0 0 0\nKe 1 0 0\nnewmtl green\nKd 0 0 0\nKe 0 1 0\n",
    );
    t.write(
        "m.obj",
        "mtllib m.mtl\nv 1.2 -0.3 0\nv 1.8 -0.3 0\nv 1.8 0.3 0\nv 1.2 0.3 0\nv -0.3 1.2 0\nv 0.3 1.2 0\nv 0.3 1.8 0\nv -0.3 1.8 0\nusemtl red\nf 1 2 3\nf 1 3 4\nusemtl green\nf 5 6 7\nf 5 7 8\n",
    );
    let cams = t.write(
        "transforms.json",
        r#"{"camera_angle_x": 1.2, "frames": [{"file_path": "v", "transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]}]}"#,
    );
    let dir = t.path("out");
    ok(&[
        "render",
        s(&t.path("m.obj")),
        "--cameras",
        s(&cams),
        "--out-dir",
        s(&dir),
        "--size",
        "64x64",
        "--spp",
        "4",
        "--view-format",
        "exr",
        "--quiet",
    ]);
    let img = read_image(&dir.join("v.exr")).unwrap();
    let px = |x: u32, y: u32| img.data[(y * img.width + x) as usize];
    let (mut red, mut green) = (Vec::new(), Vec::new());
    for y in 0..64 {
        for x in 0..64 {
            let p = px(x, y);
            if p.x > 0.5 {
                red.push((x, y));
            }
            if p.y > 0.5 {
                green.push((x, y));
            }
        }
    }
    assert!(!red.is_empty() && !green.is_empty());
    // Red: right of the centre column, about the middle row. Green: above the middle row
    // (row 0 is the top), about the centre column.
    assert!(
        red.iter().all(|&(x, y)| x > 40 && (24..40).contains(&y)),
        "{red:?}"
    );
    assert!(
        green.iter().all(|&(x, y)| y < 24 && (24..40).contains(&x)),
        "{green:?}"
    );
}

/// The settings of the layer tests: the area estimator, one light sample, the camera vertex
/// only (the layers come from the camera hits; the RGB is not what these tests check).
fn first_hit_settings() -> Settings {
    Settings {
        direct: DirectMethod::Area,
        samples: 1,
        max_depth: 1,
        ..Settings::default()
    }
}

/// The half plane x ≤ 0 of z = 0 (x from −50 to 0, y from −50 to 50), diffuse.
fn half_plane() -> (Scene, EmbreeTracer) {
    let (mut p, mut i, mut m) = (Vec::new(), Vec::new(), Vec::new());
    quad(
        &mut p,
        &mut i,
        &mut m,
        Vec3::new(-25.0, 0.0, 0.0),
        Vec3::new(25.0, 50.0, 0.0),
        0,
    );
    let mesh = TriangleMesh::new(p, i, None, m).unwrap();
    let mats = vec![Material {
        kd: Vec3::new(0.25, 0.5, 0.75),
        ..Material::new("plane")
    }];
    let lights = vec![lumiere::scene::PointLight {
        position: Vec3::new(-1.0, 0.0, 3.0),
        intensity: Vec3::splat(10.0),
    }];
    let scene = Scene::new(mesh, mats, lights, Vec::new()).unwrap();
    let tracer = EmbreeTracer::build(Arc::clone(&scene.mesh), &EmbreeOptions::default()).unwrap();
    (scene, tracer)
}

/// The layers of a render at `spp`.
fn layers_of(ctx: &Context, camera: &Camera, spp: u32) -> LayerFilm {
    let mut film = LayerFilm::new(camera.width(), camera.height());
    let opts = RenderOptions {
        samples: 0..spp,
        spp,
        error_batches: 1,
        ..RenderOptions::default()
    };
    let out = render_with_layers(ctx, camera, &opts, None, Some(&mut film)).unwrap();
    assert!(!out.cancelled);
    film
}

#[test]
fn depth_distance_normal_and_alpha_against_closed_forms() {
    let (scene, tracer) = half_plane();
    let settings = first_hit_settings();
    let ctx = Context::new(&scene, &tracer, settings);
    // Looking straight down from height d, with an off-centre principal point and non-square
    // pixels, so that most pixels are far off the axis.
    let d = 3.5f64;
    let (w, h) = (48u32, 36u32);
    let (fx, fy, cx, cy) = (30.0f64, 27.5f64, 24.0f64, 16.25f64);
    let camera = Camera::from_frame(
        Vec3::new(0.0, 0.0, d as f32),
        [Vec3::X, Vec3::Y, Vec3::NEG_Z],
        [fx as f32, fy as f32],
        [cx as f32, cy as f32],
        w,
        h,
    )
    .unwrap();
    let spp = 16;
    let film = layers_of(&ctx, &camera, spp);
    let mut hit_pixels = 0;
    for y in 0..h {
        for x in 0..w {
            let p = film.pixel(x, y);
            // The pixel-centre ray's direction: (sx, sy, −1) in camera axes, world axes here.
            let sx = (f64::from(x) + 0.5 - cx) / fx;
            let sy = (cy - f64::from(y) - 0.5) / fy;
            if x < w / 2 {
                hit_pixels += 1;
                // Depth along the axis is the height; distance along the ray d·|(sx, sy, 1)|.
                let depth = f64::from(p.depth);
                assert!((depth - d).abs() <= 1e-5 * d, "({x}, {y}) depth {depth}");
                let dist = d * (1.0 + sx * sx + sy * sy).sqrt();
                let got = f64::from(p.distance);
                assert!(
                    (got - dist).abs() <= 1e-5 * dist,
                    "({x}, {y}) distance {got}, want {dist}"
                );
                let pos = p.position.as_dvec3();
                assert!(
                    (pos - glam::DVec3::new(d * sx, d * sy, 0.0)).length() <= 1e-5 * dist,
                    "({x}, {y}) position {pos}"
                );
                assert!(
                    (f64::from(p.normal.length()) - 1.0).abs() <= 1e-6,
                    "({x}, {y}) |N| {}",
                    p.normal.length()
                );
                assert!((p.normal - Vec3::Z).length() < 1e-6);
                assert!((p.mean_albedo() - Vec3::new(0.25, 0.5, 0.75)).length() < 1e-6);
                assert_eq!(p.material, 0);
                // The pixel lies wholly left of x = 0: every sample hits.
                assert_eq!(p.alpha(), 1.0, "({x}, {y})");
            } else {
                assert_eq!(p.alpha(), 0.0, "({x}, {y})");
                assert!(p.depth.is_infinite() && p.prim == NO_ID);
            }
            assert_eq!(p.samples, spp);
        }
    }
    // Exactly half the frame is covered.
    let mean_alpha: f64 = film
        .pixels()
        .iter()
        .map(|p| f64::from(p.alpha()))
        .sum::<f64>()
        / f64::from(w * h);
    assert_eq!(mean_alpha, 0.5);
    assert_eq!(hit_pixels, w * h / 2);
}

#[test]
fn ids_are_embrees_hits_of_the_pixel_centre_rays_and_stay_u32_in_the_exr() {
    let path = format!(
        "{}/scenes/cornell-instances.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let file = SceneFile::load(Path::new(&path)).unwrap();
    let scene = load_scene_file(&file, &file.load_options()).unwrap();
    let tracer =
        build_instances(Backend::Embree, &scene.geometry, &EmbreeOptions::default()).unwrap();
    let settings = first_hit_settings();
    let ctx = Context::new(&scene, tracer.as_ref(), settings);
    let c = &file.camera;
    let camera = Camera::look_at(
        Vec3::from(c.eye.unwrap()),
        Vec3::from(c.look_at.unwrap()),
        Vec3::from(c.up.unwrap_or([0.0, 1.0, 0.0])),
        c.fov.unwrap_or(40.0),
        64,
        48,
    )
    .unwrap();
    let film = layers_of(&ctx, &camera, 4);
    let (mut insts, mut hits) = (std::collections::BTreeSet::new(), 0);
    for y in 0..48 {
        for x in 0..64 {
            let p = film.pixel(x, y);
            let ray = camera.generate_ray(x as f32 + 0.5, y as f32 + 0.5);
            match tracer.intersect(&ray) {
                Some(hit) => {
                    assert_eq!((p.prim, p.inst), (hit.prim_id, hit.inst_id), "({x}, {y})");
                    assert_eq!(
                        p.material as usize,
                        scene.material_index_at(hit.inst_id, hit.prim_id)
                    );
                    insts.insert(hit.inst_id);
                    hits += 1;
                }
                None => assert_eq!((p.prim, p.inst, p.material), (NO_ID, NO_ID, NO_ID)),
            }
        }
    }
    assert!(
        insts.len() >= 2 && hits > 1000,
        "instances {insts:?}, {hits} hits"
    );
    // Through the EXR: ids come back as u32 channels, equal; floats as they were.
    let t = TempDir::new("dataset", "ids");
    let exr = t.path("l.exr");
    write_layers(&exr, &film, &ALL_LAYERS).unwrap();
    let channels = read_channels(&exr).unwrap();
    let get = |name: &str| &channels.iter().find(|(n, _)| n == name).unwrap().1;
    let prims: Vec<u32> = film.pixels().iter().map(|p| p.prim).collect();
    assert_eq!(get("primId"), &ChannelData::U32(prims));
    let insts: Vec<u32> = film.pixels().iter().map(|p| p.inst).collect();
    assert_eq!(get("instanceId"), &ChannelData::U32(insts));
    let depth: Vec<f32> = film.pixels().iter().map(|p| p.depth).collect();
    assert_eq!(get("Z"), &ChannelData::F32(depth));
    for name in [
        "N.X",
        "N.Y",
        "N.Z",
        "Nunit.X",
        "Nunit.Y",
        "Nunit.Z",
        "A",
        "distance",
        "P.X",
        "albedo.R",
        "materialId",
    ] {
        assert!(channels.iter().any(|(n, _)| n == name), "{name} missing");
    }
}

/// Every file under `dir` (relative path, bytes), sorted.
fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    out.sort();
    out
}

fn orbit_args<'a>(dir: &'a str, n: &'a str, extra: &[&'a str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "render",
        &cornell(),
        "--orbit",
        n,
        "--out-dir",
        dir,
        "--size",
        "40x32",
        "--spp",
        "4",
        "--layers",
        "depth,normal,prim-id,alpha",
        "--quiet",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn run(args: &[String]) {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(&a);
}

#[test]
fn frame_shards_merged_by_listing_are_one_run() {
    let t = TempDir::new("dataset", "shards");
    let (one, parts) = (t.path("one"), t.path("parts"));
    run(&orbit_args(s(&one), "5", &[]));
    run(&orbit_args(s(&parts), "5", &["--frames", "0..2"]));
    run(&orbit_args(s(&parts), "5", &["--frames", "2.."]));
    let (a, b) = (files(&one), files(&parts));
    assert_eq!(
        a.len(),
        5 * 2 + 1,
        "{:?}",
        a.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for (x, y) in a.iter().zip(&b) {
        assert!(
            x.1 == y.1,
            "{} differs between the shards and one run",
            x.0.display()
        );
    }
    // The written transforms.json loads back with the images' paths.
    let list = CameraList::read(&one.join("transforms.json"), None, (1, 1)).unwrap();
    assert_eq!(list.views[3].file_path, "r_003.png");
    assert_eq!(
        (list.views[3].intrinsics.w, list.views[3].intrinsics.h),
        (40, 32)
    );
}

#[test]
fn stats_give_each_views_cpu_wait_and_page_faults() {
    let t = TempDir::new("dataset", "stats");
    let (dir, stats) = (t.path("v"), t.path("s.json"));
    run(&orbit_args(s(&dir), "3", &["--stats", s(&stats)]));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let views = v["views"].as_array().unwrap();
    assert_eq!(views.len(), 3, "{v}");
    for view in views {
        let num = |k: &str| view[k].as_f64().unwrap_or_else(|| panic!("{k}: {view}"));
        assert!(num("cpu_seconds") > 0.0, "{view}");
        assert!(num("wait_seconds") >= 0.0, "{view}");
        assert!(view["minor_faults"].is_u64(), "{view}");
    }
    let seconds = &v["seconds"];
    for k in [
        "render_cpu",
        "render_wait",
        "before_views_cpu",
        "before_views_wait",
    ] {
        assert!(seconds[k].as_f64().is_some_and(|x| x >= 0.0), "{k}: {v}");
    }
}

#[test]
fn resume_after_ctrl_c_finishes_the_set_identical_to_one_run() {
    let t = TempDir::new("dataset", "resume");
    let (one, cut) = (t.path("one"), t.path("cut"));
    let heavy = |dir: &Path| {
        let mut a = orbit_args(s(dir), "24", &[]);
        let i = a.iter().position(|x| x == "40x32").unwrap();
        a[i] = "96x96".into();
        let j = a.iter().position(|x| x == "4").unwrap();
        a[j] = "64".into();
        a
    };
    run(&heavy(&one));
    let args = heavy(&cut);
    let mut child = Command::new(env!("CARGO_BIN_EXE_lumiere"))
        .args(&args)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Interrupt once a few views are written.
    let start = std::time::Instant::now();
    while !cut.join("r_002.png").exists() {
        assert!(start.elapsed().as_secs() < 120, "no view written");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    Command::new("sh")
        .args(["-c", &format!("kill -INT {}", child.id())])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    let written = files(&cut);
    eprintln!("after SIGINT: {status:?}, {} files written", written.len());
    if status.code() == Some(130) {
        // Every file there is one of the uninterrupted run's, whole; no temporary file is left.
        let reference = files(&one);
        for (name, bytes) in &written {
            let r = reference.iter().find(|(n, _)| n == name);
            assert!(
                r.is_some_and(|r| &r.1 == bytes),
                "{} is not the uninterrupted run's",
                name.display()
            );
        }
        assert!(
            written.len() < reference.len(),
            "the interrupt came after the last view"
        );
    } else {
        assert!(status.success(), "{status:?}");
    }
    let mut resume = args.clone();
    resume.push("--resume".into());
    run(&resume);
    let (a, b) = (files(&one), files(&cut));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.0, y.0);
        assert!(x.1 == y.1, "{} differs after --resume", x.0.display());
    }
}

/// A transforms.json of one frame with `global` and `frame` spliced into the document and the
/// frame (each a JSON fragment ending in a comma, or empty).
fn one_frame(global: &str, frame: &str, matrix: &str) -> String {
    format!(
        r#"{{{global} "frames": [{{{frame} "file_path": "v", "transform_matrix": {matrix}}}]}}"#
    )
}

const IDENTITY: &str = "[[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]";

#[test]
fn bad_camera_files_and_options_get_clear_errors_and_nothing_written_is_lost() {
    let t = TempDir::new("dataset", "bad");
    let dir = t.path("out");
    std::fs::create_dir_all(&dir).unwrap();
    let keep = dir.join("v.png");
    std::fs::write(&keep, b"an earlier view").unwrap();
    let angle = r#""camera_angle_x": 0.8,"#;
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            r#"{"camera_angle_x": 0.8}"#.into(),
            vec!["frames", "missing"],
        ),
        (
            one_frame("", "", IDENTITY),
            vec!["frame 0", "fl_x", "camera_angle_x"],
        ),
        (
            one_frame(r#""camera_angle_x": "wide","#, "", IDENTITY),
            vec!["camera_angle_x", "\"wide\" is not a number"],
        ),
        (
            one_frame(angle, r#""fl_x": [1],"#, IDENTITY),
            vec!["frame 0", "fl_x", "not a number"],
        ),
        (
            format!(r#"{{{angle} "frames": [{{"transform_matrix": {IDENTITY}}}]}}"#),
            vec!["frame 0", "file_path", "missing"],
        ),
        (
            format!(r#"{{{angle} "frames": [{{"file_path": "v"}}]}}"#),
            vec!["frame 0", "transform_matrix", "missing"],
        ),
        (
            one_frame(angle, "", "[[1,0,0,0],[0,1,0,\"x\"],[0,0,1,5],[0,0,0,1]]"),
            vec!["transform_matrix", "row 1, column 3", "not a number"],
        ),
        (
            one_frame(angle, "", "[[1,0,0,0],[0,1,0,0],[0,0,1,1e999],[0,0,0,1]]"),
            vec!["not valid JSON"],
        ),
        (
            one_frame(angle, "", "[[1,0,0,0],[0,1,0,0],[0,0,0,5],[0,0,0,1]]"),
            vec!["frame 0", "transform_matrix", "singular"],
        ),
        (
            one_frame(angle, "", "[[1,0.2,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]"),
            vec!["frame 0", "transform_matrix", "shear"],
        ),
        (
            one_frame(angle, "", "[[2,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]"),
            vec!["transform_matrix", "uniform scale"],
        ),
        (
            one_frame(angle, "", "[[-1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]"),
            vec!["transform_matrix", "mirrors"],
        ),
        (
            one_frame(angle, "", "[[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,1,1]]"),
            vec!["transform_matrix", "last row"],
        ),
        (
            one_frame(r#""camera_angle_x": 0,"#, "", IDENTITY),
            vec!["camera_angle_x", "(0, 180) degrees"],
        ),
        (
            one_frame(r#""camera_angle_x": 3.1416,"#, "", IDENTITY),
            vec!["camera_angle_x", "(0, 180) degrees"],
        ),
        (
            one_frame("", r#""fl_x": 0,"#, IDENTITY),
            vec!["frame 0", "fl_x", "positive"],
        ),
        (
            one_frame(angle, r#""w": 64, "h": 48,"#, IDENTITY),
            vec!["frame 0", "w", "64x48", "--size is 32x32"],
        ),
        (
            one_frame(angle, r#""w": 32,"#, IDENTITY),
            vec!["frame 0", "h", "missing"],
        ),
        (
            one_frame(&format!(r#"{angle} "k1": 0.01,"#), "", IDENTITY),
            vec!["k1", "distortion"],
        ),
        (
            one_frame(
                &format!(r#"{angle} "camera_model": "OPENCV_FISHEYE","#),
                "",
                IDENTITY,
            ),
            vec!["camera_model", "OPENCV_FISHEYE", "pinhole"],
        ),
        (
            format!(
                r#"{{{angle} "frames": [{{"file_path": "./v", "transform_matrix": {IDENTITY}}}, {{"file_path": "v.png", "transform_matrix": {IDENTITY}}}]}}"#
            ),
            vec!["frame 1", "file_path", "as frame 0 does"],
        ),
        (
            one_frame(angle, r#""file_path": "../up","#, IDENTITY)
                .replace(r#""file_path": "v", "#, ""),
            vec!["file_path", "relative path"],
        ),
    ];
    for (k, (text, needles)) in cases.iter().enumerate() {
        let name = format!("bad-{k}.json");
        let p = t.write(&name, text);
        let mut n = needles.clone();
        n.push(&name);
        fails_with(
            &[
                "render",
                &cornell(),
                "--cameras",
                s(&p),
                "--out-dir",
                s(&dir),
                "--size",
                "32x32",
                "--spp",
                "1",
                "--quiet",
            ],
            &n,
        );
    }
    let good = t.write("good.json", &one_frame(angle, "", IDENTITY));
    fails_with(
        &[
            "render",
            &cornell(),
            "--cameras",
            s(&good),
            "--out-dir",
            s(&dir),
            "--layers",
            "depth,speed",
            "--quiet",
        ],
        &["--layers", "unknown layer \"speed\"", "prim-id"],
    );
    fails_with(
        &[
            "render",
            &cornell(),
            "--cameras",
            s(&good),
            "--out-dir",
            s(&dir),
            "--layers",
            "depth,depth",
            "--quiet",
        ],
        &["depth is named twice"],
    );
    fails_with(
        &["render", &cornell(), "--cameras", s(&good), "--quiet"],
        &["--out-dir"],
    );
    fails_with(
        &[
            "render",
            &cornell(),
            "--cameras",
            s(&good),
            "--out-dir",
            s(&dir),
            "--frames",
            "3..5",
            "--quiet",
        ],
        &["--frames", "1 views"],
    );
    let toml = t.write(
        "c.toml",
        "[[camera]]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 190\n",
    );
    fails_with(
        &[
            "render",
            &cornell(),
            "--cameras",
            s(&toml),
            "--out-dir",
            s(&dir),
            "--quiet",
        ],
        &["c.toml", "frame 0", "(0, 180)"],
    );
    assert_eq!(std::fs::read(&keep).unwrap(), b"an earlier view");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "a failed run wrote into the output directory"
    );
}

/// The path loop's packets of 16, 8 and 1 lanes (every instruction set this CPU has) write the
/// same layers bit for bit (the same camera hits and centre rays) and the same images.
#[test]
fn layer_exrs_of_every_packet_width_are_equal() {
    let t = TempDir::new("dataset", "widths");
    let probe = t.path("probe.png");
    let cpu_has = |isa: &str| {
        let args = ["render", &cornell(), "--size", "4x4", "--spp", "1", "-q"];
        let o = lumiere(&[&args[..], &["--out", s(&probe), "--simd", isa]].concat());
        o.status.success()
    };
    let isas: Vec<&str> = ["scalar", "avx2", "avx512"]
        .into_iter()
        .filter(|isa| cpu_has(isa))
        .collect();
    assert_eq!(isas[0], "scalar");
    for isa in &isas {
        let extra = ["--view-format", "exr", "--simd", isa];
        let mut args = orbit_args(s(&t.path(isa)), "3", &extra);
        let i = args.iter().position(|a| a == "--layers").unwrap();
        args[i + 1] = "all".into();
        run(&args);
    }
    let scalar = files(&t.path("scalar"));
    assert_eq!(scalar.len(), 3 * 2 + 1);
    for isa in &isas[1..] {
        let lanes = files(&t.path(isa));
        assert_eq!(lanes.len(), scalar.len());
        for (f, sc) in lanes.iter().zip(&scalar) {
            assert_eq!(f.0, sc.0);
            let name = f.0.to_string_lossy();
            let (a, b) = (t.path(isa).join(&f.0), t.path("scalar").join(&sc.0));
            if name.ends_with(".layers.exr") {
                let (a, b) = (read_channels(&a).unwrap(), read_channels(&b).unwrap());
                let n: usize = ALL_LAYERS.iter().map(|l| l.channels().len()).sum();
                assert_eq!(a.len(), n, "{name}");
                assert!(a == b, "{isa}: {name} differs from the scalar loop's");
            } else if name.ends_with(".exr") {
                let e = rel_mse(&a, &b);
                assert!(e <= 1e-10, "{isa}: {name} relMSE {e:e}");
            }
        }
    }
}

/// A subset of the layers writes only their channels, each equal bit for bit to the same channel
/// of `--layers all`, though each subset skips the work no layer of it needs (`alpha,albedo`:
/// the pixel-centre rays; `depth,material-id`: the camera hits' sums and the centre hits'
/// shading points); and the RGB images are the same bytes with every subset and with no layers.
#[test]
fn a_subset_of_layers_writes_only_its_channels_with_the_values_of_all() {
    let t = TempDir::new("dataset", "subsets");
    let sets = [
        "all",
        "alpha,albedo",
        "depth,material-id",
        "prim-id,position",
    ];
    let render = |name: &str, layers: Option<&str>| {
        let mut args = orbit_args(s(&t.path(name)), "2", &["--view-format", "exr"]);
        let i = args.iter().position(|a| a == "--layers").unwrap();
        match layers {
            Some(l) => args[i + 1] = l.into(),
            None => {
                args.drain(i..i + 2);
            }
        }
        run(&args);
        files(&t.path(name))
    };
    let none = render("none", None);
    let all = render("all", Some("all"));
    let images = |fs: &[(PathBuf, Vec<u8>)]| -> Vec<(PathBuf, Vec<u8>)> {
        fs.iter()
            .filter(|(p, _)| {
                let n = p.to_string_lossy();
                n.ends_with(".exr") && !n.ends_with(".layers.exr")
            })
            .cloned()
            .collect()
    };
    assert_eq!(images(&none).len(), 2);
    assert!(
        images(&all) == images(&none),
        "--layers all changed the RGB"
    );
    let all_exrs: Vec<PathBuf> = all
        .iter()
        .map(|f| f.0.clone())
        .filter(|p| p.to_string_lossy().ends_with(".layers.exr"))
        .collect();
    assert_eq!(all_exrs.len(), 2);
    for (k, set) in sets[1..].iter().enumerate() {
        let name = format!("subset{k}");
        let got = render(&name, Some(set));
        assert!(
            images(&got) == images(&none),
            "--layers {set} changed the RGB"
        );
        let want: Vec<&str> = lumiere::dataset::layers::parse_layers(set)
            .unwrap()
            .iter()
            .flat_map(|l| l.channels().iter().copied())
            .collect();
        for exr in &all_exrs {
            let sub = read_channels(&t.path(&name).join(exr)).unwrap();
            let full = read_channels(&t.path("all").join(exr)).unwrap();
            let mut names: Vec<&str> = sub.iter().map(|(n, _)| n.as_str()).collect();
            names.sort_unstable();
            let mut want = want.clone();
            want.sort_unstable();
            assert_eq!(names, want, "--layers {set}: channels of {exr:?}");
            for (n, data) in &sub {
                let f = &full.iter().find(|(m, _)| m == n).unwrap().1;
                assert!(
                    data == f,
                    "--layers {set}: {n} of {exr:?} differs from all's"
                );
            }
        }
    }
}

/// The work a layer set does not need is not done: with `alpha,albedo` no centre ray is traced
/// (depth and ids keep their miss values where the plane is hit), with `depth` the camera hits
/// are not summed and the centre hits' shading points not set up; what is computed equals the
/// film of every layer.
#[test]
fn a_layer_film_of_a_subset_computes_only_what_the_subset_needs() {
    use lumiere::dataset::LayerKind::*;
    let (scene, tracer) = half_plane();
    let settings = first_hit_settings();
    let ctx = Context::new(&scene, &tracer, settings);
    let camera = Camera::from_frame(
        Vec3::new(0.0, 0.0, 3.0),
        [Vec3::X, Vec3::Y, Vec3::NEG_Z],
        [20.0, 20.0],
        [8.0, 6.0],
        16,
        12,
    )
    .unwrap();
    let opts = RenderOptions {
        samples: 0..4,
        spp: 4,
        error_batches: 1,
        ..RenderOptions::default()
    };
    let film_of = |layers: &[lumiere::dataset::LayerKind]| {
        let mut film = LayerFilm::of(16, 12, layers);
        render_with_layers(&ctx, &camera, &opts, None, Some(&mut film)).unwrap();
        film
    };
    let all = film_of(&ALL_LAYERS);
    let sums = film_of(&[Alpha, Albedo]);
    let depth = film_of(&[Depth]);
    let mut hit = 0;
    for (k, a) in all.pixels().iter().enumerate() {
        let (s, d) = (&sums.pixels()[k], &depth.pixels()[k]);
        assert_eq!((s.samples, s.hits), (a.samples, a.hits));
        assert_eq!((s.normal_sum, s.albedo_sum), (a.normal_sum, a.albedo_sum));
        assert!(s.depth.is_infinite() && s.prim == NO_ID && s.material == NO_ID);
        assert_eq!((d.depth, d.distance), (a.depth, a.distance));
        assert_eq!((d.prim, d.inst), (a.prim, a.inst));
        assert_eq!((d.hits, d.normal_sum), (0, Vec3::ZERO));
        assert_eq!(
            (d.position, d.normal, d.material),
            (Vec3::ZERO, Vec3::ZERO, NO_ID)
        );
        if a.prim != NO_ID {
            hit += 1;
            assert!(a.hits > 0 && a.normal.length() > 0.5 && a.material == 0);
        }
    }
    assert!(hit > 16 && hit < 16 * 12, "{hit} centre hits");
}
