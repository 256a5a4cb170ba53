//! The PLY loader against files written here in every format, through both readers.

use super::*;
use crate::scene::test_util::TempDir;

/// A typed value of a record.
#[derive(Clone, Copy)]
enum V {
    F32(f32),
    F64(f64),
    U8(u8),
    I32(i32),
    U32(u32),
    U16(u16),
}

impl V {
    fn bytes(self, big: bool) -> Vec<u8> {
        let mut b = match self {
            V::F32(x) => x.to_le_bytes().to_vec(),
            V::F64(x) => x.to_le_bytes().to_vec(),
            V::U8(x) => vec![x],
            V::I32(x) => x.to_le_bytes().to_vec(),
            V::U32(x) => x.to_le_bytes().to_vec(),
            V::U16(x) => x.to_le_bytes().to_vec(),
        };
        if big {
            b.reverse();
        }
        b
    }
    fn text(self) -> String {
        match self {
            V::F32(x) => format!("{x:?}"),
            V::F64(x) => format!("{x:?}"),
            V::U8(x) => x.to_string(),
            V::I32(x) => x.to_string(),
            V::U32(x) => x.to_string(),
            V::U16(x) => x.to_string(),
        }
    }
}

/// A PLY file: `header` holds the element and property lines; records are written in order.
fn ply(format: &str, header: &str, records: &[Vec<V>]) -> Vec<u8> {
    let mut out =
        format!("ply\nformat {format} 1.0\ncomment test\n{header}end_header\n").into_bytes();
    for r in records {
        match format {
            "ascii" => {
                let words: Vec<String> = r.iter().map(|v| v.text()).collect();
                out.extend(words.join(" ").bytes());
                out.push(b'\n');
            }
            _ => {
                let big = format == "binary_big_endian";
                for v in r {
                    out.extend(v.bytes(big));
                }
            }
        }
    }
    out
}

/// A grid of `n × n` quads in z = 0 with a colour gradient; faces as triangles or quads.
fn grid(n: u32, quads: bool) -> (Vec<Vec<V>>, Vec<Vec<V>>) {
    let mut verts = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            let (fx, fy) = (x as f32 / n as f32, y as f32 / n as f32);
            verts.push(vec![
                V::F32(fx),
                V::F32(fy),
                V::F32(0.25 * fx * fy),
                V::U8((255.0 * fx) as u8),
                V::U8((255.0 * fy) as u8),
                V::U8(7),
            ]);
        }
    }
    let mut faces = Vec::new();
    let at = |x: u32, y: u32| (y * (n + 1) + x) as i32;
    for y in 0..n {
        for x in 0..n {
            let (a, b, c, d) = (at(x, y), at(x + 1, y), at(x + 1, y + 1), at(x, y + 1));
            if quads {
                faces.push(vec![V::U8(4), V::I32(a), V::I32(b), V::I32(c), V::I32(d)]);
            } else {
                faces.push(vec![V::U8(3), V::I32(a), V::I32(b), V::I32(c)]);
                faces.push(vec![V::U8(3), V::I32(a), V::I32(c), V::I32(d)]);
            }
        }
    }
    (verts, faces)
}

const GRID_HEADER: &str = "property float x\nproperty float y\nproperty float z\n\
    property uchar red\nproperty uchar green\nproperty uchar blue\n";

fn grid_file(format: &str, n: u32, quads: bool) -> Vec<u8> {
    let (v, f) = grid(n, quads);
    let header = format!(
        "element vertex {}\n{GRID_HEADER}element face {}\nproperty list uchar int vertex_indices\n",
        v.len(),
        f.len()
    );
    let records: Vec<Vec<V>> = v.into_iter().chain(f).collect();
    ply(format, &header, &records)
}

fn load(dir: &TempDir, bytes: &[u8], window: Option<usize>) -> Result<Scene, SceneError> {
    let path = dir.path().join("m.ply");
    std::fs::write(&path, bytes).unwrap();
    load_with(&path, &LoadOptions::default(), window)
}

fn ply_error(r: Result<Scene, SceneError>) -> String {
    match r {
        Err(SceneError::Ply { message, .. }) => message,
        other => panic!(
            "expected a PLY error, got {:?}",
            other.map(|s| s.triangle_count())
        ),
    }
}

