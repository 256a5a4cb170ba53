//! Loading a Wavefront OBJ file (with its MTL libraries) into one [`Scene`].
//!
//! Files of the common OBJ subset go through our parallel parser (`obj_fast`), which gives the
//! same scene as the path described below; anything else and every error take that path, so
//! messages keep their file and line.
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
//! - unreferenced vertices are not kept; vertices shared by two objects or material groups are
//!   stored once per group (tobj indexes every group separately);
//! - vertex normals are used only when every vertex of every face has one (else geometric normals
//!   everywhere); normals are normalized, and one zero or non-finite normal drops them all;
//! - `l` (line) elements and vertex colours are ignored.

use std::cell::RefCell;
use std::fs;
use std::io::Cursor;
use std::path::Path;

use glam::Vec3;

use super::assemble::Scene;
use super::dropped::Dropped;
use super::light::PointLight;
use super::material::Material;
use super::mtl::parse_mtl;
use super::obj_fast;
use super::SceneError;
use crate::geometry::TriangleMesh;

/// What the command line (or a scene file) adds to an OBJ file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// `--emit MATERIAL=R,G,B`: sets the emitted radiance `ke` of every material of that name.
    pub emit: Vec<(String, Vec3)>,
    /// `--point-light X,Y,Z,R,G,B`.
    pub point_lights: Vec<PointLight>,
    /// Which OBJ parser runs (the result is the same; see [`ObjParser`]).
    pub parser: ObjParser,
}

/// The OBJ parser: both give the same scene, warnings and errors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ObjParser {
    /// Our parallel parser for the common subset (`obj_fast`); anything else, and every error,
    /// goes to the `tobj` path.
    #[default]
    Auto,
    /// Always the line-checked `tobj` path (slower; for comparisons).
    Tobj,
}

/// Loads an OBJ file and the MTL libraries it names (relative to the OBJ file's directory).
///
/// A missing or unreadable MTL file is a warning (faces get the default grey material, `kd` 0.5);
/// a malformed one is an error. See the module doc for what is dropped.
pub fn load_obj(path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
    let mut warnings = Vec::new();
    let text = read_text(path, &mut warnings)?;
    if opts.parser == ObjParser::Auto {
        if let Ok(parsed) = obj_fast::parse(&text, obj_fast::CHUNK_BYTES) {
            // The text is not needed any more: free it before the mesh is assembled.
            drop(text);
            match load_parsed(parsed, path, opts, warnings.clone()) {
                Ok(result) => return result,
                Err(_) => {
                    let text = read_text(path, &mut Vec::new())?;
                    return load_obj_text(&text, path, opts, warnings);
                }
            }
        }
    }
    load_obj_text(&text, path, opts, warnings)
}

/// Loads OBJ text as if it had been read from `path` (used for messages and to find MTL files).
pub fn load_obj_str(text: &str, path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
    if opts.parser == ObjParser::Auto {
        if let Ok(result) = load_fast(text, path, opts, Vec::new(), obj_fast::CHUNK_BYTES) {
            return result;
        }
    }
    load_obj_text(text, path, opts, Vec::new())
}

/// The fast path on `text` with chunks of `chunk_bytes`, or why it gave up.
fn load_fast(
    text: &str,
    path: &Path,
    opts: &LoadOptions,
    warnings: Vec<String>,
    chunk_bytes: usize,
) -> Result<Result<Scene, SceneError>, obj_fast::Fallback> {
    let parsed = obj_fast::parse(text, chunk_bytes)?;
    load_parsed(parsed, path, opts, warnings)
}

/// Loads the MTL libraries for the fast path, as the `tobj` path's loader does.
struct FastMtl {
    base: std::path::PathBuf,
    state: MtlState,
}

impl obj_fast::MtlSource for FastMtl {
    fn load(
        &mut self,
        name: &str,
    ) -> Result<Option<std::collections::HashMap<String, usize>>, obj_fast::Fallback> {
        let offset = self.state.materials.len();
        match load_mtl_lib(&self.base.join(name), &mut self.state) {
            MtlLoad::Loaded(map) => Ok(Some(
                map.into_iter().map(|(n, i)| (n, i + offset)).collect(),
            )),
            MtlLoad::Unreadable => Ok(None),
            MtlLoad::Malformed => Err(obj_fast::Fallback("malformed material library")),
        }
    }

    fn material_count(&self) -> usize {
        self.state.materials.len()
    }
}

