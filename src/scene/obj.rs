//! Loading a Wavefront OBJ file (with its MTL libraries) into one [`Scene`].
//!
//! The file is read once and checked line by line before `tobj` parses it, because `tobj` reports
//! malformed input without line numbers, and a few malformed indices would make it overflow
//! (a panic in debug builds). Every object and group is kept: the models `tobj` returns are merged
//! into one mesh with a material index per triangle. Polygons are triangulated as fans (exact for
//! convex polygons only).
//!
//! Decisions, each reported with a count in a warning:
//! - a triangle with a non-finite (NaN or infinite) vertex coordinate is dropped;
//! - a triangle of zero area (its corners collinear or coincident; the cross product is computed in
//!   double precision) is dropped: no ray can hit it, it has no normal and, as a light, its pdf
//!   would be infinite;
//! - unreferenced vertices are not kept;
//! - vertex normals are used only when every vertex of every face has one (else geometric normals
//!   everywhere); normals are normalized, and one zero or non-finite normal drops them all;
//! - `l` (line) elements and vertex colours are ignored.

use std::cell::RefCell;
use std::fs;
use std::io::Cursor;
use std::path::Path;

use glam::Vec3;

use super::assemble::Scene;
use super::light::PointLight;
use super::material::Material;
use super::mtl::parse_mtl;
use super::SceneError;
use crate::geometry::TriangleMesh;

/// What the command line (or a scene file) adds to an OBJ file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// `--emit MATERIAL=R,G,B`: sets the emitted radiance `ke` of every material of that name.
    pub emit: Vec<(String, Vec3)>,
    /// `--point-light X,Y,Z,R,G,B`.
    pub point_lights: Vec<PointLight>,
}

/// Loads an OBJ file and the MTL libraries it names (relative to the OBJ file's directory).
///
/// A missing or unreadable MTL file is a warning (faces get the default grey material, `kd` 0.5);
/// a malformed one is an error. See the module doc for what is dropped.
pub fn load_obj(path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
    let mut warnings = Vec::new();
    let text = read_text(path, &mut warnings)?;
    load_obj_text(&text, path, opts, warnings)
}

/// Loads OBJ text as if it had been read from `path` (used for messages and to find MTL files).
pub fn load_obj_str(text: &str, path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
    load_obj_text(text, path, opts, Vec::new())
}

/// Reads a text file; invalid UTF-8 is replaced (with a warning naming the first bad line) and a
/// leading byte-order mark removed.
pub(crate) fn read_text(path: &Path, warnings: &mut Vec<String>) -> Result<String, SceneError> {
    let bytes = fs::read(path).map_err(|source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let text = match String::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let valid = e.utf8_error().valid_up_to();
            let line = e.as_bytes()[..valid]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
                + 1;
            warnings.push(format!(
                "{}:{line}: not valid UTF-8; invalid bytes replaced by U+FFFD",
                path.display()
            ));
            String::from_utf8_lossy(e.as_bytes()).into_owned()
        }
    };
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// What the pre-scan learned.
struct Prescan {
    /// `l` lines or vertex colours were found: `tobj` gets a copy without them.
    rewrite: bool,
    line_elements: usize,
    /// Material names used by `usemtl`, with the first line using each.
    usemtl: Vec<(String, usize)>,
}

