//! Loading a PLY (Stanford polygon) file into one [`Scene`]: binary little- and big-endian and
//! ASCII, any element order, any scalar and list types.
//!
//! What is read: the `vertex` element's `x y z` (required), `nx ny nz` (vertex normals) and
//! `red green blue` (a per-vertex diffuse albedo: integer channels divided by their type's
//! maximum, 255 for `uchar`, float channels as they are; shading interpolates it in place of the
//! material's `kd`), and the `face` element's `vertex_indices` (or `vertex_index`) list, any
//! integer types, polygons triangulated as fans (exact for convex polygons only). Every other
//! element and property is skipped by its size (lists included), with one warning naming them.
//! The scene has one material, the default grey (`--emit "(default)"=R,G,B` makes it emit).
//!
//! Two readers give the same mesh:
//! - `fixed`: binary files whose vertex records have a fixed size and whose faces are all
//!   triangles (`3 a b c` records of a fixed size, checked record by record, in parallel), read
//!   in parallel windows by positioned reads straight into the final arrays;
//! - `records`: everything else, record by record through a buffered reader (also the faces of
//!   a binary file whose vertices the first reader already read, when a face is not a triangle).
//!
//! The same decisions as the OBJ loader, each reported with a count in a warning: a triangle
//! with a non-finite (NaN or infinite) corner and a triangle of zero area (in double precision)
//! are dropped, then vertices no kept triangle uses are removed if any is non-finite; vertex
//! normals are normalized, and one zero or non-finite normal drops them all. Colour channels
//! outside [0, 1] (or NaN) are clamped with a warning.
//!
//! Errors (never a panic, a hang or an allocation beyond what the file's size can hold): a bad
//! header line, element counts that need more bytes than the file has, truncated data, an index
//! out of range, a face with fewer than three vertices, missing `x`, `y` or `z`, no faces.

mod fixed;
mod header;
mod records;

use std::fs::File;
use std::path::Path;

use glam::Vec3;
use rayon::prelude::*;

use self::header::{Element, Format, Header, Kind, Scalar};
use super::assemble::Scene;
use super::dropped::Dropped;
use super::material::Material;
use super::obj::{apply_emit, checked_normals, LoadOptions};
use super::SceneError;
use crate::geometry::TriangleMesh;

/// Where the mesh's values sit in the file's elements.
#[derive(Clone, Debug)]
struct Layout {
    /// Index of the `vertex` element.
    pub vertex: usize,
    /// Vertex count (from the header; checked against the file size before anything is read).
    pub vertex_count: usize,
    /// For every property of the vertex element: what it holds (0–2 position, 3–5 normal, 6–8
    /// colour), or `None` (skipped).
    pub roles: Vec<Option<usize>>,
    pub has_normals: bool,
    pub has_colors: bool,
    /// Index of the `face` element and of its index list.
    pub face: usize,
    pub indices: usize,
}

/// The vertex arrays as read: positions with room for the mesh's padding vertex.
struct Vertices {
    pub positions: Vec<Vec3>,
    pub normals: Option<Vec<Vec3>>,
    pub colors: Option<Vec<Vec3>>,
}

impl Vertices {
    /// Zeroed arrays for `layout`; positions get capacity for one more vertex.
    fn zeroed(layout: &Layout) -> Self {
        let n = layout.vertex_count;
        let mut positions = vec![Vec3::ZERO; n + 1];
        positions.truncate(n);
        Self {
            positions,
            normals: layout.has_normals.then(|| vec![Vec3::ZERO; n]),
            colors: layout.has_colors.then(|| vec![Vec3::ZERO; n]),
        }
    }
}

/// What a reader gives.
struct Parsed {
    pub vertices: Vertices,
    pub indices: Vec<[u32; 3]>,
    /// Triangles already dropped by the reader (the `fixed` reader drops as it goes).
    pub dropped: Dropped,
    /// Whether `dropped` is final (else the triangles still need [`Dropped::keep`]).
    pub filtered: bool,
}