/// The fast path after parsing: merge, then the steps both paths share.
fn load_parsed(
    parsed: obj_fast::Parsed,
    path: &Path,
    opts: &LoadOptions,
    mut warnings: Vec<String>,
) -> Result<Result<Scene, SceneError>, obj_fast::Fallback> {
    let mut mtl = FastMtl {
        base: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        state: MtlState::default(),
    };
    let mut merged = obj_fast::merge(parsed, &mut mtl)?;
    warnings.extend(mtl.state.warnings);
    let mut materials = mtl.state.materials;
    warn_unknown_usemtl(&merged.usemtl, &materials, path, &mut warnings);
    if merged.default_used {
        obj_fast::set_default(&mut merged.materials, materials.len() as u32);
        materials.push(Material::default_grey());
    }
    merged.dropped.warn(path, &mut warnings);
    let normals = final_normals(
        merged.normals,
        merged.all_normals,
        merged.some_normals,
        merged.indices.is_empty(),
        path,
        &mut warnings,
    );
    let merged = Merged {
        positions: merged.positions,
        indices: merged.indices,
        normals,
        materials: merged.materials,
    };
    Ok(assemble(merged, materials, path, opts, warnings))
}

/// Reads a text file; invalid UTF-8 is replaced (with a warning naming the first bad line) and a
/// leading byte-order mark removed.
pub(crate) fn read_text(path: &Path, warnings: &mut Vec<String>) -> Result<String, SceneError> {
    let bytes = read_bytes(path).map_err(|source| SceneError::Io {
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

/// Files from this size on are read by all of rayon's threads at once.
const PARALLEL_READ_BYTES: u64 = 64 << 20;

/// `fs::read`, but a large regular file is read in one part per thread (positioned reads into
/// disjoint parts of one buffer): the copy out of the page cache and the faults of the fresh
/// buffer are shared out. A file whose size changes meanwhile is read again with `fs::read`.
fn read_bytes(path: &Path) -> std::io::Result<Vec<u8>> {
    #[cfg(unix)]
    {
        use rayon::prelude::*;
        use std::os::unix::fs::FileExt;
        let file = fs::File::open(path)?;
        let meta = file.metadata()?;
        let len = meta.len();
        if meta.is_file() && len >= PARALLEL_READ_BYTES {
            if let Ok(len) = usize::try_from(len) {
                let mut bytes = vec![0u8; len];
                let part = len.div_ceil(rayon::current_num_threads().max(1));
                let complete = bytes
                    .par_chunks_mut(part)
                    .enumerate()
                    .map(|(i, chunk)| -> std::io::Result<bool> {
                        let offset = (i * part) as u64;
                        let mut done = 0;
                        while done < chunk.len() {
                            match file.read_at(&mut chunk[done..], offset + done as u64) {
                                Ok(0) => return Ok(false),
                                Ok(n) => done += n,
                                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                                Err(e) => return Err(e),
                            }
                        }
                        Ok(true)
                    })
                    .collect::<std::io::Result<Vec<bool>>>()?;
                let mut probe = [0u8; 1];
                if complete.iter().all(|&c| c) && file.read_at(&mut probe, len as u64)? == 0 {
                    return Ok(bytes);
                }
            }
        }
    }
    fs::read(path)
}

/// What the pre-scan learned.
struct Prescan {
    /// `l` lines or vertex colours were found: `tobj` gets a copy without them.
    rewrite: bool,
    line_elements: usize,
    /// Material names used by `usemtl`, with the first line using each.
    usemtl: Vec<(String, usize)>,
    /// Statements this loader does not know (skipped), with the first line of each keyword.
    unknown: Vec<(String, usize)>,
    unknown_count: usize,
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
    if scan.unknown_count > 0 {
        let first: Vec<String> = scan
            .unknown
            .iter()
            .map(|(k, line)| format!("{k:?} (line {line})"))
            .collect();
        warnings.push(format!(
            "{}: {} unknown statement(s) skipped: {}",
            path.display(),
            scan.unknown_count,
            first.join(", ")
        ));
    }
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
    // tobj has more option fields when its `merging` or `reordering` features are on.
    #[allow(clippy::needless_update)]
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

    warn_unknown_usemtl(&scan.usemtl, &materials, path, &mut warnings);
    let merged = merge_models(&models, &mut materials, path, &mut warnings)?;
    assemble(merged, materials, path, opts, warnings)
}

/// Warns about `usemtl` names (with the first line of each) that no loaded material has.
fn warn_unknown_usemtl(
    usemtl: &[(String, usize)],
    materials: &[Material],
    path: &Path,
    warnings: &mut Vec<String>,
) {
    let mut unknown: Vec<String> = Vec::new();
    for (name, line) in usemtl {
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
}

/// The steps after merging that both parsers share.
fn assemble(
    merged: Merged,
    mut materials: Vec<Material>,
    path: &Path,
    opts: &LoadOptions,
    warnings: Vec<String>,
) -> Result<Scene, SceneError> {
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

/// What loading one material library gave.
enum MtlLoad {
    /// Its materials were appended to the state; name → index among them (later wins).
    Loaded(std::collections::HashMap<String, usize>),
    /// It could not be read (a warning was recorded).
    Unreadable,
    /// It is malformed (the error was recorded, if it is the first).
    Malformed,
}

fn load_mtl_lib(full: &Path, st: &mut MtlState) -> MtlLoad {
    let mut warnings = Vec::new();
    let parsed = match read_text(full, &mut warnings) {
        Ok(text) => parse_mtl(&text, full),
        Err(SceneError::Io { source, .. }) => {
            st.warnings.push(format!(
                "{}: cannot read material library ({source}); its materials are replaced by the \
                 default grey",
                full.display()
            ));
            return MtlLoad::Unreadable;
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
            st.materials.extend(file.materials);
            MtlLoad::Loaded(map)
        }
        Err(e) => {
            if st.error.is_none() {
                st.error = Some(e);
            }
            MtlLoad::Malformed
        }
    }
}

fn load_mtl_for_tobj(full: &Path, state: &RefCell<MtlState>) -> tobj::MTLLoadResult {
    let mut st = state.borrow_mut();
    let before = st.materials.len();
    match load_mtl_lib(full, &mut st) {
        MtlLoad::Loaded(map) => {
            let names = st.materials[before..]
                .iter()
                .map(|m| tobj::Material {
                    name: m.name.clone(),
                    ..Default::default()
                })
                .collect();
            Ok((names, map.into_iter().collect()))
        }
        MtlLoad::Unreadable => Err(tobj::LoadError::OpenFileFailed),
        MtlLoad::Malformed => Err(tobj::LoadError::MaterialParseError),
    }
}

/// Sets `ke` of the materials named by `--emit`.
pub(super) fn apply_emit(
    materials: &mut [Material],
    emit: &[(String, Vec3)],
) -> Result<(), SceneError> {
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
    let mut dropped = Dropped::default();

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
            if !dropped.keep(p) {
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

    dropped.warn(path, warnings);
    let normals = final_normals(
        normals,
        all_normals,
        some_normals,
        indices.is_empty(),
        path,
        warnings,
    );
    Ok(Merged {
        positions,
        indices,
        normals,
        materials: tri_materials,
    })
}

/// `normals`, normalized, when every one is finite and non-zero; else `None` and a warning that
/// the mesh falls back to geometric normals. Shared by the OBJ and PLY loaders.
pub(super) fn checked_normals(
    mut normals: Vec<Vec3>,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Option<Vec<Vec3>> {
    use rayon::prelude::*;
    let bad = normals
        .par_iter()
        .filter(|n| !(n.is_finite() && n.length() > 0.0))
        .count();
    if bad > 0 {
        warnings.push(format!(
            "{}: {bad} vertex normal(s) are zero or not finite; using geometric normals",
            path.display()
        ));
        return None;
    }
    normals.par_iter_mut().for_each(|v| *v = v.normalize());
    Some(normals)
}

/// The vertex normals kept (normalized), or `None` with the warning that says why.
fn final_normals(
    normals: Vec<Vec3>,
    all_normals: bool,
    some_normals: bool,
    no_triangles: bool,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Option<Vec<Vec3>> {
    if all_normals && !no_triangles {
        checked_normals(normals, path, warnings)
    } else {
        if some_normals {
            warnings.push(format!(
                "{}: only some vertices have normals; using geometric normals everywhere",
                path.display()
            ));
        }
        None
    }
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
        unknown: Vec::new(),
        unknown_count: 0,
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
            // Known statements that carry nothing the renderer uses (points, grouping, smoothing).
            "p" | "o" | "g" | "s" | "mtllib" => {}
            k if k.starts_with('#') => {}
            k => {
                scan.unknown_count += 1;
                if !scan.unknown.iter().any(|(n, _)| n == k) {
                    scan.unknown.push((k.to_string(), line_no));
                }
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::test_util::TempDir;

    const QUAD_MTL: &str = "newmtl grey\nKd 0.4 0.4 0.4\n\nnewmtl lamp\nKd 0.78\nKe 10 5 2\n";

    fn cornell() -> Scene {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.obj");
        load_obj(&path, &LoadOptions::default()).unwrap()
    }

    /// Writes `obj` (and `mtl` as `m.mtl`, if given) and loads it.
    fn load(
        dir: &TempDir,
        obj: &str,
        mtl: Option<&str>,
        opts: &LoadOptions,
    ) -> Result<Scene, SceneError> {
        if let Some(mtl) = mtl {
            dir.write("m.mtl", mtl);
        }
        load_obj(&dir.write("t.obj", obj), opts)
    }

    fn obj_error_line(r: Result<Scene, SceneError>) -> (Option<usize>, String) {
        match r {
            Err(SceneError::Obj { line, message, .. }) => (line, message),
            other => panic!("expected an OBJ error, got {other:?}"),
        }
    }

    #[test]
    fn cornell_box_geometry_and_lights() {
        let s = cornell();
        // 5 walls + 5 faces per block × 2 blocks + the light: 16 quads.
        assert_eq!(s.triangle_count(), 32);
        assert_eq!(s.emitters.len(), 2);
        let area: f32 = s.emitters.iter().map(|e| e.area).sum();
        assert!((area - 130.0 * 105.0).abs() < 1e-2, "{area}");
        for e in &s.emitters {
            assert!((e.n - Vec3::NEG_Y).length() < 1e-6, "{}", e.n);
            assert_eq!(e.le, Vec3::new(17.0, 12.0, 4.0));
            assert_eq!(
                s.emitter_index(e.prim),
                s.emitters.iter().position(|x| x == e)
            );
            assert!(e.p.iter().all(|p| (p.y - 548.7).abs() < 1e-3));
        }
        assert_eq!(
            (0..s.triangle_count() as u32)
                .filter(|&p| s.emitter_index(p).is_some())
                .count(),
            2
        );
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        let red = s.materials.iter().find(|m| m.name == "red").unwrap();
        assert_eq!(red.kd, Vec3::new(0.63, 0.065, 0.05));
        assert_eq!(s.materials.len(), 4, "no default material needed");
        assert_eq!(s.bounds_min, Vec3::new(0.0, 0.0, 0.0));
        assert_eq!(s.bounds_max, Vec3::new(556.0, 548.8, 559.2));
        assert!(s.mesh.normals().is_none());
    }

    #[test]
    fn cornell_box_faces_point_into_the_room() {
        let s = cornell();
        let room_centre = Vec3::new(278.0, 274.4, 279.6);
        for prim in 0..s.triangle_count() as u32 {
            let p = s.mesh.triangle(prim);
            let c = (p[0] + p[1] + p[2]) / 3.0;
            let n = s.geometric_normal(prim);
            let top = p.iter().map(|v| v.y).fold(f32::MIN, f32::max);
            let on_block = c.y > 0.0 && top <= 330.0;
            if on_block {
                // Block faces point away from the block's vertical axis, or up for the top.
                let axis = if top <= 165.0 {
                    Vec3::new(185.5, 0.0, 169.0)
                } else {
                    Vec3::new(368.5, 0.0, 351.25)
                };
                let out = if p.iter().all(|v| v.y == top) {
                    Vec3::Y
                } else {
                    (c - axis) * Vec3::new(1.0, 0.0, 1.0)
                };
                assert!(
                    n.dot(out) > 0.5,
                    "block triangle {prim}: normal {n}, outwards {out}"
                );
            } else {
                assert!(
                    n.dot(room_centre - c) > 0.0,
                    "triangle {prim} at {c} faces out ({n})"
                );
            }
            let m = &s.material_of(prim).name;
            if m == "red" {
                assert!(c.x > 500.0 && n.x < -0.99);
            }
            if m == "green" {
                assert!(c.x == 0.0 && n.x > 0.99);
            }
        }
    }

    #[test]
    fn ke_single_value_and_emit_option() {
        let dir = TempDir::new("emit");
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl grey\nf 1 2 3\nusemtl lamp\nf 1 3 4\n";
        let mtl = QUAD_MTL.replace("Ke 10 5 2", "Ke 3");
        let s = load(&dir, obj, Some(&mtl), &LoadOptions::default()).unwrap();
        assert_eq!(s.emitters.len(), 1);
        assert_eq!(s.emitters[0].le, Vec3::splat(3.0));
        assert_eq!(s.emitters[0].prim, 1);
        assert_eq!(s.material_of(1).kd, Vec3::splat(0.78));

        let opts = LoadOptions {
            emit: vec![("grey".into(), Vec3::new(1.0, 2.0, 3.0))],
            ..Default::default()
        };
        let s = load(&dir, obj, Some(&mtl), &opts).unwrap();
        assert_eq!(s.emitters.len(), 2);
        assert_eq!(
            s.emitter_of(0).map(|e| e.le),
            Some(Vec3::new(1.0, 2.0, 3.0))
        );
        assert_eq!(s.material_of(0).ke, Vec3::new(1.0, 2.0, 3.0));

        let opts = LoadOptions {
            emit: vec![("glass".into(), Vec3::ONE)],
            ..Default::default()
        };
        match load(&dir, obj, Some(&mtl), &opts) {
            Err(SceneError::UnknownMaterial { name, available }) => {
                assert_eq!(name, "glass");
                assert_eq!(available, vec!["grey".to_string(), "lamp".to_string()]);
            }
            other => panic!("expected UnknownMaterial, got {other:?}"),
        }
        let opts = LoadOptions {
            emit: vec![("grey".into(), Vec3::NAN)],
            ..Default::default()
        };
        assert!(matches!(
            load(&dir, obj, Some(&mtl), &opts),
            Err(SceneError::Light(_))
        ));
    }

    #[test]
    fn missing_mtl_is_a_warning_with_default_grey() {
        let dir = TempDir::new("nomtl");
        let obj = "mtllib nothere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl grey\nf 1 2 3\n";
        let s = load(&dir, obj, None, &LoadOptions::default()).unwrap();
        assert_eq!(s.materials.len(), 1);
        assert_eq!(s.material_of(0).kd, Vec3::splat(0.5));
        assert!(
            s.warnings.iter().any(|w| w.contains("nothere.mtl")),
            "{:?}",
            s.warnings
        );
        assert!(
            s.warnings.iter().any(|w| w.contains("\"grey\"")),
            "{:?}",
            s.warnings
        );
        assert!(
            s.warnings.iter().any(|w| w.contains("black")),
            "{:?}",
            s.warnings
        );
    }

    #[test]
    fn faces_without_material_get_the_default_and_all_groups_are_kept() {
        let dir = TempDir::new("groups");
        let obj = "mtllib m.mtl\no a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\ng b\nv 0 0 1\nv 1 0 1\nv 0 1 1\n\
                   usemtl lamp\nf 4 5 6\no c\nf -3 -2 -1\n";
        let s = load(&dir, obj, Some(QUAD_MTL), &LoadOptions::default()).unwrap();
        assert_eq!(s.triangle_count(), 3);
        assert_eq!(s.material_of(0).name, "(default)");
        assert_eq!(s.material_of(1).name, "lamp");
        assert_eq!(s.emitters.len(), 2);
        // tobj indexes each object and material group separately: vertices shared across them repeat.
        assert_eq!(s.mesh.vertex_count(), 9);
    }

    #[test]
    fn nan_and_zero_area_triangles_are_dropped_with_warnings() {
        let dir = TempDir::new("nan");
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nv 2 0 0\nv 0 0 inf\nf 1 2 3\nf 1 2 4\nf 1 2 5\nf 1 4 6\n";
        let s = load(&dir, obj, None, &LoadOptions::default()).unwrap();
        assert_eq!(s.triangle_count(), 1);
        assert_eq!(
            s.mesh.vertex_count(),
            3,
            "unreferenced and NaN vertices are not kept"
        );
        assert!(s.mesh.positions().iter().all(|p| p.is_finite()));
        assert!(
            s.warnings
                .iter()
                .any(|w| w.contains("2 triangle(s) with a non-finite")),
            "{:?}",
            s.warnings
        );
        assert!(
            s.warnings.iter().any(|w| w.contains("1 zero-area")),
            "{:?}",
            s.warnings
        );
    }

    #[test]
    fn malformed_faces_name_their_line() {
        let dir = TempDir::new("faces");
        let head = "# t\nv 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let cases = [
            ("f 1 2 4\n", "vertex 4"),
            ("f 1 2 0\n", "index 0"),
            ("f 1 2 -4\n", "relative"),
            ("f 1 2\n", "three vertices"),
            ("f 1 2 x\n", "not an index"),
            ("f 1 2 3/1/1/1\n", "v/vt/vn"),
            ("f 1 2 /3\n", "no vertex index"),
            ("v 1 2\n", "three coordinates"),
            ("v 1 2 z\n", "not a number"),
            ("v 1 2 3 0\n", "w is 0"),
            ("vn 1 0\n", "normal"),
            ("usemtl\n", "usemtl"),
        ];
        for (bad, what) in cases {
            let (line, message) = obj_error_line(load(
                &dir,
                &format!("{head}{bad}"),
                None,
                &LoadOptions::default(),
            ));
            assert_eq!(line, Some(5), "{bad:?}: {message}");
            assert!(message.contains(what), "{bad:?}: {message}");
        }
        // Relative texture-coordinate indices beyond the start would overflow inside tobj.
        let (line, _) = obj_error_line(load(
            &dir,
            &format!("{head}vt 0 0\nf 1/-5 2/1 3/1\n"),
            None,
            &LoadOptions::default(),
        ));
        assert_eq!(line, Some(6));
        let (line, _) = obj_error_line(load(
            &dir,
            &format!("{head}vn 0 0 1\nf 1//1 2//1 3//9\n"),
            None,
            &LoadOptions::default(),
        ));
        assert_eq!(line, Some(6));
    }

    #[test]
    fn empty_file_and_missing_file() {
        let dir = TempDir::new("empty");
        assert!(matches!(
            load(&dir, "", None, &LoadOptions::default()),
            Err(SceneError::NoTriangles(_))
        ));
        assert!(matches!(
            load(
                &dir,
                "# only vertices\nv 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n",
                None,
                &LoadOptions::default()
            ),
            Err(SceneError::NoTriangles(_))
        ));
        let e = load_obj(&dir.path().join("absent.obj"), &LoadOptions::default()).unwrap_err();
        assert!(matches!(e, SceneError::Io { .. }));
        assert!(e.to_string().contains("absent.obj"), "{e}");
    }

    #[test]
    fn malformed_mtl_is_an_error_with_its_line() {
        let dir = TempDir::new("badmtl");
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl grey\nf 1 2 3\n";
        match load(
            &dir,
            obj,
            Some("newmtl grey\nKd 0.5 0.5\n"),
            &LoadOptions::default(),
        ) {
            Err(SceneError::Obj { path, line, .. }) => {
                assert!(path.ends_with("m.mtl"));
                assert_eq!(line, Some(2));
            }
            other => panic!("expected an MTL error, got {other:?}"),
        }
    }

    #[test]
    fn energy_conservation_warns() {
        let dir = TempDir::new("energy");
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl hot\nf 1 2 3\n";
        let s = load(
            &dir,
            obj,
            Some("newmtl hot\nKd 0.9 0.5 0.5\nKs 0.3\n"),
            &LoadOptions::default(),
        )
        .unwrap();
        let m = s.material_of(0);
        assert!(((m.kd + m.ks).max_element() - 1.0).abs() < 1e-6);
        assert!(
            s.warnings.iter().any(|w| w.contains("\"hot\"")),
            "{:?}",
            s.warnings
        );
    }

    #[test]
    fn vertex_normals_only_when_complete() {
        let dir = TempDir::new("normals");
        let full = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 2\nvn 1 0 1\nvn 0 0 1\nf 1//1 2//2 3//3\n";
        let s = load(&dir, full, None, &LoadOptions::default()).unwrap();
        let n = s.mesh.normals().unwrap();
        assert!((n[0] - Vec3::Z).length() < 1e-6, "normalized");
        let got = s.shading_normal(0, 1.0, 0.0);
        assert!((got - Vec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-6);
        let partial = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 2 4 3\n";
        let s = load(&dir, partial, None, &LoadOptions::default()).unwrap();
        assert!(s.mesh.normals().is_none());
        assert!(
            s.warnings
                .iter()
                .any(|w| w.contains("some vertices have normals")),
            "{:?}",
            s.warnings
        );
        assert_eq!(s.shading_normal(1, 0.2, 0.2), Vec3::Z);
    }

    #[test]
    fn lines_colours_and_point_lights() {
        let dir = TempDir::new("misc");
        let obj = "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nl 1 2 3\nf 1 2 3\n";
        let light = PointLight {
            position: Vec3::new(0.0, 0.0, 1.0),
            intensity: Vec3::ONE,
        };
        let opts = LoadOptions {
            point_lights: vec![light],
            ..Default::default()
        };
        let s = load(&dir, obj, None, &opts).unwrap();
        assert_eq!(s.triangle_count(), 1, "the l element is not a triangle");
        assert_eq!(s.point_lights, vec![light]);
        assert!(
            s.warnings.iter().any(|w| w.contains("line element")),
            "{:?}",
            s.warnings
        );
        assert!(
            !s.warnings.iter().any(|w| w.contains("black")),
            "{:?}",
            s.warnings
        );
        let bad = LoadOptions {
            point_lights: vec![PointLight {
                intensity: Vec3::NAN,
                ..light
            }],
            ..Default::default()
        };
        assert!(matches!(
            load(&dir, obj, None, &bad),
            Err(SceneError::Light(_))
        ));
    }

    #[test]
    fn from_str_matches_from_file() {
        let text = "v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n";
        let s = load_obj_str(text, Path::new("mem.obj"), &LoadOptions::default()).unwrap();
        assert_eq!(s.triangle_count(), 1);
        assert_eq!(s.bounds_max, Vec3::new(2.0, 2.0, 0.0));
    }

    // ---- The fast path against the tobj path ----

    /// Loads `text` (as if from `path`) through both parsers; the fast one with chunks of
    /// `chunk` bytes must not fall back.
    fn both(
        text: &str,
        path: &Path,
        chunk: usize,
    ) -> (Result<Scene, SceneError>, Result<Scene, SceneError>) {
        let opts = LoadOptions::default();
        let fast = load_fast(text, path, &opts, Vec::new(), chunk)
            .unwrap_or_else(|f| panic!("fast path fell back ({f:?}) on\n{text}"));
        (fast, load_obj_text(text, path, &opts, Vec::new()))
    }

    /// Exactly the same scene: vertices (bit for bit, in order), triangles, normals, materials,
    /// lights and warnings.
    fn assert_same(fast: &Result<Scene, SceneError>, slow: &Result<Scene, SceneError>, what: &str) {
        let (a, b) = match (fast, slow) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(a), Err(b)) => {
                assert_eq!(a.to_string(), b.to_string(), "{what}");
                return;
            }
            _ => panic!("{what}: fast {fast:?}\ntobj {slow:?}"),
        };
        let bits = |v: &[Vec3]| -> Vec<[u32; 3]> {
            v.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
        };
        assert_eq!(
            bits(a.mesh.positions()),
            bits(b.mesh.positions()),
            "{what}: positions"
        );
        assert_eq!(a.mesh.indices(), b.mesh.indices(), "{what}: indices");
        assert_eq!(
            a.mesh.normals().map(bits),
            b.mesh.normals().map(bits),
            "{what}: normals"
        );
        assert_eq!(
            (0..a.triangle_count() as u32)
                .map(|p| a.mesh.material(p))
                .collect::<Vec<_>>(),
            (0..b.triangle_count() as u32)
                .map(|p| b.mesh.material(p))
                .collect::<Vec<_>>(),
            "{what}: triangle materials"
        );
        assert_eq!(a.materials, b.materials, "{what}: materials");
        assert_eq!(a.emitters, b.emitters, "{what}: emitters");
        assert_eq!(a.point_lights, b.point_lights, "{what}");
        assert_eq!(a.warnings, b.warnings, "{what}: warnings");
        assert_eq!(
            (a.bounds_min, a.bounds_max),
            (b.bounds_min, b.bounds_max),
            "{what}"
        );
    }

    #[test]
    fn fast_path_gives_the_tobj_mesh_of_the_cornell_box() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.obj");
        let text = fs::read_to_string(&path).unwrap();
        for chunk in [obj_fast::CHUNK_BYTES, 1, 37, 500] {
            let (fast, slow) = both(&text, &path, chunk);
            assert_same(
                &fast,
                &slow,
                &format!("cornell box, chunks of {chunk} bytes"),
            );
            assert_eq!(fast.unwrap().triangle_count(), 32);
        }
        // And through the public entry point (which takes the fast path).
        let auto = load_obj(&path, &LoadOptions::default());
        let tobj = load_obj(
            &path,
            &LoadOptions {
                parser: ObjParser::Tobj,
                ..Default::default()
            },
        );
        assert_same(&auto, &tobj, "cornell box via load_obj");
    }

    /// A random OBJ file of the fast path's subset: shared and repeated vertices (so zero-area
    /// triangles), NaN and infinite coordinates, optional texture coordinates and normals (some
    /// zero), polygons of 3 to 5 corners in every index form, positive and negative indices,
    /// objects, groups, known, repeated and unknown materials, a missing library, comments,
    /// unknown statements, tabs and CRLF line ends.
    fn random_obj(seed: u64) -> String {
        let mut rng = crate::sampling::Rng::new(seed, 7, 0);
        let mut pick = |n: u32| rng.next_u32() % n;
        let eol = if pick(4) == 0 { "\r\n" } else { "\n" };
        let sep = if pick(5) == 0 { "\t" } else { " " };
        let coords = ["0", "1", "-1", "0.5", "2.25", "1e-3", "3"];
        let mut out = String::new();
        // `usemtl` needs a space before its name (tobj's rule; with a tab it is an error).
        let mut line = |s: String| {
            let s = if s.starts_with("usemtl") {
                s
            } else {
                s.replace(' ', sep)
            };
            out.push_str(&s);
            out.push_str(eol);
        };
        if pick(3) > 0 {
            line("mtllib m.mtl".into());
        }
        if pick(4) == 0 {
            line("mtllib missing.mtl".into());
        }
        let with_vt = pick(3) == 0;
        let with_vn = pick(2) == 0;
        // Per file, how corners reference vt/vn: 0 none, 1 always, 2 sometimes.
        let vn_style = pick(3);
        let (mut nv, mut nvt, mut nvn) = (0u32, 0u32, 0u32);
        for _ in 0..(5 + pick(60)) {
            match pick(20) {
                0..=5 => {
                    let c: Vec<String> = (0..3)
                        .map(|_| match pick(40) {
                            0 => "nan".to_string(),
                            1 => "inf".to_string(),
                            _ => coords[pick(coords.len() as u32) as usize].to_string(),
                        })
                        .collect();
                    line(format!("v {}", c.join(" ")));
                    nv += 1;
                }
                6 if with_vt => {
                    line(format!("vt 0.{} 0.{}", pick(10), pick(10)));
                    nvt += 1;
                }
                7 if with_vn => {
                    let n = if pick(15) == 0 {
                        "0 0 0"
                    } else {
                        ["0 0 1", "1 0 0", "0 2 1", "-1 -1 0"][pick(4) as usize]
                    };
                    line(format!("vn {n}"));
                    nvn += 1;
                }
                8..=14 if nv > 0 => {
                    let corners: Vec<String> = (0..3 + pick(3))
                        .map(|_| {
                            let idx = |n: u32, p: u32| {
                                let i = 1 + p % n;
                                if p.is_multiple_of(3) {
                                    format!("-{}", n + 1 - i)
                                } else {
                                    i.to_string()
                                }
                            };
                            let v = idx(nv, pick(1000));
                            let vt = (nvt > 0 && pick(2) == 0).then(|| idx(nvt, pick(1000)));
                            let vn = (nvn > 0
                                && (vn_style == 1 || (vn_style == 2 && pick(2) == 0)))
                                .then(|| idx(nvn, pick(1000)))
                                // Normal references in a file without normals are ignored.
                                .or_else(|| (!with_vn && vn_style == 1).then(|| "7".to_string()));
                            match (vt, vn) {
                                (None, None) => v,
                                (Some(t), None) => format!("{v}/{t}"),
                                (None, Some(n)) => format!("{v}//{n}"),
                                (Some(t), Some(n)) => format!("{v}/{t}/{n}"),
                            }
                        })
                        .collect();
                    line(format!("f {}", corners.join(" ")));
                }
                15 => line(format!("o part{}", pick(3))),
                16 => line(["g", "g wall", "g  floor "][pick(3) as usize].into()),
                17 => line(format!(
                    "usemtl {}",
                    ["grey", "lamp", "glass", "grey"][pick(4) as usize]
                )),
                18 => line(["# comment", "", "s 1", "s off", "p 1"][pick(5) as usize].into()),
                _ => {}
            }
        }
        out
    }

    #[test]
    fn fast_path_gives_the_tobj_mesh_of_random_files() {
        let dir = TempDir::new("fastrandom");
        dir.write("m.mtl", QUAD_MTL);
        let path = dir.path().join("r.obj");
        let mut fast_ok = 0;
        for seed in 0..300 {
            let text = random_obj(seed);
            for chunk in [obj_fast::CHUNK_BYTES, 1 + seed as usize % 97] {
                let (fast, slow) = both(&text, &path, chunk);
                assert_same(
                    &fast,
                    &slow,
                    &format!("seed {seed}, chunks of {chunk}:\n{text}"),
                );
                fast_ok += usize::from(fast.is_ok());
            }
        }
        // Most files have triangles (the others must fail the same way in both paths).
        assert!(fast_ok > 400, "{fast_ok}");
    }

    /// Vertices first used in file order let the fast path keep its parsed position array; a
    /// vertex used out of order, a dropped triangle, unused vertices, a second model re-using
    /// vertices or a `(vt, vn)` variant must each end that (or not break it) exactly as the
    /// `tobj` path numbers the vertices.
    #[test]
    fn fast_path_in_file_order_and_out_of_it() {
        let dir = TempDir::new("fastorder");
        let path = dir.path().join("o.obj");
        let grid = |n: usize| -> String {
            let mut t = String::new();
            for j in 0..n {
                for i in 0..n {
                    t.push_str(&format!("v {i} {j} {}\n", (i * i * 7 + j * 3) % 11));
                }
            }
            t
        };
        // A strip over the first `m` vertices: each triangle's last corner is the next vertex.
        let in_order = |m: usize| -> String {
            let mut t = String::new();
            for a in 1..m - 1 {
                t.push_str(&format!("f {a} {} {}\n", a + 1, a + 2));
            }
            t
        };
        let v = grid(6);
        let cases = [
            format!("{v}{}", in_order(36)),
            // In order, then the last vertices are never used.
            format!("{v}{}", in_order(20)),
            // In order for a while, then a vertex out of order.
            format!("{v}{}f 36 1 2\n{}", in_order(10), in_order(36)),
            // Out of order from the first triangle.
            format!("{v}f 3 2 1\n{}", in_order(36)),
            // A zero-area triangle (dropped) whose vertices would have been next.
            format!("{v}f 1 2 2\n{}", in_order(36)),
            // A second model uses the same positions again.
            format!("{v}{}o second\n{}", in_order(36), in_order(36)),
            // A normal on a vertex already used without one.
            format!("{v}vn 0 0 1\n{}f 1//1 2//1 7//1\n", in_order(36)),
            // Negative indices, in order.
            format!("{v}f -36 -35 -34\nf -35 -34 -33\n"),
        ];
        for (k, text) in cases.iter().enumerate() {
            for chunk in [obj_fast::CHUNK_BYTES, 1 + k * 13] {
                let (fast, slow) = both(text, &path, chunk);
                assert_same(&fast, &slow, &format!("case {k}, chunks of {chunk}"));
                assert!(fast.is_ok(), "case {k}");
            }
        }
    }

    #[test]
    fn outside_the_subset_the_fast_path_falls_back_and_the_result_is_the_tobj_one() {
        let dir = TempDir::new("fastfallback");
        let head = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let cases = [
            "v 0 0 1 1 0 0\nf 1 2 3\n", // vertex colour
            "v 0 0 1 2\nf 1 2 4\n",     // vertex weight
            "l 1 2\nf 1 2 3\n",         // line element
            "f 1 2 4\n",                // out of range
            "f 1 2 -4\n",
            "f 1 2\n",
            "f 1 2 x\n",
            "usemtl\nf 1 2 3\n",
            "vp 0.5\nf 1 2 3\n", // unknown statement: warned with its line
        ];
        for bad in cases {
            let text = format!("{head}{bad}");
            assert!(
                obj_fast::parse(&text, obj_fast::CHUNK_BYTES).is_err(),
                "{bad:?} is outside the subset"
            );
            let auto = load(&dir, &text, None, &LoadOptions::default());
            let tobj = load(
                &dir,
                &text,
                None,
                &LoadOptions {
                    parser: ObjParser::Tobj,
                    ..Default::default()
                },
            );
            assert_same(&auto, &tobj, bad);
        }
        // A malformed library is found while merging: the error is the tobj path's.
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl grey\nf 1 2 3\n";
        let auto = load(
            &dir,
            obj,
            Some("newmtl grey\nKd 0.5 0.5\n"),
            &LoadOptions::default(),
        );
        assert!(
            matches!(auto, Err(SceneError::Obj { line: Some(2), .. })),
            "{auto:?}"
        );
    }
}