fn load_obj_text(
    text: &str,
    path: &Path,
    opts: &LoadOptions,
    mut warnings: Vec<String>,
) -> Result<Scene, SceneError> {
    let scan = prescan(text, path)?;
    let rewritten;
    let tobj_text = if scan.rewrite {
        rewritten = rewrite_for_tobj(text);
        rewritten.as_str()
    } else {
        text
    };
    if scan.line_elements > 0 {
        warnings.push(format!(
            "{}: {} line element(s) (l) ignored",
            path.display(),
            scan.line_elements
        ));
    }

    // MTL files are parsed by `parse_mtl`; tobj only gets the names, to assign material ids.
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mtl_state = RefCell::new(MtlState::default());
    let loader = |p: &Path| load_mtl_for_tobj(&base.join(p), &mtl_state);
    let tobj_opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let result = tobj::load_obj_buf(&mut Cursor::new(tobj_text.as_bytes()), &tobj_opts, loader);
    let mtl_state = mtl_state.into_inner();
    if let Some(e) = mtl_state.error {
        return Err(e);
    }
    let (models, _) = result.map_err(|e| SceneError::Obj {
        path: path.to_path_buf(),
        line: None,
        message: format!("{e} (reported by the OBJ parser)"),
    })?;
    warnings.extend(mtl_state.warnings);
    let mut materials = mtl_state.materials;

    let mut unknown: Vec<String> = Vec::new();
    for (name, line) in &scan.usemtl {
        if !materials.iter().any(|m| &m.name == name) {
            unknown.push(format!("{name:?} (line {line})"));
        }
    }
    if !unknown.is_empty() {
        warnings.push(format!(
            "{}: usemtl names unknown material(s) {}; their faces use the default grey material",
            path.display(),
            unknown.join(", ")
        ));
    }

    let merged = merge_models(&models, &mut materials, path, &mut warnings)?;
    if merged.indices.is_empty() {
        return Err(SceneError::NoTriangles(path.to_path_buf()));
    }
    apply_emit(&mut materials, &opts.emit)?;
    let mesh = TriangleMesh::new(
        merged.positions,
        merged.indices,
        merged.normals,
        merged.materials,
    )?;
    Scene::new(mesh, materials, opts.point_lights.clone(), warnings)
}

/// Materials gathered by the MTL loader that `tobj` calls, in the order `tobj` merges them.
#[derive(Default)]
struct MtlState {
    materials: Vec<Material>,
    warnings: Vec<String>,
    error: Option<SceneError>,
}

fn load_mtl_for_tobj(full: &Path, state: &RefCell<MtlState>) -> tobj::MTLLoadResult {
    let mut st = state.borrow_mut();
    let mut warnings = Vec::new();
    let parsed = match read_text(full, &mut warnings) {
        Ok(text) => parse_mtl(&text, full),
        Err(SceneError::Io { source, .. }) => {
            st.warnings.push(format!(
                "{}: cannot read material library ({source}); its materials are replaced by the \
                 default grey",
                full.display()
            ));
            return Err(tobj::LoadError::OpenFileFailed);
        }
        Err(e) => Err(e),
    };
    st.warnings.extend(warnings);
    match parsed {
        Ok(file) => {
            st.warnings.extend(file.warnings);
            // Later definitions of a name win, as in tobj.
            let map = file
                .materials
                .iter()
                .enumerate()
                .map(|(i, m)| (m.name.clone(), i))
                .collect();
            let names = file
                .materials
                .iter()
                .map(|m| tobj::Material {
                    name: m.name.clone(),
                    ..Default::default()
                })
                .collect();
            st.materials.extend(file.materials);
            Ok((names, map))
        }
        Err(e) => {
            if st.error.is_none() {
                st.error = Some(e);
            }
            Err(tobj::LoadError::MaterialParseError)
        }
    }
}

/// Sets `ke` of the materials named by `--emit`.
fn apply_emit(materials: &mut [Material], emit: &[(String, Vec3)]) -> Result<(), SceneError> {
    for (name, radiance) in emit {
        if !radiance.is_finite() || radiance.min_element() < 0.0 {
            return Err(SceneError::Light(format!(
                "--emit {name}: radiance {radiance} must be finite and not negative"
            )));
        }
        let mut found = false;
        for m in materials.iter_mut().filter(|m| &m.name == name) {
            m.ke = *radiance;
            found = true;
        }
        if !found {
            return Err(SceneError::UnknownMaterial {
                name: name.clone(),
                available: materials.iter().map(|m| m.name.clone()).collect(),
            });
        }
    }
    Ok(())
}

/// The merged mesh arrays.
struct Merged {
    positions: Vec<Vec3>,
    indices: Vec<[u32; 3]>,
    normals: Option<Vec<Vec3>>,
    materials: Vec<u32>,
}