/// Positions (as bits), triangles and colours.
type MeshData = (Vec<[u32; 3]>, Vec<[u32; 3]>, Option<Vec<[u32; 3]>>);

fn mesh_data(s: &Scene) -> MeshData {
    let bits = |v: &[Vec3]| -> Vec<[u32; 3]> {
        v.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
    };
    (
        bits(s.mesh.positions()),
        s.mesh.indices().to_vec(),
        s.mesh.colors().map(bits),
    )
}

#[test]
fn every_format_and_reader_gives_the_same_mesh() {
    let dir = TempDir::new("ply-same");
    let reference = load(&dir, &grid_file("binary_little_endian", 6, false), None).unwrap();
    assert_eq!(reference.triangle_count(), 72);
    assert_eq!(reference.mesh.vertex_count(), 49);
    let c = reference.mesh.colors().unwrap();
    assert_eq!(c[6], Vec3::new(1.0, 0.0, 7.0 / 255.0));
    let want = mesh_data(&reference);
    for format in ["binary_little_endian", "binary_big_endian", "ascii"] {
        // Windows of 1 record, of a few records (not a multiple of either record size), of all.
        for window in [None, Some(1), Some(37), Some(1 << 20)] {
            let s = load(&dir, &grid_file(format, 6, false), window).unwrap();
            assert_eq!(mesh_data(&s), want, "{format} {window:?}");
            // Quads: the same triangles by fan triangulation (the fixed reader falls back).
            let q = load(&dir, &grid_file(format, 6, true), window).unwrap();
            assert_eq!(mesh_data(&q), want, "{format} {window:?} quads");
            assert!(
                !s.warnings.iter().any(|w| w.contains("m.ply")),
                "{:?}",
                s.warnings
            );
        }
    }
}

#[test]
fn other_types_elements_and_properties_are_read_or_skipped_by_size() {
    let dir = TempDir::new("ply-types");
    let want = mesh_data(&load(&dir, &grid_file("binary_little_endian", 2, false), None).unwrap());
    let (verts, faces) = grid(2, false);
    // Before the vertices: an element with a list; vertices in double with an extra property
    // between y and z; faces with a ushort count, uint indices and a scalar after the list;
    // colours as floats; a trailing element.
    let header = format!(
        "element material 2\nproperty list uchar float weights\nproperty uchar id\n\
         element vertex {}\nproperty double x\nproperty double y\nproperty float confidence\n\
         property double z\nproperty float red\nproperty float green\nproperty float blue\n\
         element face {}\nproperty list ushort uint vertex_index\nproperty int flags\n\
         element edge 1\nproperty int a\nproperty int b\n",
        verts.len(),
        faces.len()
    );
    let mut records = vec![
        vec![V::U8(2), V::F32(1.0), V::F32(2.0), V::U8(0)],
        vec![V::U8(0), V::U8(1)],
    ];
    for v in &verts {
        let f = |x: V| match x {
            V::F32(x) => f64::from(x),
            V::U8(c) => f64::from(c) / 255.0,
            _ => unreachable!(),
        };
        records.push(vec![
            V::F64(f(v[0])),
            V::F64(f(v[1])),
            V::F32(0.5),
            V::F64(f(v[2])),
            V::F32(f(v[3]) as f32),
            V::F32(f(v[4]) as f32),
            V::F32(f(v[5]) as f32),
        ]);
    }
    for t in &faces {
        let i = |x: V| match x {
            V::I32(i) => V::U32(i as u32),
            _ => unreachable!(),
        };
        records.push(vec![V::U16(3), i(t[1]), i(t[2]), i(t[3]), V::I32(-9)]);
    }
    records.push(vec![V::I32(0), V::I32(1)]);
    for format in ["binary_little_endian", "binary_big_endian", "ascii"] {
        for window in [None, Some(64)] {
            let s = load(&dir, &ply(format, &header, &records), window).unwrap();
            let got = mesh_data(&s);
            assert_eq!((&got.0, &got.1), (&want.0, &want.1), "{format} {window:?}");
            let (a, b) = (s.mesh.colors().unwrap(), want.2.as_ref().unwrap());
            for (x, y) in a.iter().zip(b) {
                let y = Vec3::from(y.map(f32::from_bits));
                assert!((*x - y).abs().max_element() < 1e-6, "{x} {y}");
            }
            let w = s.warnings.join("\n");
            for needle in ["element material", "element edge", "confidence", "flags"] {
                assert!(w.contains(needle), "{format}: {w}");
            }
        }
    }
}