/// An error of the PLY file at `path`.
fn error(path: &Path, message: impl Into<String>) -> SceneError {
    SceneError::Ply {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Loads a PLY file. See the module doc for what is read, dropped and refused.
pub fn load_ply(path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
    load_with(path, opts, Some(fixed::WINDOW_BYTES))
}

/// [`load_ply`] with the parallel reader's window size, or (`None`) the record reader only.
fn load_with(path: &Path, opts: &LoadOptions, window: Option<usize>) -> Result<Scene, SceneError> {
    let io = |source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = File::open(path).map_err(io)?;
    let file_len = file.metadata().map_err(io)?.len();
    let head = read_head(&file, file_len).map_err(io)?;
    let header = header::parse(&head).map_err(|m| error(path, m))?;
    drop(head);
    let mut warnings = Vec::new();
    if let Some(w) = free_text_warning(&header, path) {
        warnings.push(w);
    }
    let layout = layout(&header, path, &mut warnings)?;
    check_sizes(&header, file_len).map_err(|m| error(path, m))?;

    let outcome = match window {
        Some(w) => fixed::read(&file, &header, &layout, file_len, w),
        None => fixed::Outcome::NotFixed,
    };
    let parsed = match outcome {
        fixed::Outcome::Done(parsed) => parsed,
        fixed::Outcome::Failed(message) => return Err(error(path, message)),
        fixed::Outcome::NotTriangles(vertices, element, offset) => {
            records::read(&file, &header, &layout, Some(vertices), element, offset)
                .map_err(|m| error(path, m))?
        }
        fixed::Outcome::NotFixed => {
            records::read(&file, &header, &layout, None, 0, header.data_offset as u64)
                .map_err(|m| error(path, m))?
        }
    };
    drop(file);
    assemble(parsed, path, opts, warnings)
}

/// One warning for the header's free-text lines (see [`header`]): the first one quoted (cut at
/// 80 characters), the others counted.
fn free_text_warning(header: &Header, path: &Path) -> Option<String> {
    let ((line_no, text), rest) = header.free_text.split_first()?;
    let mut quoted: String = text.chars().take(80).collect();
    if quoted.len() < text.len() {
        quoted.push_str("...");
    }
    let more = match rest.len() {
        0 => String::new(),
        n => format!(" (and {n} more such line{})", if n == 1 { "" } else { "s" }),
    };
    Some(format!(
        "{}: header line {line_no} has no PLY keyword (free text without \"comment\"), skipped: \
         {quoted:?}{more}",
        path.display()
    ))
}

/// The first bytes of the file, enough for any header [`header::parse`] accepts.
fn read_head(file: &File, file_len: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let want = file_len.min(header::MAX_HEADER_BYTES as u64);
    let mut head = Vec::with_capacity(want as usize);
    file.take(want).read_to_end(&mut head)?;
    Ok(head)
}

/// Finds the vertex and face elements and their properties.
fn layout(header: &Header, path: &Path, warnings: &mut Vec<String>) -> Result<Layout, SceneError> {
    let find = |name: &str| header.elements.iter().position(|e| e.name == name);
    let vertex = find("vertex").ok_or_else(|| error(path, "no vertex element"))?;
    let face = find("face").ok_or_else(|| {
        error(
            path,
            "no face element: the file has no triangles (a point cloud cannot be rendered)",
        )
    })?;
    let v = &header.elements[vertex];
    let vertex_count = usize::try_from(v.count)
        .ok()
        .filter(|&n| n < (u32::MAX - 1) as usize)
        .ok_or_else(|| {
            error(
                path,
                format!(
                    "{} vertices; at most {} are supported",
                    v.count,
                    u32::MAX - 2
                ),
            )
        })?;
    let scalar = |name: &str| -> Result<Option<usize>, SceneError> {
        match v.property(name) {
            None => Ok(None),
            Some(i) => match v.properties[i].kind {
                Kind::Scalar(_) => Ok(Some(i)),
                Kind::List { .. } => Err(error(
                    path,
                    format!("vertex property {name} is a list, not a number"),
                )),
            },
        }
    };
    let mut roles = vec![None; v.properties.len()];
    for (role, name) in ["x", "y", "z"].into_iter().enumerate() {
        let i = scalar(name)?
            .ok_or_else(|| error(path, format!("the vertex element has no property {name}")))?;
        roles[i] = Some(role);
    }
    let mut optional =
        |names: [&str; 3], first_role: usize, what: &str| -> Result<bool, SceneError> {
            let found: Vec<Option<usize>> =
                names.iter().map(|n| scalar(n)).collect::<Result<_, _>>()?;
            if found.iter().all(Option::is_some) {
                for (k, i) in found.into_iter().flatten().enumerate() {
                    roles[i] = Some(first_role + k);
                }
                Ok(true)
            } else {
                if found.iter().any(Option::is_some) {
                    warnings.push(format!(
                        "{}: only some of the vertex {what} properties {} are present; ignored",
                        path.display(),
                        names.join(" ")
                    ));
                }
                Ok(false)
            }
        };
    let has_normals = optional(["nx", "ny", "nz"], 3, "normal")?;
    let has_colors = optional(["red", "green", "blue"], 6, "colour")?;

    let f = &header.elements[face];
    let indices = f
        .property("vertex_indices")
        .or_else(|| f.property("vertex_index"))
        .ok_or_else(|| error(path, "the face element has no vertex_indices list"))?;
    match f.properties[indices].kind {
        Kind::List { item, .. } if item.is_integer() => {}
        Kind::List { .. } => {
            return Err(error(
                path,
                "the face element's vertex indices are not of an integer type",
            ))
        }
        Kind::Scalar(_) => {
            return Err(error(
                path,
                "the face element's vertex_indices is not a list",
            ))
        }
    }

    let mut skipped = Vec::new();
    for (i, e) in header.elements.iter().enumerate() {
        if i != vertex && i != face {
            skipped.push(format!("element {} ({})", e.name, e.count));
        }
    }
    for (i, p) in v.properties.iter().enumerate() {
        if roles[i].is_none() {
            skipped.push(format!("vertex property {}", p.name));
        }
    }
    for (i, p) in f.properties.iter().enumerate() {
        if i != indices {
            skipped.push(format!("face property {}", p.name));
        }
    }
    if !skipped.is_empty() {
        warnings.push(format!(
            "{}: skipped what lumiere does not use: {}",
            path.display(),
            skipped.join(", ")
        ));
    }
    Ok(Layout {
        vertex,
        vertex_count,
        roles,
        has_normals,
        has_colors,
        face,
        indices,
    })
}

/// Refuses element counts that need more bytes than the file has after its header (counting
/// each record at its smallest, lists empty), before anything is allocated for them.
fn check_sizes(header: &Header, file_len: u64) -> Result<(), String> {
    let available = file_len.saturating_sub(header.data_offset as u64) as u128;
    let mut needed: u128 = 0;
    for e in &header.elements {
        let per_record = match header.format {
            Format::Ascii => 2 * e.min_ascii_words() as u128,
            Format::BinaryLittleEndian | Format::BinaryBigEndian => e.min_binary_size() as u128,
        };
        needed += u128::from(e.count) * per_record;
        // ASCII: the last word of the file needs no separator after it.
        let slack = u128::from(header.format == Format::Ascii);
        if needed > available + slack {
            return Err(format!(
                "element {} ({} records) does not fit: the header's elements up to it need at \
                 least {needed} bytes, the file has {available} after its header (truncated, or \
                 a wrong count)",
                e.name, e.count
            ));
        }
    }
    Ok(())
}

/// The steps after reading: drop bad triangles, check normals and colours, build the scene.
fn assemble(
    parsed: Parsed,
    path: &Path,
    opts: &LoadOptions,
    mut warnings: Vec<String>,
) -> Result<Scene, SceneError> {
    let Parsed {
        vertices,
        mut indices,
        mut dropped,
        filtered,
    } = parsed;
    let Vertices {
        mut positions,
        normals,
        colors,
    } = vertices;
    if !filtered {
        indices.retain(|&[a, b, c]| dropped.keep([a, b, c].map(|i| positions[i as usize])));
    }
    dropped.warn(path, &mut warnings);
    if indices.is_empty() {
        return Err(SceneError::NoTriangles(path.to_path_buf()));
    }
    let mut normals = normals;
    let mut colors = colors;
    if positions
        .par_chunks(1 << 16)
        .any(|c| c.iter().any(|p| !p.is_finite()))
    {
        remove_unused_vertices(&mut positions, &mut indices, &mut normals, &mut colors);
    }
    let normals = normals.and_then(|n| checked_normals(n, path, &mut warnings));
    if let Some(c) = &mut colors {
        let clamped: usize = c
            .par_iter_mut()
            .map(|v| {
                let ok = v.is_finite() && v.min_element() >= 0.0 && v.max_element() <= 1.0;
                if !ok {
                    // f32::max returns the number when the other is NaN: NaN becomes 0.
                    *v = v.max(Vec3::ZERO).min(Vec3::ONE);
                }
                usize::from(!ok)
            })
            .sum();
        if clamped > 0 {
            warnings.push(format!(
                "{}: {clamped} vertex colour(s) outside [0, 1] or not finite, clamped",
                path.display()
            ));
        }
    }
    let mut materials = vec![Material::default_grey()];
    apply_emit(&mut materials, &opts.emit)?;
    let mut mesh = TriangleMesh::new(positions, indices, normals, Vec::new())?;
    if let Some(c) = colors {
        mesh = mesh.with_colors(c)?;
    }
    Scene::new(mesh, materials, opts.point_lights.clone(), warnings)
}

/// Removes the vertices no triangle uses (in place; the arrays keep their allocations).
fn remove_unused_vertices(
    positions: &mut Vec<Vec3>,
    indices: &mut [[u32; 3]],
    normals: &mut Option<Vec<Vec3>>,
    colors: &mut Option<Vec<Vec3>>,
) {
    let mut remap = vec![u32::MAX; positions.len()];
    for i in indices.iter().flatten() {
        remap[*i as usize] = 0;
    }
    let mut next = 0u32;
    for (old, r) in remap.iter_mut().enumerate() {
        if *r == 0 {
            *r = next;
            positions[next as usize] = positions[old];
            for a in [normals.as_mut(), colors.as_mut()].into_iter().flatten() {
                a[next as usize] = a[old];
            }
            next += 1;
        }
    }
    positions.truncate(next as usize);
    for a in [normals.as_mut(), colors.as_mut()].into_iter().flatten() {
        a.truncate(next as usize);
    }
    indices
        .par_iter_mut()
        .flatten()
        .for_each(|i| *i = remap[*i as usize]);
}

/// The value of vertex property role `role` (0–8) decoded from `raw` with `scalar`'s type,
/// scaled for colours.
#[inline]
fn role_value(role: usize, raw: f64, scalar: Scalar) -> f32 {
    if role >= 6 {
        (raw / scalar.colour_scale()) as f32
    } else {
        raw as f32
    }
}

/// Stores the nine role values of vertex `k`.
#[inline]
fn store(
    k: usize,
    values: &[f32; 9],
    positions: &mut [Vec3],
    normals: Option<&mut [Vec3]>,
    colors: Option<&mut [Vec3]>,
) {
    positions[k] = Vec3::new(values[0], values[1], values[2]);
    if let Some(n) = normals {
        n[k] = Vec3::new(values[3], values[4], values[5]);
    }
    if let Some(c) = colors {
        c[k] = Vec3::new(values[6], values[7], values[8]);
    }
}

/// The element a record belongs to, for messages.
fn describe(e: &Element, record: u64) -> String {
    format!("element {} record {record} (0-based)", e.name)
}

#[cfg(test)]
mod tests;
