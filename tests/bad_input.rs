//! Bad input to the `lumiere` binary: each case ends with a clear message (file and line where
//! there is one) and a non-zero exit, never a panic, a hang or a partial file; or, where the
//! input is only suspicious, with a warning and an image.

use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;

/// A fresh directory under the target's temporary directory, removed on drop.
#[path = "common/temp_dir.rs"]
mod temp_dir;
use temp_dir::TempDir;

/// A lit triangle: the default test scene.
const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
const LIGHT: &str = "0.3,0.3,1,1,1,1";

/// Runs the binary with a time limit (a hang is a failure, not a stuck test).
fn lumiere(args: &[&std::ffi::OsStr]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_lumiere"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("running lumiere");
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("lumiere {args:?} hangs");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// Renders `scene` to `dir/out.png` (8x8, 1 spp) with `extra` flags.
fn render(dir: &TempDir, scene: &Path, extra: &[&str]) -> Output {
    let out = dir.path("out.png");
    let mut args: Vec<&std::ffi::OsStr> = vec!["render".as_ref(), scene.as_os_str()];
    let defaults = ["--size", "8x8", "--spp", "1", "-q"];
    for d in defaults.chunks(2) {
        // A test's own --size or --spp replaces the default.
        if !extra.contains(&d[0]) {
            args.extend(d.iter().map(std::ffi::OsStr::new));
        }
    }
    if !extra.contains(&"--out") {
        args.extend(["--out".as_ref(), out.as_os_str()]);
    }
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    lumiere(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The run failed cleanly: exit 1, an `error:` line containing every needle, no panic, and
/// nothing but the inputs left in the directory.
#[track_caller]
fn assert_fails(dir: &TempDir, o: &Output, needles: &[&str], inputs: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "exit status {:?}: {e}", o.status);
    assert!(!e.contains("panicked"), "panic: {e}");
    assert!(e.contains("error: "), "{e}");
    for n in needles {
        assert!(e.contains(n), "stderr lacks {n:?}: {e}");
    }
    let mut expected: Vec<String> = inputs.iter().map(|s| s.to_string()).collect();
    expected.sort();
    assert_eq!(dir.entries(), expected, "a file was left behind");
}

/// The run succeeded with warnings containing every needle, and wrote the image.
#[track_caller]
fn assert_warns(dir: &TempDir, o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert!(o.status.success(), "{e}");
    for n in needles {
        assert!(e.contains(n), "stderr lacks {n:?}: {e}");
    }
    assert!(dir.path("out.png").is_file());
}

fn obj_case(tag: &str, obj: &str, needles: &[&str]) {
    let dir = TempDir::new("bad-input", tag);
    let p = dir.write("s.obj", obj);
    let o = render(&dir, &p, &["--point-light", LIGHT]);
    assert_fails(&dir, &o, needles, &["s.obj"]);
}

#[test]
fn malformed_obj_names_file_and_line() {
    obj_case(
        "malformed",
        "v 0 0 0\nv 1 0 zero\nv 0 1 0\nf 1 2 3\n",
        &["s.obj:2:", "\"zero\" is not a number"],
    );
}

#[test]
fn truncated_obj_names_file_and_line() {
    obj_case(
        "truncated-face",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2",
        &["s.obj:4:", "at least three vertices"],
    );
    obj_case(
        "truncated-vertex",
        "v 0 0 0\nv 1 0 0\nv 0",
        &["s.obj:3:", "three coordinates"],
    );
}

#[test]
fn truncated_mtl_names_file_and_line() {
    let dir = TempDir::new("bad-input", "mtl");
    let p = dir.write("s.obj", &format!("mtllib s.mtl\nusemtl a\n{TRIANGLE}"));
    dir.write("s.mtl", "newmtl a\nKd 0.5 0.");
    let o = render(&dir, &p, &["--point-light", LIGHT]);
    assert_fails(&dir, &o, &["s.mtl:2:", "Kd"], &["s.obj", "s.mtl"]);
}

#[test]
fn unknown_statements_are_warned_and_skipped() {
    let dir = TempDir::new("bad-input", "unknown");
    let p = dir.write(
        "s.obj",
        &format!("mtllib s.mtl\nusemtl a\nfrobnicate 1 2\n{TRIANGLE}cstype bspline\nfrobnicate\n"),
    );
    dir.write("s.mtl", "newmtl a\nKd 0.5\nIllum 2\nsparkle 3\nNi 1.5\n");
    let o = render(&dir, &p, &["--point-light", LIGHT]);
    assert_warns(
        &dir,
        &o,
        &[
            "s.obj: 3 unknown statement(s) skipped",
            "\"frobnicate\" (line 3)",
            "\"cstype\" (line 8)",
            "s.mtl: unknown statement(s) skipped: \"sparkle\" (line 4)",
        ],
    );
    assert!(
        !stderr(&o).contains("Ni"),
        "known MTL statements stay quiet"
    );
}

#[test]
fn face_index_out_of_range() {
    obj_case(
        "range",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
        &["s.obj:4:", "vertex 9", "only 3"],
    );
    obj_case(
        "negative",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n",
        &["s.obj:4:", "-4"],
    );
}

#[test]
fn face_index_zero() {
    obj_case(
        "zero",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
        &["s.obj:4:", "index 0", "start at 1"],
    );
}

#[test]
fn nan_and_inf_vertices_are_warned_with_a_count() {
    let dir = TempDir::new("bad-input", "nan");
    let p = dir.write(
        "s.obj",
        &format!("{TRIANGLE}v nan 0 0\nv inf 1 1\nv 0 -inf 1\nf 1 2 4\nf 5 2 3\nf 6 4 5\n"),
    );
    let o = render(&dir, &p, &["--point-light", LIGHT]);
    assert_warns(&dir, &o, &["s.obj: 3 triangle(s) with a non-finite"]);
}

#[test]
fn only_nan_triangles_is_an_error() {
    obj_case(
        "all-nan",
        "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        &["s.obj", "no triangles"],
    );
}

#[test]
fn missing_mtl_is_warned() {
    let dir = TempDir::new("bad-input", "no-mtl");
    let p = dir.write("s.obj", &format!("mtllib gone.mtl\nusemtl a\n{TRIANGLE}"));
    let o = render(&dir, &p, &["--point-light", LIGHT]);
    assert_warns(
        &dir,
        &o,
        &["gone.mtl: cannot read material library", "default grey"],
    );
}

#[test]
fn missing_texture_is_warned() {
    let dir = TempDir::new("bad-input", "no-texture");
    let p = dir.write("s.obj", &format!("mtllib s.mtl\nusemtl a\n{TRIANGLE}"));
    dir.write("s.mtl", "newmtl a\nKd 0.5\nmap_Kd gone.png\n");
    let o = render(&dir, &p, &["--point-light", LIGHT]);
    assert_warns(
        &dir,
        &o,
        &["s.mtl: texture maps are not supported", "map_Kd"],
    );
}

#[test]
fn empty_file() {
    obj_case("empty", "", &["s.obj: the scene has no triangles"]);
}

#[test]
fn scene_without_triangles() {
    obj_case(
        "no-triangles",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\np 3\n",
        &["s.obj: the scene has no triangles"],
    );
}

#[test]
fn emitter_of_zero_area_is_dropped_with_a_warning() {
    let dir = TempDir::new("bad-input", "zero-area");
    let p = dir.write(
        "s.obj",
        &format!("mtllib s.mtl\nusemtl white\n{TRIANGLE}v 2 0 0\nusemtl lamp\nf 1 2 4\n"),
    );
    dir.write("s.mtl", "newmtl white\nKd 0.5\nnewmtl lamp\nKe 1 1 1\n");
    let o = render(&dir, &p, &[]);
    assert_warns(
        &dir,
        &o,
        &["1 zero-area triangle(s) dropped", "no emitters", "black"],
    );
}

fn flag_case(tag: &str, extra: &[&str], needles: &[&str]) {
    let dir = TempDir::new("bad-input", tag);
    let p = dir.write("s.obj", TRIANGLE);
    let mut args = vec!["--point-light", LIGHT];
    args.extend_from_slice(extra);
    let o = render(&dir, &p, &args);
    assert_fails(&dir, &o, needles, &["s.obj"]);
}

#[test]
fn eye_equals_look_at() {
    flag_case(
        "eye",
        &["--eye", "0,0,2", "--look-at", "0,0,2"],
        &["camera: eye and look-at are the same point"],
    );
}

#[test]
fn up_parallel_to_view_direction() {
    flag_case(
        "up",
        &["--eye", "0,0,2", "--look-at", "0,0,0", "--up", "0,0,-3"],
        &["up vector", "parallel to the view direction"],
    );
}

#[test]
fn zero_or_absurd_size() {
    for (tag, size) in [("w0", "0x8"), ("h0", "8x0"), ("huge", "100000x100000")] {
        flag_case(tag, &["--size", size], &["--size", "between 1 and 32768"]);
    }
    flag_case("garbage", &["--size", "big"], &["--size", "WxH"]);
}

#[test]
fn spp_zero() {
    flag_case("spp", &["--spp", "0"], &["--spp 0"]);
}

#[test]
fn unknown_direct_and_onb_values() {
    flag_case(
        "direct",
        &["--direct", "magic"],
        &["\"magic\"", "grid", "solid-angle", "mis"],
    );
    flag_case(
        "onb",
        &["--onb", "wonky"],
        &["\"wonky\"", "naive", "frisvad", "duff"],
    );
}

fn toml_case(tag: &str, toml: &str, needles: &[&str]) {
    let dir = TempDir::new("bad-input", tag);
    dir.write("s.obj", TRIANGLE);
    let p = dir.write("s.toml", toml);
    let o = render(&dir, &p, &["--point-light", LIGHT]);
    assert_fails(&dir, &o, needles, &["s.obj", "s.toml"]);
}

#[test]
fn toml_errors_name_the_key() {
    toml_case(
        "toml-key",
        "obj = \"s.obj\"\n[camera]\nfocal = 3\n",
        &["s.toml", "line 3", "focal"],
    );
    toml_case(
        "toml-type",
        "obj = \"s.obj\"\n[render]\nspp = \"many\"\n",
        &["s.toml", "line 3", "spp = \"many\""],
    );
    toml_case(
        "toml-syntax",
        "obj = \"s.obj\"\n[render\n",
        &["s.toml", "line 2"],
    );
    toml_case("toml-no-obj", "[render]\nspp = 2\n", &["s.toml", "obj"]);
    toml_case(
        "toml-bad-value",
        "obj = \"s.obj\"\n[render]\ndirect = \"magic\"\n",
        &["\"magic\""],
    );
    toml_case(
        "toml-missing-obj",
        "obj = \"gone.obj\"\n",
        &["gone.obj", "No such file"],
    );
}

/// Scene files of many meshes: every mistake a clear error naming the key, the line or the file.
#[test]
fn instanced_scene_files_name_what_is_wrong() {
    let mesh = "[[mesh]]\nfile = \"s.obj\"\n";
    toml_case(
        "inst-singular",
        &format!("{mesh}[[mesh.instance]]\nscale = [1, 0, 1]\n"),
        &["s.toml", "line 3", "scale", "singular"],
    );
    toml_case(
        "inst-nan",
        &format!("{mesh}[[mesh.instance]]\ntranslate = [0, nan, 0]\n"),
        &["s.toml", "translate", "non-finite"],
    );
    toml_case(
        "inst-inf-matrix",
        &format!("{mesh}matrix = [[1, 0, 0, inf], [0, 1, 0, 0], [0, 0, 1, 0]]\n"),
        &["s.toml", "matrix", "non-finite"],
    );
    toml_case(
        "inst-matrix-row",
        &format!("{mesh}matrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]\n"),
        &["s.toml", "fourth row must be [0, 0, 0, 1]"],
    );
    toml_case(
        "inst-matrix-and-scale",
        &format!("{mesh}scale = 2\nmatrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]\n"),
        &["s.toml", "cannot be combined"],
    );
    toml_case(
        "inst-empty",
        &format!("{mesh}instance = []\n"),
        &["s.toml", "line 1", "instance list is empty"],
    );
    toml_case(
        "inst-unknown-key",
        &format!("{mesh}[[mesh.instance]]\ntranslate = [1, 2, 3]\nshear = 0.5\n"),
        &["s.toml", "line 5", "shear"],
    );
    toml_case(
        "inst-unknown-mesh-key",
        &format!("{mesh}colour = \"red\"\n"),
        &["s.toml", "line 3", "colour"],
    );
    toml_case(
        "inst-bad-rotate",
        &format!("{mesh}rotate = {{ axis = [0, 1, 0] }}\n"),
        &["s.toml", "line 3", "degrees"],
    );
    toml_case(
        "inst-zero-axis",
        &format!("{mesh}rotate = {{ axis = [0, 0, 0], degrees = 30 }}\n"),
        &["s.toml", "axis"],
    );
    toml_case(
        "inst-missing-file",
        "[[mesh]]\nfile = \"gone.obj\"\n",
        &["gone.obj", "No such file"],
    );
    toml_case(
        "inst-obj-and-mesh",
        &format!("obj = \"s.obj\"\n{mesh}"),
        &["s.toml", "either `obj"],
    );
    toml_case(
        "inst-material-needs-mesh",
        "obj = \"s.obj\"\n[[material]]\nname = \"red\"\n",
        &["s.toml", "[[material]] tables need [[mesh]]"],
    );
    toml_case(
        "inst-unknown-material",
        &format!("{mesh}material = \"marble\"\n"),
        &["no material named \"marble\""],
    );
    toml_case("inst-no-file", "[[mesh]]\nscale = 2\n", &["s.toml", "file"]);
    // Placed meshes load as on the command line: a bad PLY placed twice names itself.
    let dir = TempDir::new("bad-input", "inst-bad-ply");
    ply_fixture(&dir, "truncated.ply");
    let p = dir.write(
        "s.toml",
        "[[mesh]]\nfile = \"truncated.ply\"\n[[mesh.instance]]\ntranslate = [1, 0, 0]\n\
         [[mesh.instance]]\nscale = 2\n",
    );
    let o = render(&dir, &p, &["--point-light", LIGHT]);
    assert_fails(
        &dir,
        &o,
        &["truncated.ply", "element face", "truncated"],
        &["s.toml", "truncated.ply"],
    );
}

#[test]
fn missing_scene_file() {
    let dir = TempDir::new("bad-input", "missing");
    let o = render(&dir, &dir.path("nothere.obj"), &[]);
    assert_fails(&dir, &o, &["nothere.obj", "No such file"], &[]);
    let once = stderr(&o).matches("No such file").count();
    assert_eq!(once, 1, "the cause is said once: {}", stderr(&o));
}

#[test]
fn output_to_a_nonexistent_directory() {
    let dir = TempDir::new("bad-input", "nodir");
    let p = dir.write("s.obj", TRIANGLE);
    let out = dir.path("nodir").join("out.png");
    let o = render(
        &dir,
        &p,
        &["--point-light", LIGHT, "--out", out.to_str().unwrap()],
    );
    assert_fails(&dir, &o, &["out.png", "does not exist"], &["s.obj"]);
}

#[test]
fn unknown_output_extension() {
    let dir = TempDir::new("bad-input", "ext");
    let p = dir.write("s.obj", TRIANGLE);
    let out = dir.path("out.jpg");
    let o = render(
        &dir,
        &p,
        &["--point-light", LIGHT, "--out", out.to_str().unwrap()],
    );
    assert_fails(&dir, &o, &["out.jpg", "unsupported format"], &["s.obj"]);
}

#[test]
fn bad_emit_and_point_light_values() {
    flag_case(
        "emit",
        &["--emit", "nothing=1,1,1"],
        &["no material named \"nothing\""],
    );
    flag_case(
        "emit-nan",
        &["--emit", "x=1,nan,1"],
        &["--emit", "non-finite"],
    );
    flag_case(
        "light",
        &["--point-light", "1,2,3"],
        &["--point-light", "6"],
    );
}

#[test]
fn impossible_packet_width() {
    flag_case(
        "packet",
        &["--embree-packet", "4"],
        &["packet width 4", "trace 8"],
    );
}

#[test]
fn unknown_sampler() {
    flag_case(
        "sampler",
        &["--sampler", "halton"],
        &["unknown sampler \"halton\"", "independent, sobol or zsobol"],
    );
}

#[test]
fn thread_counts_beyond_the_machine_are_lowered_with_a_warning() {
    // A pool of 100 000 threads would take minutes to start: the count is lowered to a few per
    // core, the run says so, and then ends as any other (`lumiere` kills a hang after 60 s).
    let dir = TempDir::new("bad-input", "threads");
    let p = dir.write("s.obj", TRIANGLE);
    let o = render(&dir, &p, &["--point-light", LIGHT, "--threads", "100000"]);
    assert_warns(
        &dir,
        &o,
        &["warning: --threads 100000", "per core", "using"],
    );

    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml");
    let out = dir.path("bench");
    let args = [
        "bench".as_ref(),
        scene.as_os_str(),
        "--size".as_ref(),
        "8x8".as_ref(),
        "--estimators".as_ref(),
        "area".as_ref(),
        "--samples".as_ref(),
        "1".as_ref(),
        "--reference-samples".as_ref(),
        "4".as_ref(),
        "--quiet".as_ref(),
        "--threads".as_ref(),
        "100000".as_ref(),
        "--out-dir".as_ref(),
        out.as_os_str(),
    ];
    let o = lumiere(&args);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("warning: --threads 100000"), "{e}");
    assert!(out.join("results.csv").is_file());
}

/// A PLY fixture of `tests/data/ply/` (written by `make_fixtures.py` with Python's `struct`),
/// copied into `dir`.
fn ply_fixture(dir: &TempDir, name: &str) -> std::path::PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/ply")
        .join(name);
    let dst = dir.path(name);
    std::fs::copy(&src, &dst).unwrap();
    dst
}