#[test]
fn an_element_without_properties_is_skipped_whatever_its_count() {
    let dir = TempDir::new("ply-empty-element");
    let (v, f) = grid(1, false);
    let header = format!(
        "element nothing 18446744073709551615
element vertex {}
{GRID_HEADER}element face {}
         property list uchar int vertex_indices
",
        v.len(),
        f.len()
    );
    let records: Vec<Vec<V>> = v.into_iter().chain(f).collect();
    for format in ["binary_little_endian", "ascii"] {
        for window in [None, Some(1 << 20)] {
            let s = load(&dir, &ply(format, &header, &records), window).unwrap();
            assert_eq!(s.triangle_count(), 2, "{format} {window:?}");
        }
    }
}

#[test]
fn normals_are_normalized_and_dropped_if_any_is_zero() {
    let dir = TempDir::new("ply-normals");
    let header = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
        property float nx\nproperty float ny\nproperty float nz\n\
        element face 1\nproperty list uchar int vertex_indices\n";
    let v = |x: f32, y: f32, nz: f32| {
        vec![
            V::F32(x),
            V::F32(y),
            V::F32(0.0),
            V::F32(0.0),
            V::F32(0.0),
            V::F32(nz),
        ]
    };
    let face = vec![V::U8(3), V::I32(0), V::I32(1), V::I32(2)];
    let good = ply(
        "binary_little_endian",
        header,
        &[
            v(0.0, 0.0, 2.0),
            v(1.0, 0.0, 3.0),
            v(0.0, 1.0, 1.0),
            face.clone(),
        ],
    );
    let s = load(&dir, &good, Some(1 << 20)).unwrap();
    assert_eq!(s.mesh.normals().unwrap(), &[Vec3::Z; 3]);
    let bad = ply(
        "binary_little_endian",
        header,
        &[v(0.0, 0.0, 2.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 1.0), face],
    );
    let s = load(&dir, &bad, Some(1 << 20)).unwrap();
    assert!(s.mesh.normals().is_none());
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("1 vertex normal(s) are zero")),
        "{:?}",
        s.warnings
    );
}

#[test]
fn non_finite_and_degenerate_triangles_are_dropped_as_in_obj() {
    let dir = TempDir::new("ply-drop");
    let (mut verts, mut faces) = grid(4, false);
    verts[7][0] = V::F32(f32::NAN);
    verts[12][2] = V::F32(f32::INFINITY);
    faces.push(vec![V::U8(3), V::I32(0), V::I32(1), V::I32(1)]);
    faces.insert(3, vec![V::U8(3), V::I32(0), V::I32(1), V::I32(2)]);
    let header = format!(
        "element vertex {}\n{GRID_HEADER}element face {}\nproperty list uchar int vertex_indices\n",
        verts.len(),
        faces.len()
    );
    let records: Vec<Vec<V>> = verts.into_iter().chain(faces.clone()).collect();
    let mut results = Vec::new();
    for format in ["binary_little_endian", "ascii"] {
        for window in [None, Some(40), Some(1 << 20)] {
            let s = load(&dir, &ply(format, &header, &records), window).unwrap();
            let w = s.warnings.join("\n");
            assert!(w.contains("triangle(s) with a non-finite"), "{w}");
            assert!(w.contains("2 zero-area triangle(s) dropped"), "{w}");
            assert!(s.mesh.positions().iter().all(|p| p.is_finite()));
            results.push(mesh_data(&s));
        }
    }
    assert!(results.windows(2).all(|w| w[0] == w[1]));
    // The triangles of the non-finite vertices are gone, the others kept in file order.
    let uses = |f: &Vec<V>| (1..4).any(|k| matches!(f[k], V::I32(7) | V::I32(12)));
    let expected = faces.len() - 2 - faces.iter().filter(|f| uses(f)).count();
    assert_eq!(results[0].1.len(), expected);
}

