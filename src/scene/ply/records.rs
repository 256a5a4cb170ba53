//! The record-by-record PLY reader, for any layout: ASCII (words separated by white space, records
//! need not be one per line) and binary with lists anywhere. Elements are read in file order
//! through a buffered reader; unknown elements and properties are skipped by their size (binary)
//! or word count (ASCII), lists included. Polygons are triangulated as fans.
//!
//! Every allocation is bounded by the file's size: element counts were checked against it
//! (`check_sizes`), and a list's items are read one by one (binary lists are first checked
//! against the bytes left).

use std::fs::File;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};

use super::header::{Format, Header, Kind, Scalar};
use super::{describe, role_value, store, Layout, Parsed, Vertices};
use crate::scene::dropped::Dropped;

/// Buffer of the reader.
const BUFFER_BYTES: usize = 1 << 20;
/// The longest ASCII word accepted (a number never needs more).
const MAX_WORD: usize = 64;

/// A source of PLY values.
trait Values {
    /// An integer of type `t` (list counts and indices); floats are an error.
    fn int(&mut self, t: Scalar) -> Result<i64, String>;
    /// Any number of type `t`.
    fn real(&mut self, t: Scalar) -> Result<f64, String>;
    /// Skips `n` values of type `t`.
    fn skip(&mut self, t: Scalar, n: u64) -> Result<(), String>;
}

struct Binary {
    reader: BufReader<File>,
    big: bool,
    /// Bytes left in the file.
    left: u64,
}

impl Binary {
    fn bytes(&mut self, t: Scalar) -> Result<[u8; 8], String> {
        let n = t.size();
        if (n as u64) > self.left {
            return Err("the file ends in the middle of it (truncated)".into());
        }
        let mut b = [0u8; 8];
        self.reader
            .read_exact(&mut b[..n])
            .map_err(|e| format!("reading: {e}"))?;
        self.left -= n as u64;
        Ok(b)
    }
}

impl Values for Binary {
    fn int(&mut self, t: Scalar) -> Result<i64, String> {
        let b = self.bytes(t)?;
        t.decode_int(&b, self.big)
            .ok_or_else(|| "a float where an integer is needed".into())
    }
    fn real(&mut self, t: Scalar) -> Result<f64, String> {
        let b = self.bytes(t)?;
        Ok(t.decode_f64(&b, self.big))
    }
    fn skip(&mut self, t: Scalar, n: u64) -> Result<(), String> {
        let bytes = n
            .checked_mul(t.size() as u64)
            .filter(|&b| b <= self.left)
            .ok_or("the file ends in the middle of it (truncated)")?;
        let skip = i64::try_from(bytes).map_err(|_| "a list too long to skip".to_string())?;
        self.reader
            .seek_relative(skip)
            .map_err(|e| format!("reading: {e}"))?;
        self.left -= bytes;
        Ok(())
    }
}

struct Ascii {
    reader: BufReader<File>,
    word: Vec<u8>,
}

impl Ascii {
    /// The next word, or an error at the end of the file.
    fn word(&mut self) -> Result<&str, String> {
        self.word.clear();
        loop {
            let buf = self
                .reader
                .fill_buf()
                .map_err(|e| format!("reading: {e}"))?;
            if buf.is_empty() {
                break;
            }
            let mut used = 0;
            let mut done = false;
            for &b in buf {
                if b.is_ascii_whitespace() {
                    if !self.word.is_empty() {
                        done = true;
                        break;
                    }
                } else {
                    if self.word.len() == MAX_WORD {
                        return Err(format!("a word longer than {MAX_WORD} bytes"));
                    }
                    self.word.push(b);
                }
                used += 1;
            }
            self.reader.consume(used);
            if done {
                break;
            }
        }
        if self.word.is_empty() {
            return Err("the file ends in the middle of it (truncated)".into());
        }
        std::str::from_utf8(&self.word).map_err(|_| "a word that is not text".to_string())
    }
}

impl Values for Ascii {
    fn int(&mut self, _t: Scalar) -> Result<i64, String> {
        let w = self.word()?;
        w.parse().map_err(|_| format!("{w:?} is not an integer"))
    }
    fn real(&mut self, t: Scalar) -> Result<f64, String> {
        let w = self.word()?;
        if t.is_integer() {
            return w
                .parse::<i64>()
                .map(|i| i as f64)
                .map_err(|_| format!("{w:?} is not an integer"));
        }
        w.parse().map_err(|_| format!("{w:?} is not a number"))
    }
    fn skip(&mut self, _t: Scalar, n: u64) -> Result<(), String> {
        for _ in 0..n {
            self.word()?;
        }
        Ok(())
    }
}

