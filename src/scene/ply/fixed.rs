//! The parallel reader for the common binary layout: vertex records of a fixed size, and faces
//! that are all triangles, so that face records have a fixed size too (`3 a b c` with the
//! file's count and index types, plus any scalar properties).
//!
//! The data is cut into windows of about [`WINDOW_BYTES`] at record boundaries; each rayon task
//! reads its window with a positioned read (`FileExt::read_exact_at`) into a buffer it reuses and
//! decodes it straight into its own slice of the final arrays (disjoint `chunks_mut`, no
//! `unsafe`). No memory map: mapped file pages would count towards the process's resident set,
//! and the windows make the copy out of the page cache the only extra work.
//!
//! The triangles-only assumption is checked on every record: a face whose count is not 3 stops
//! the parse, and the faces are read again by the record-by-record reader (the vertices are
//! kept). By induction over the records, when every record at the offsets the assumption gives
//! starts with 3, the sequential parse of the file is exactly this one.

use std::fs::File;

use glam::Vec3;
use rayon::prelude::*;

use super::header::{Element, Format, Header, Kind, Scalar};
use super::{role_value, store, Layout, Parsed, Vertices};
use crate::scene::dropped::Dropped;

/// Bytes per window of the parallel reads.
pub(super) const WINDOW_BYTES: usize = 4 << 20;

/// What the parallel reader did.
pub(super) enum Outcome {
    /// The whole mesh.
    Done(Parsed),
    /// The layout is not one this reader handles (nothing was read).
    NotFixed,
    /// The vertices are read, but some face is not a triangle: read the faces from element
    /// `.1` at byte offset `.2` with the record reader.
    NotTriangles(Vertices, usize, u64),
    /// A definite error (index out of range, a read error).
    Failed(String),
}

/// The byte offset and type of one vertex property role.
#[derive(Clone, Copy)]
struct Field {
    offset: usize,
    scalar: Scalar,
}

/// Reads the mesh if the layout is fixed-size (see the module doc).
pub(super) fn read(
    file: &File,
    header: &Header,
    layout: &Layout,
    file_len: u64,
    window: usize,
) -> Outcome {
    let big = match header.format {
        Format::Ascii => return Outcome::NotFixed,
        Format::BinaryLittleEndian => false,
        Format::BinaryBigEndian => true,
    };
    if layout.face < layout.vertex {
        return Outcome::NotFixed;
    }
    // Every element before the faces has a fixed size: their offsets follow from the header.
    let mut offset = header.data_offset as u64;
    let mut vertex_offset = 0;
    for (i, e) in header.elements[..layout.face].iter().enumerate() {
        let Some(size) = e.fixed_size() else {
            return Outcome::NotFixed;
        };
        if i == layout.vertex {
            vertex_offset = offset;
        }
        offset += e.count * size as u64;
    }
    let face_offset = offset;
    let faces = &header.elements[layout.face];
    let Some(tri) = Triangles::new(faces, layout.indices, big) else {
        return Outcome::NotFixed;
    };

    let v = &header.elements[layout.vertex];
    let mut fields = [Field {
        offset: 0,
        scalar: Scalar::U8,
    }; 9];
    let mut at = 0;
    for (p, role) in v.properties.iter().zip(&layout.roles) {
        let Kind::Scalar(scalar) = p.kind else {
            return Outcome::NotFixed;
        };
        if let Some(r) = *role {
            fields[r] = Field { offset: at, scalar };
        }
        at += scalar.size();
    }
    let record = at;
    let mut vertices = Vertices::zeroed(layout);
    if let Err(e) = read_vertices(
        file,
        vertex_offset,
        record,
        &fields,
        big,
        &mut vertices,
        window,
    ) {
        return Outcome::Failed(e);
    }
    let face_count = faces.count as usize;
    if face_offset + faces.count * tri.record as u64 > file_len {
        return Outcome::NotTriangles(vertices, layout.face, face_offset);
    }
    match read_triangles(
        file,
        face_offset,
        face_count,
        &tri,
        &vertices.positions,
        window,
    ) {
        Ok((indices, dropped)) => Outcome::Done(Parsed {
            vertices,
            indices,
            dropped,
            filtered: true,
        }),
        Err(FaceError::NotTriangle) => Outcome::NotTriangles(vertices, layout.face, face_offset),
        Err(FaceError::Failed(m)) => Outcome::Failed(m),
    }
}