fn merge_models(
    models: &[tobj::Model],
    materials: &mut Vec<Material>,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Merged, SceneError> {
    let internal = |message: String| SceneError::Obj {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let mut positions: Vec<Vec3> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    let mut indices: Vec<[u32; 3]> = Vec::new();
    let mut tri_materials: Vec<u32> = Vec::new();
    let mut all_normals = true;
    let mut some_normals = false;
    let mut default_material: Option<u32> = None;
    let (mut non_finite, mut zero_area) = (0usize, 0usize);

    for model in models {
        let mesh = &model.mesh;
        if mesh.indices.is_empty() {
            continue;
        }
        let vertex_count = mesh.positions.len() / 3;
        let has_normals = mesh.normals.len() == mesh.positions.len();
        if has_normals {
            some_normals = true;
        } else {
            all_normals = false;
            some_normals |= !mesh.normals.is_empty();
        }
        let material = match mesh.material_id {
            Some(id) if id < materials.len() => id as u32,
            _ => *default_material.get_or_insert_with(|| {
                materials.push(Material::default_grey());
                (materials.len() - 1) as u32
            }),
        };
        let mut remap = vec![u32::MAX; vertex_count];
        let vec3 =
            |data: &[f32], i: usize| Vec3::new(data[3 * i], data[3 * i + 1], data[3 * i + 2]);
        for tri in mesh.indices.chunks_exact(3) {
            let idx = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
            if idx.iter().any(|&i| i >= vertex_count) {
                return Err(internal(format!(
                    "model {:?}: the OBJ parser returned index {} of {vertex_count} vertices",
                    model.name,
                    idx.iter().max().copied().unwrap_or(0)
                )));
            }
            let p = idx.map(|i| vec3(&mesh.positions, i));
            if p.iter().any(|v| !v.is_finite()) {
                non_finite += 1;
                continue;
            }
            let [a, b, c] = p.map(|v| v.as_dvec3());
            if (b - a).cross(c - a) == glam::DVec3::ZERO {
                zero_area += 1;
                continue;
            }
            let mut out = [0u32; 3];
            for (k, &i) in idx.iter().enumerate() {
                if remap[i] == u32::MAX {
                    let next = u32::try_from(positions.len())
                        .ok()
                        .filter(|&n| n < u32::MAX - 1)
                        .ok_or_else(|| internal("more than 2^32 - 2 vertices".into()))?;
                    remap[i] = next;
                    positions.push(p[k]);
                    normals.push(if has_normals {
                        vec3(&mesh.normals, i)
                    } else {
                        Vec3::ZERO
                    });
                }
                out[k] = remap[i];
            }
            indices.push(out);
            tri_materials.push(material);
        }
    }

    if non_finite > 0 {
        warnings.push(format!(
            "{}: {non_finite} triangle(s) with a non-finite (NaN or infinite) vertex coordinate dropped",
            path.display()
        ));
    }
    if zero_area > 0 {
        warnings.push(format!(
            "{}: {zero_area} zero-area triangle(s) dropped (collinear or coincident corners)",
            path.display()
        ));
    }
    let normals = if all_normals && !indices.is_empty() {
        let bad = normals
            .iter()
            .filter(|n| !(n.is_finite() && n.length() > 0.0))
            .count();
        if bad > 0 {
            warnings.push(format!(
                "{}: {bad} vertex normal(s) are zero or not finite; using geometric normals",
                path.display()
            ));
            None
        } else {
            Some(normals.into_iter().map(Vec3::normalize).collect())
        }
    } else {
        if some_normals {
            warnings.push(format!(
                "{}: only some vertices have normals; using geometric normals everywhere",
                path.display()
            ));
        }
        None
    };
    Ok(Merged {
        positions,
        indices,
        normals,
        materials: tri_materials,
    })
}

/// Checks every statement `tobj` would reject (or overflow on) and reports it with its line.
fn prescan(text: &str, path: &Path) -> Result<Prescan, SceneError> {
    // Texture coordinate and normal references are ignored by tobj when the file has none.
    let (mut any_vt, mut any_vn) = (false, false);
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("vt") => any_vt = true,
            Some("vn") => any_vn = true,
            _ => {}
        }
    }
    let mut scan = Prescan {
        rewrite: false,
        line_elements: 0,
        usemtl: Vec::new(),
    };
    let (mut nv, mut nvt, mut nvn) = (0usize, 0usize, 0usize);
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let err = |message: String| SceneError::Obj {
            path: path.to_path_buf(),
            line: Some(line_no),
            message,
        };
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let args: Vec<&str> = words.collect();
        match key {
            "v" => {
                match args.len() {
                    3 => {}
                    4 => match args[3].parse::<f32>() {
                        Ok(w) if w != 0.0 => {}
                        Ok(_) => return Err(err("vertex weight w is 0".into())),
                        Err(_) => {
                            return Err(err(format!("vertex weight {:?} is not a number", args[3])))
                        }
                    },
                    6 => scan.rewrite = true,
                    n if n < 3 => {
                        return Err(err(format!(
                            "a vertex needs three coordinates x y z, found {n}"
                        )))
                    }
                    n => {
                        return Err(err(format!(
                            "a vertex has x y z [w] or x y z r g b, found {n} values"
                        )))
                    }
                }
                check_numbers(&args[..3], "vertex coordinate").map_err(err)?;
                nv += 1;
            }
            "vt" => {
                if args.len() < 2 {
                    return Err(err("a texture coordinate needs two values u v".into()));
                }
                check_numbers(&args[..2], "texture coordinate").map_err(err)?;
                nvt += 1;
            }
            "vn" => {
                if args.len() < 3 {
                    return Err(err("a normal needs three values x y z".into()));
                }
                check_numbers(&args[..3], "normal coordinate").map_err(err)?;
                nvn += 1;
            }
            "f" => {
                if args.len() < 3 {
                    return Err(err(format!(
                        "a face needs at least three vertices, found {}",
                        args.len()
                    )));
                }
                for word in &args {
                    let parts: Vec<&str> = word.split('/').collect();
                    if parts.len() > 3 {
                        return Err(err(format!("face vertex {word:?} has more than v/vt/vn")));
                    }
                    if parts[0].is_empty() {
                        return Err(err(format!("face vertex {word:?} has no vertex index")));
                    }
                    check_index(parts[0], nv, "vertex", word).map_err(err)?;
                    if let Some(vt) = parts.get(1).filter(|s| !s.is_empty()) {
                        if any_vt {
                            check_index(vt, nvt, "texture coordinate", word).map_err(err)?;
                        }
                    }
                    if let Some(vn) = parts.get(2).filter(|s| !s.is_empty()) {
                        if any_vn {
                            check_index(vn, nvn, "normal", word).map_err(err)?;
                        }
                    }
                }
            }
            "l" => {
                scan.rewrite = true;
                scan.line_elements += 1;
            }
            "usemtl" => {
                // tobj takes the name after the first space.
                let name = line
                    .split_once(' ')
                    .map(|(_, n)| n.trim())
                    .unwrap_or_default();
                if name.is_empty() {
                    return Err(err("usemtl needs a material name (after a space)".into()));
                }
                if !scan.usemtl.iter().any(|(n, _)| n == name) {
                    scan.usemtl.push((name.to_string(), line_no));
                }
            }
            _ => {}
        }
    }
    Ok(scan)
}