/// Reads elements `first..` of the file from byte `offset`; `vertices` are those already read
/// (then the vertex element is before `first`), else the vertex element is read here.
pub(super) fn read(
    file: &File,
    header: &Header,
    layout: &Layout,
    vertices: Option<Vertices>,
    first: usize,
    offset: u64,
) -> Result<Parsed, String> {
    let mut f = file.try_clone().map_err(|e| format!("reading: {e}"))?;
    let len = f.metadata().map_err(|e| format!("reading: {e}"))?.len();
    f.seek(SeekFrom::Start(offset))
        .map_err(|e| format!("reading: {e}"))?;
    let reader = BufReader::with_capacity(BUFFER_BYTES, f);
    match header.format {
        Format::Ascii => read_with(
            &mut Ascii {
                reader,
                word: Vec::with_capacity(MAX_WORD),
            },
            header,
            layout,
            vertices,
            first,
            len.saturating_sub(offset),
        ),
        Format::BinaryLittleEndian | Format::BinaryBigEndian => read_with(
            &mut Binary {
                reader,
                big: header.format == Format::BinaryBigEndian,
                left: len.saturating_sub(offset),
            },
            header,
            layout,
            vertices,
            first,
            len.saturating_sub(offset),
        ),
    }
}

fn read_with(
    src: &mut dyn Values,
    header: &Header,
    layout: &Layout,
    vertices: Option<Vertices>,
    first: usize,
    left: u64,
) -> Result<Parsed, String> {
    let ascii = header.format == Format::Ascii;
    let have_vertices = vertices.is_some();
    let mut vertices = vertices.unwrap_or_else(|| Vertices::zeroed(layout));
    let nv = layout.vertex_count as u64;
    let faces = &header.elements[layout.face];
    // Counts were checked against the file size, lists counted empty: reserve for triangles
    // only as many as the bytes left could hold (a fan of polygons grows the array).
    let triangle_bytes = match faces.properties[layout.indices].kind {
        Kind::List { count, item } if !ascii => (count.size() + 3 * item.size()) as u64,
        _ => 8,
    };
    let room = usize::try_from(left / triangle_bytes).unwrap_or(usize::MAX);
    let mut indices: Vec<[u32; 3]> = Vec::with_capacity((faces.count as usize).min(room));
    let mut polygon: Vec<u32> = Vec::new();
    for (ei, e) in header.elements.iter().enumerate().skip(first) {
        if e.properties.is_empty() {
            // Nothing to read, whatever the count says (which no file size bounds).
            continue;
        }
        let is_vertex = ei == layout.vertex && !have_vertices;
        let is_face = ei == layout.face;
        for record in 0..e.count {
            let at = |m: String| format!("{}: {m}", describe(e, record));
            let mut values = [0f32; 9];
            for (pi, p) in e.properties.iter().enumerate() {
                match p.kind {
                    Kind::Scalar(t) => match layout.roles.get(pi).copied().flatten() {
                        Some(role) if is_vertex => {
                            values[role] = role_value(role, src.real(t).map_err(at)?, t);
                        }
                        _ => src.skip(t, 1).map_err(at)?,
                    },
                    Kind::List { count, item } => {
                        let n = src.int(count).map_err(at)?;
                        if is_face && pi == layout.indices {
                            if n < 3 {
                                return Err(at(format!(
                                    "a face with {n} vertices (at least 3 are needed)"
                                )));
                            }
                            polygon.clear();
                            for _ in 0..n {
                                let i = src.int(item).map_err(at)?;
                                if i < 0 || i as u64 >= nv {
                                    return Err(at(format!(
                                        "vertex index {i} out of range (the file has {nv} vertices)"
                                    )));
                                }
                                polygon.push(i as u32);
                            }
                            for k in 1..polygon.len() - 1 {
                                indices.push([polygon[0], polygon[k], polygon[k + 1]]);
                            }
                            if indices.len() >= (u32::MAX - 1) as usize {
                                return Err(at("more than 2^32 - 2 triangles".into()));
                            }
                        } else {
                            let n =
                                u64::try_from(n).map_err(|_| at(format!("a list of {n} items")))?;
                            src.skip(item, n).map_err(at)?;
                        }
                    }
                }
            }
            if is_vertex {
                let k = record as usize;
                store(
                    k,
                    &values,
                    &mut vertices.positions,
                    vertices.normals.as_deref_mut(),
                    vertices.colors.as_deref_mut(),
                );
            }
        }
    }
    Ok(Parsed {
        vertices,
        indices,
        dropped: Dropped::default(),
        filtered: false,
    })
}