/// Reads `n` bytes at `offset` into `buf` (resized), with the error worded for the loader.
fn read_window(file: &File, buf: &mut Vec<u8>, n: usize, offset: u64) -> Result<(), String> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileExt;
        buf.resize(n, 0);
        file.read_exact_at(buf, offset)
            .map_err(|e| format!("reading {n} bytes at byte {offset}: {e}"))
    }
    #[cfg(not(unix))]
    {
        use std::io::{Read, Seek, SeekFrom};
        buf.resize(n, 0);
        let mut f = file;
        f.seek(SeekFrom::Start(offset))
            .and_then(|_| f.read_exact(buf))
            .map_err(|e| format!("reading {n} bytes at byte {offset}: {e}"))
    }
}

/// One window of vertices: its number and its slices of positions, normals and colours.
type VertexJob<'a> = (
    usize,
    &'a mut [Vec3],
    Option<&'a mut [Vec3]>,
    Option<&'a mut [Vec3]>,
);

fn read_vertices(
    file: &File,
    offset: u64,
    record: usize,
    fields: &[Field; 9],
    big: bool,
    out: &mut Vertices,
    window: usize,
) -> Result<(), String> {
    let per = (window / record.max(1)).max(1);
    let (has_normals, has_colors) = (out.normals.is_some(), out.colors.is_some());
    let mut normals = out.normals.as_mut().map(|n| n.chunks_mut(per));
    let mut colors = out.colors.as_mut().map(|c| c.chunks_mut(per));
    let jobs: Vec<VertexJob> = out
        .positions
        .chunks_mut(per)
        .enumerate()
        .map(|(i, p)| {
            (
                i,
                p,
                normals.as_mut().and_then(Iterator::next),
                colors.as_mut().and_then(Iterator::next),
            )
        })
        .collect();
    let roles: Vec<usize> = (0..9)
        .filter(|&r| r < 3 || (r < 6 && has_normals) || (r >= 6 && has_colors))
        .collect();
    let simple_xyz = !big
        && (0..3).all(|r| fields[r].scalar == Scalar::F32 && fields[r].offset == 4 * r)
        && roles.len() == 3;
    jobs.into_par_iter().try_for_each_init(
        Vec::new,
        |buf, (i, positions, mut normals, mut colors)| {
            let n = positions.len();
            read_window(file, buf, n * record, offset + (i * per * record) as u64)?;
            if simple_xyz {
                for (p, r) in positions.iter_mut().zip(buf.chunks_exact(record)) {
                    let f = |o: usize| f32::from_le_bytes([r[o], r[o + 1], r[o + 2], r[o + 3]]);
                    *p = Vec3::new(f(0), f(4), f(8));
                }
                return Ok(());
            }
            let mut values = [0f32; 9];
            for (k, r) in buf.chunks_exact(record).enumerate() {
                for &role in &roles {
                    let Field { offset, scalar } = fields[role];
                    values[role] = role_value(role, scalar.decode_f64(&r[offset..], big), scalar);
                }
                store(
                    k,
                    &values,
                    positions,
                    normals.as_deref_mut(),
                    colors.as_deref_mut(),
                );
            }
            Ok(())
        },
    )
}

/// The fixed face record of a triangle.
struct Triangles {
    /// Record bytes.
    record: usize,
    /// Offset of the list's count, and its type.
    count_at: usize,
    count: Scalar,
    item: Scalar,
    big: bool,
}

impl Triangles {
    /// The triangle record of `faces` if its only list is the index list.
    fn new(faces: &Element, indices: usize, big: bool) -> Option<Self> {
        let mut record = 0;
        let mut list = None;
        for (i, p) in faces.properties.iter().enumerate() {
            match p.kind {
                Kind::Scalar(s) => record += s.size(),
                Kind::List { count, item } if i == indices => {
                    list = Some((record, count, item));
                    record += count.size() + 3 * item.size();
                }
                Kind::List { .. } => return None,
            }
        }
        let (count_at, count, item) = list?;
        Some(Self {
            record,
            count_at,
            count,
            item,
            big,
        })
    }
}