#[test]
fn bad_ply_files_are_clear_errors() {
    for (name, needles) in [
        (
            "truncated.ply",
            &["truncated.ply", "element face", "truncated"][..],
        ),
        (
            "lying_count.ply",
            &["4000000000000 records", "does not fit"][..],
        ),
        (
            "index_out_of_range.ply",
            &[
                "face 1",
                "vertex index 4 out of range (the file has 4 vertices)",
            ][..],
        ),
        (
            "two_vertex_face.ply",
            &["record 1", "a face with 2 vertices"][..],
        ),
        (
            "bad_format.ply",
            &["header line 2", "unsupported format line"][..],
        ),
        ("no_z.ply", &["no property z"][..]),
    ] {
        let dir = TempDir::new("bad-input", name);
        let p = ply_fixture(&dir, name);
        let o = render(&dir, &p, &["--point-light", LIGHT]);
        assert_fails(&dir, &o, needles, &[name]);
    }
}

#[test]
fn ply_with_a_nan_vertex_drops_its_triangle_with_a_warning() {
    let dir = TempDir::new("bad-input", "ply-nan");
    let p = ply_fixture(&dir, "nan.ply");
    let o = render(&dir, &p, &["--point-light", LIGHT]);
    assert_warns(
        &dir,
        &o,
        &["nan.ply: 1 triangle(s) with a non-finite (NaN or infinite) vertex coordinate dropped"],
    );
}