fn check_numbers(words: &[&str], what: &str) -> Result<(), String> {
    match words.iter().find(|w| w.parse::<f32>().is_err()) {
        Some(w) => Err(format!("{what} {w:?} is not a number")),
        None => Ok(()),
    }
}

/// Checks an OBJ index (1-based, or negative relative to the `defined` elements so far).
fn check_index(word: &str, defined: usize, what: &str, vertex: &str) -> Result<(), String> {
    let index: i64 = word
        .parse()
        .map_err(|_| format!("face vertex {vertex:?}: {word:?} is not an index"))?;
    if index == 0 {
        return Err(format!(
            "face vertex {vertex:?}: {what} index 0 (OBJ indices start at 1)"
        ));
    }
    let reach = index.unsigned_abs();
    if reach > defined as u64 {
        return Err(if index > 0 {
            format!(
                "face refers to {what} {index}, but only {defined} are defined before this line"
            )
        } else {
            format!("face refers to {what} {index} (relative), but only {defined} are defined before this line")
        });
    }
    Ok(())
}

/// A copy of the text for tobj without `l` lines (they become comments, so line numbers stay) and
/// without vertex colours.
fn rewrite_for_tobj(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("l") => out.push('#'),
            Some("v") => {
                let args: Vec<&str> = words.collect();
                if args.len() == 6 {
                    out.push_str("v ");
                    out.push_str(&args[..3].join(" "));
                } else {
                    out.push_str(line);
                }
            }
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    out
}