enum FaceError {
    NotTriangle,
    Failed(String),
}

fn read_triangles(
    file: &File,
    offset: u64,
    count: usize,
    tri: &Triangles,
    positions: &[Vec3],
    window: usize,
) -> Result<(Vec<[u32; 3]>, Dropped), FaceError> {
    let record = tri.record;
    let per = (window / record).max(1);
    let mut indices = vec![[0u32; 3]; count];
    let nv = positions.len();
    let results: Vec<Result<(usize, Dropped), FaceError>> = indices
        .par_chunks_mut(per)
        .enumerate()
        .map_init(Vec::new, |buf, (i, out)| {
            let first = i * per;
            read_window(
                file,
                buf,
                out.len() * record,
                offset + (first * record) as u64,
            )
            .map_err(FaceError::Failed)?;
            let fast = tri.count == Scalar::U8
                && matches!(tri.item, Scalar::I32 | Scalar::U32)
                && !tri.big;
            if fast {
                let signed = tri.item == Scalar::I32;
                decode_triangles(buf, record, first, out, positions, nv, |r| {
                    let r = &r[tri.count_at..];
                    if r[0] != 3 {
                        return None;
                    }
                    let g = |o: usize| {
                        let b = [r[o], r[o + 1], r[o + 2], r[o + 3]];
                        if signed {
                            i64::from(i32::from_le_bytes(b))
                        } else {
                            i64::from(u32::from_le_bytes(b))
                        }
                    };
                    Some([g(1), g(5), g(9)])
                })
            } else {
                let (c, s) = (tri.count.size(), tri.item.size());
                decode_triangles(buf, record, first, out, positions, nv, |r| {
                    let r = &r[tri.count_at..];
                    if tri.count.decode_int(r, tri.big)? != 3 {
                        return None;
                    }
                    let g = |k: usize| tri.item.decode_int(&r[c + k * s..], tri.big);
                    Some([g(0)?, g(1)?, g(2)?])
                })
            }
        })
        .collect();
    // The first window that stopped decides: a later window's index error may come from
    // reading quads as triangles, an earlier window's is the sequential parse's error too.
    let results: Vec<(usize, Dropped)> = results.into_iter().collect::<Result<_, _>>()?;
    // Each window kept its triangles at its start: close the gaps left by dropped ones.
    let mut dropped = Dropped::default();
    let mut kept = 0;
    for (i, (n, d)) in results.iter().enumerate() {
        dropped.non_finite += d.non_finite;
        dropped.zero_area += d.zero_area;
        let start = i * per;
        if start != kept {
            indices.copy_within(start..start + n, kept);
        }
        kept += n;
    }
    indices.truncate(kept);
    Ok((indices, dropped))
}

/// Decodes the triangle records of `buf` (faces `first..`) into `out`, kept ones first; returns
/// how many were kept and why the others were dropped.
fn decode_triangles(
    buf: &[u8],
    record: usize,
    first: usize,
    out: &mut [[u32; 3]],
    positions: &[Vec3],
    nv: usize,
    decode: impl Fn(&[u8]) -> Option<[i64; 3]>,
) -> Result<(usize, Dropped), FaceError> {
    let mut dropped = Dropped::default();
    let mut kept = 0;
    for (k, r) in buf.chunks_exact(record).enumerate() {
        let idx = decode(r).ok_or(FaceError::NotTriangle)?;
        if let Some(&bad) = idx.iter().find(|&&i| i < 0 || i as u64 >= nv as u64) {
            return Err(FaceError::Failed(format!(
                "face {}: vertex index {bad} out of range (the file has {nv} vertices)",
                first + k
            )));
        }
        let idx = idx.map(|i| i as u32);
        if dropped.keep(idx.map(|i| positions[i as usize])) {
            out[kept] = idx;
            kept += 1;
        }
    }
    Ok((kept, dropped))
}