#[test]
fn big_endian_and_ascii_ply_files_of_another_writer_render() {
    for (name, triangles) in [("tetra_be.ply", 4), ("quad_ascii.ply", 4)] {
        let dir = TempDir::new("bad-input", name);
        let p = ply_fixture(&dir, name);
        let o = render(&dir, &p, &["--point-light", "0.2,0.2,3,5,5,5"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let info = lumiere(&["info".as_ref(), p.as_os_str()]);
        let out = String::from_utf8_lossy(&info.stdout);
        assert!(
            out.contains(&format!("triangles:  {triangles}\n")),
            "{name}: {out}{}",
            stderr(&info)
        );
        // A scene file names the PLY where it names an OBJ.
        let toml = dir.write("s.toml", &format!("obj = \"{name}\"\n"));
        let o = render(&dir, &toml, &["--point-light", "0.2,0.2,3,5,5,5"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
}

#[test]
fn ply_header_free_text_is_skipped_with_one_warning() {
    for name in ["free_text_ascii.ply", "free_text_binary.ply"] {
        let dir = TempDir::new("bad-input", name);
        let p = ply_fixture(&dir, name);
        let o = render(&dir, &p, &["--point-light", "0.2,0.2,3,5,5,5"]);
        assert_warns(
            &dir,
            &o,
            &[&format!(
                "{name}: header line 3 has no PLY keyword (free text without \"comment\"), \
                 skipped: \"Created by Blender3D 247 - www.blender.org, source file: 'tetra.blend'\""
            )],
        );
        let e = stderr(&o);
        assert_eq!(e.matches("has no PLY keyword").count(), 1, "{e}");
        let more = e.contains("(and 1 more such line)");
        assert_eq!(more, name == "free_text_binary.ply", "{e}");
        let info = lumiere(&["info".as_ref(), p.as_os_str()]);
        let out = String::from_utf8_lossy(&info.stdout);
        assert!(out.contains("triangles:  4\n"), "{name}: {out}");
    }
}