#[test]
fn bad_files_are_clear_errors() {
    let dir = TempDir::new("ply-bad");
    let good = grid_file("binary_little_endian", 3, false);
    let data_start = good.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let cases: Vec<(String, Vec<u8>, &str)> = vec![
        ("truncated faces".into(), good[..good.len() - 5].to_vec(), "truncated"),
        ("truncated vertices".into(), good[..data_start + 30].to_vec(), "truncated"),
        (
            "a lying count".into(),
            String::from_utf8_lossy(&good[..data_start])
                .replace("element face 18", "element face 1000000000000000")
                .into_bytes()
                .into_iter()
                .chain(good[data_start..].iter().copied())
                .collect(),
            "does not fit",
        ),
        (
            "index out of range".into(),
            ply("binary_little_endian", "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n",
                &[vec![V::F32(0.0); 3], vec![V::F32(1.0), V::F32(0.0), V::F32(0.0)], vec![V::F32(0.0), V::F32(1.0), V::F32(0.0)], vec![V::U8(3), V::I32(0), V::I32(1), V::I32(3)]]),
            "vertex index 3 out of range (the file has 3 vertices)",
        ),
        (
            "negative index".into(),
            ply("ascii", "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n",
                &[vec![V::F32(0.0); 3], vec![V::F32(1.0), V::F32(0.0), V::F32(0.0)], vec![V::F32(0.0), V::F32(1.0), V::F32(0.0)], vec![V::U8(3), V::I32(0), V::I32(-1), V::I32(2)]]),
            "vertex index -1 out of range",
        ),
        (
            "two-vertex face".into(),
            ply("binary_big_endian", "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n",
                &[vec![V::F32(0.0); 3], vec![V::F32(1.0), V::F32(0.0), V::F32(0.0)], vec![V::F32(0.0), V::F32(1.0), V::F32(0.0)], vec![V::U8(2), V::I32(0), V::I32(1)], vec![V::U8(0); 4]]),
            "a face with 2 vertices",
        ),
        ("unsupported format".into(), b"ply\nformat binary_middle_endian 1.0\nend_header\n".to_vec(), "unsupported format line"),
        (
            "no z".into(),
            ply("ascii", "element vertex 1\nproperty float x\nproperty float y\nelement face 0\nproperty list uchar int vertex_indices\n", &[vec![V::F32(0.0); 2]]),
            "no property z",
        ),
        (
            "no faces".into(),
            ply("ascii", "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n", &[vec![V::F32(0.0); 3]]),
            "no face element",
        ),
        (
            "ascii garbage".into(),
            ply("ascii", "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nproperty list uchar int vertex_indices\n", &[]).into_iter().chain(*b"0 zero 0\n").collect(),
            "\"zero\" is not a number",
        ),
        (
            "a huge list in an unknown element".into(),
            ply("binary_little_endian", "element blob 1\nproperty list uint double data\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nproperty list uchar int vertex_indices\n", &[vec![V::U32(u32::MAX), V::F64(1.0)]]),
            "truncated",
        ),
        ("no end_header".into(), b"ply\nformat ascii 1.0\nelement vertex 1\n".to_vec(), "end_header"),
    ];
    for (what, bytes, needle) in cases {
        for window in [None, Some(1 << 20)] {
            let e = ply_error(load(&dir, &bytes, window));
            assert!(e.contains(needle), "{what}: {e:?} lacks {needle:?}");
        }
    }
    // No triangle left: the OBJ loader's error.
    let flat = ply("ascii", "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n",
        &[vec![V::F32(0.0); 3], vec![V::F32(1.0), V::F32(0.0), V::F32(0.0)], vec![V::F32(2.0), V::F32(0.0), V::F32(0.0)], vec![V::U8(3), V::I32(0), V::I32(1), V::I32(2)]]);
    assert!(matches!(
        load(&dir, &flat, None),
        Err(SceneError::NoTriangles(_))
    ));
}

#[test]
fn load_mesh_picks_the_loader_by_extension_and_emit_names_the_default_material() {
    let dir = TempDir::new("ply-ext");
    let path = dir.path().join("m.PLY");
    std::fs::write(&path, grid_file("ascii", 1, false)).unwrap();
    let opts = LoadOptions {
        emit: vec![(
            crate::scene::material::DEFAULT_MATERIAL_NAME.into(),
            Vec3::ONE,
        )],
        ..Default::default()
    };
    let s = crate::scene::load_mesh(&path, &opts).unwrap();
    assert_eq!(s.emitters.len(), 2);
}
