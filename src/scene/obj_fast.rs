//! The fast path of the OBJ loader: our own parser for the common subset of OBJ (`v x y z`,
//! `vt`, `vn`, `f` with `v`, `v/vt`, `v//vn`, `v/vt/vn` and negative indices, `o`, `g`,
//! `usemtl`, `mtllib`, comments and any statement `tobj` ignores), run over chunks of the text in
//! parallel, that builds the merged mesh arrays directly.
//!
//! It gives exactly what the `tobj` path gives (the same vertices in the same order, the same
//! triangles, materials and warnings; `tests` compares both). Anything outside the subset, and
//! every error, makes it give up ([`Outcome::Fallback`]): the caller then runs the checked `tobj`
//! path, whose messages name the file and the line. So a malformed file costs one more parse, and
//! a well-formed one never meets `tobj`.
//!
//! Two passes over the text, each in parallel over chunks cut at line ends:
//! 1. count lines, `v`, `vt` and `vn` statements per chunk (prefix sums give every chunk the
//!    number of each defined before it, which resolves negative indices and checks the range);
//! 2. parse: positions and normals go straight into their final arrays (disjoint slices), faces
//!    become fans of triangles of resolved 0-based indices.
//!
//! Then one sequential replay of `o`/`g`/`usemtl`/`mtllib` splits the triangles into the models
//! `tobj` would make (a new model at `o`/`g`, or at `usemtl` of another material, once the
//! current one has faces) and merges them as `merge_models` does: a vertex per distinct
//! `(v, vt, vn)` of a model, numbered by first use in the triangles that are kept.

use super::dropped::Dropped;
use glam::Vec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// No `vt` or `vn` reference.
const MISSING: u32 = u32::MAX;
/// Stands for the default grey material until the number of loaded materials is known.
const DEFAULT_PENDING: u32 = u32::MAX;
/// Bytes of text per parallel chunk.
pub(super) const CHUNK_BYTES: usize = 1 << 22;

/// Why the fast path gave up; only for tests and diagnostics.
#[derive(Debug, PartialEq, Eq)]
pub(super) struct Fallback(pub &'static str);

/// A statement that shapes the models, at a triangle offset of its chunk.
#[derive(Debug)]
enum Marker {
    Group,
    Usemtl { name: String, line: usize },
    Mtllib(String),
}

/// What pass 2 gives for one chunk.
#[derive(Default)]
struct ChunkFaces {
    /// Triangles as 0-based position indices.
    tris: Vec<[u32; 3]>,
    /// Per triangle corner `(vt, vn)`, only once a corner of the chunk has one.
    extra: Option<Vec<[[u32; 2]; 3]>>,
    markers: Vec<(usize, Marker)>,
}

/// Counts of pass 1.
#[derive(Clone, Copy, Default)]
struct Counts {
    lines: usize,
    v: usize,
    vt: usize,
    vn: usize,
}

/// The parsed file, before merging.
pub(super) struct Parsed {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    any_vn: bool,
    chunks: Vec<ChunkFaces>,
}

/// What the loader needs from the MTL side: load a library (named as in the `mtllib` line) and
/// return the map from material name to index in the materials loaded so far, or `None` when it
/// could not be read (a warning the loader records). A malformed library is a fallback.
pub(super) trait MtlSource {
    fn load(&mut self, name: &str) -> Result<Option<HashMap<String, usize>>, Fallback>;
    fn material_count(&self) -> usize;
}

/// The merged mesh arrays before the loader's last steps.
pub(super) struct FastMerged {
    pub positions: Vec<Vec3>,
    pub indices: Vec<[u32; 3]>,
    /// One per vertex when the file has normals (zero where a vertex has none).
    pub normals: Vec<Vec3>,
    /// Every non-empty model has a normal at every vertex; some model has one somewhere.
    pub all_normals: bool,
    pub some_normals: bool,
    /// Material per triangle; [`DEFAULT_PENDING`] for the default grey (see [`set_default`]).
    pub materials: Vec<u32>,
    pub default_used: bool,
    /// Every distinct `usemtl` name with its first line.
    pub usemtl: Vec<(String, usize)>,
    /// Triangles dropped for a non-finite vertex, and for zero area.
    pub dropped: Dropped,
}

/// Gives the triangles of the default grey material its index `id`.
pub(super) fn set_default(materials: &mut [u32], id: u32) {
    materials
        .par_iter_mut()
        .filter(|m| **m == DEFAULT_PENDING)
        .for_each(|m| *m = id);
}

/// Splits `text` into chunks of about `chunk_bytes` ending after a `\n` (the last one at the end).
fn chunks(text: &str, chunk_bytes: usize) -> Vec<&str> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(text.len() / chunk_bytes.max(1) + 1);
    let mut start = 0;
    while start < bytes.len() {
        let mut end = (start + chunk_bytes.max(1)).min(bytes.len());
        while end < bytes.len() && bytes[end - 1] != b'\n' {
            end += 1;
        }
        out.push(&text[start..end]);
        start = end;
    }
    out
}

/// The words of a line, as `str::split_whitespace` gives them. For an ASCII line (nearly every
/// line of a large file) a byte scan gives the same words without decoding characters: in ASCII,
/// Unicode's white space is exactly tab, line feed, vertical tab, form feed, carriage return and
/// space.
enum Words<'a> {
    Ascii { line: &'a str, pos: usize },
    Unicode(std::str::SplitWhitespace<'a>),
}

fn is_space(b: u8) -> bool {
    matches!(b, b'\t' | b'\n' | 0x0b | 0x0c | b'\r' | b' ')
}

impl<'a> Words<'a> {
    fn new(line: &'a str) -> Self {
        if line.is_ascii() {
            Words::Ascii { line, pos: 0 }
        } else {
            Words::Unicode(line.split_whitespace())
        }
    }
}

impl<'a> Iterator for Words<'a> {
    type Item = &'a str;

    #[inline]
    fn next(&mut self) -> Option<&'a str> {
        match self {
            Words::Ascii { line, pos } => {
                let bytes = line.as_bytes();
                let mut start = *pos;
                while start < bytes.len() && is_space(bytes[start]) {
                    start += 1;
                }
                if start == bytes.len() {
                    *pos = start;
                    return None;
                }
                let mut end = start + 1;
                while end < bytes.len() && !is_space(bytes[end]) {
                    end += 1;
                }
                *pos = end;
                // ASCII: every byte offset is a character boundary.
                line.get(start..end)
            }
            Words::Unicode(words) => words.next(),
        }
    }
}

/// Splits a face word at `/`: the same pieces as `str::split('/')` (`/` is one byte in UTF-8).
fn slash_parts(word: &str) -> impl Iterator<Item = &str> {
    let mut rest = Some(word);
    std::iter::from_fn(move || {
        let r = rest?;
        match r.as_bytes().iter().position(|&b| b == b'/') {
            Some(i) => {
                rest = r.get(i + 1..);
                r.get(..i)
            }
            None => {
                rest = None;
                Some(r)
            }
        }
    })
}

/// `word.parse::<i64>().ok()`, without the generic parser's overhead: an optional `+` or `-`,
/// then one or more ASCII digits, and no overflow.
fn parse_i64(word: &str) -> Option<i64> {
    let bytes = word.as_bytes();
    let (negative, digits) = match bytes.first()? {
        b'-' => (true, &bytes[1..]),
        b'+' => (false, &bytes[1..]),
        _ => (false, bytes),
    };
    if digits.is_empty() {
        return None;
    }
    let mut x: i64 = 0;
    for &b in digits {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            return None;
        }
        x = x.checked_mul(10)?;
        x = if negative {
            x.checked_sub(i64::from(d))?
        } else {
            x.checked_add(i64::from(d))?
        };
    }
    Some(x)
}

fn count(chunk: &str) -> Counts {
    let mut c = Counts::default();
    for line in chunk.lines() {
        c.lines += 1;
        match Words::new(line).next() {
            Some("v") => c.v += 1,
            Some("vt") => c.vt += 1,
            Some("vn") => c.vn += 1,
            _ => {}
        }
    }
    c
}

fn vec3<'a>(words: &mut impl Iterator<Item = &'a str>) -> Option<Vec3> {
    let mut v = [0.0f32; 3];
    for x in &mut v {
        *x = words.next()?.parse().ok()?;
    }
    Some(Vec3::from(v))
}

/// A face index (1-based, or negative relative to the `defined` elements so far) as 0-based;
/// `checked` applies the range check of the `tobj` path (else only what `tobj` would compute).
fn resolve(word: &str, defined: usize, checked: bool) -> Result<u32, Fallback> {
    let x = parse_i64(word).ok_or(Fallback("face index"))?;
    if checked && (x == 0 || x.unsigned_abs() > defined as u64) {
        return Err(Fallback("face index out of range"));
    }
    let i = if x < 0 { defined as i64 + x } else { x - 1 };
    u32::try_from(i)
        .ok()
        .filter(|&i| i != MISSING)
        .ok_or(Fallback("face index beyond u32"))
}

/// Pass 2 over one chunk. `base` counts what precedes the chunk; `any` says which of `vt`, `vn`
/// the whole file has (the `tobj` path checks those references only then).
fn parse_chunk(
    chunk: &str,
    base: Counts,
    any_vt: bool,
    any_vn: bool,
    positions: &mut [Vec3],
    normals: &mut [Vec3],
) -> Result<ChunkFaces, Fallback> {
    let mut out = ChunkFaces::default();
    let (mut nv, mut nvt, mut nvn) = (0usize, 0usize, 0usize);
    let mut corners: Vec<(u32, [u32; 2])> = Vec::new();
    for (i, line) in chunk.lines().enumerate() {
        let mut words = Words::new(line);
        match words.next() {
            Some("v") => {
                let p = vec3(&mut words).ok_or(Fallback("vertex"))?;
                if words.next().is_some() {
                    return Err(Fallback("vertex weight or colour"));
                }
                positions[nv] = p;
                nv += 1;
            }
            Some("vn") => {
                normals[nvn] = vec3(&mut words).ok_or(Fallback("normal"))?;
                nvn += 1;
            }
            Some("vt") => {
                for _ in 0..2 {
                    let w = words.next().ok_or(Fallback("texture coordinate"))?;
                    w.parse::<f32>()
                        .map_err(|_| Fallback("texture coordinate"))?;
                }
                nvt += 1;
            }
            Some("f") => {
                corners.clear();
                for word in words {
                    let mut parts = slash_parts(word);
                    let v = parts.next().unwrap_or_default();
                    if v.is_empty() {
                        return Err(Fallback("face vertex without index"));
                    }
                    let v = resolve(v, base.v + nv, true)?;
                    let mut extra = [MISSING; 2];
                    for (k, (defined, any)) in [(base.vt + nvt, any_vt), (base.vn + nvn, any_vn)]
                        .into_iter()
                        .enumerate()
                    {
                        match parts.next() {
                            Some(s) if !s.is_empty() => extra[k] = resolve(s, defined, any)?,
                            _ => {}
                        }
                    }
                    if parts.next().is_some() {
                        return Err(Fallback("face vertex with more than v/vt/vn"));
                    }
                    corners.push((v, extra));
                }
                if corners.len() < 3 {
                    return Err(Fallback("face with fewer than three vertices"));
                }
                let has_extra = corners.iter().any(|c| c.1 != [MISSING; 2]);
                if has_extra && out.extra.is_none() {
                    out.extra = Some(vec![[[MISSING; 2]; 3]; out.tris.len()]);
                }
                let (a, rest) = corners.split_first().expect("three corners");
                for pair in rest.windows(2) {
                    out.tris.push([a.0, pair[0].0, pair[1].0]);
                    if let Some(extra) = &mut out.extra {
                        extra.push([a.1, pair[0].1, pair[1].1]);
                    }
                }
            }
            Some("o") | Some("g") => out.markers.push((out.tris.len(), Marker::Group)),
            Some("usemtl") => {
                let name = line
                    .split_once(' ')
                    .map(|(_, n)| n.trim())
                    .unwrap_or_default();
                if name.is_empty() {
                    return Err(Fallback("usemtl without a name"));
                }
                let line = base.lines + i + 1;
                out.markers.push((
                    out.tris.len(),
                    Marker::Usemtl {
                        name: name.to_string(),
                        line,
                    },
                ));
            }
            Some("mtllib") => {
                let name = line.split_once(' ').unwrap_or_default().1.trim();
                out.markers
                    .push((out.tris.len(), Marker::Mtllib(name.to_string())));
            }
            Some("l") => return Err(Fallback("line element")),
            // What the checked path also skips silently: points, smoothing groups, comments.
            Some("p") | Some("s") | None => {}
            Some(k) if k.starts_with('#') => {}
            // Anything else is warned about by the checked path, with its line: defer to it.
            Some(_) => return Err(Fallback("unknown statement")),
        }
    }
    Ok(out)
}

/// Both passes over `text`.
pub(super) fn parse(text: &str, chunk_bytes: usize) -> Result<Parsed, Fallback> {
    let pieces = chunks(text, chunk_bytes);
    let counts: Vec<Counts> = pieces.par_iter().map(|c| count(c)).collect();
    let mut bases = Vec::with_capacity(counts.len());
    let mut total = Counts::default();
    for c in &counts {
        bases.push(total);
        total.lines += c.lines;
        total.v += c.v;
        total.vt += c.vt;
        total.vn += c.vn;
    }
    let (any_vt, any_vn) = (total.vt > 0, total.vn > 0);
    // One more for the padding vertex `TriangleMesh` appends, should `merge` keep this array.
    let mut positions = Vec::with_capacity(total.v + 1);
    positions.resize(total.v, Vec3::ZERO);
    let mut normals = vec![Vec3::ZERO; total.vn];
    // Disjoint slices of the final arrays, one per chunk.
    let mut jobs = Vec::with_capacity(pieces.len());
    let (mut pos_rest, mut nrm_rest) = (positions.as_mut_slice(), normals.as_mut_slice());
    for ((piece, c), base) in pieces.iter().zip(&counts).zip(&bases) {
        let (p, pr) = pos_rest.split_at_mut(c.v);
        let (n, nr) = nrm_rest.split_at_mut(c.vn);
        pos_rest = pr;
        nrm_rest = nr;
        jobs.push((*piece, *base, p, n));
    }
    let chunks = jobs
        .into_par_iter()
        .map(|(piece, base, p, n)| parse_chunk(piece, base, any_vt, any_vn, p, n))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Parsed {
        positions,
        normals,
        any_vn,
        chunks,
    })
}

/// The current model while replaying.
struct Model {
    /// Number of this model (1-based; the vertex stamps use it).
    id: u32,
    triangles: usize,
    material: u32,
    all_vn: bool,
    some_vn: bool,
    /// Vertices of this model whose `(vt, vn)` differs from the first seen for its position.
    others: HashMap<[u32; 3], u32>,
}

/// Ends a model: its normals count towards the file's.
fn finish(model: &mut Model, all_normals: &mut bool, some_normals: &mut bool) {
    if model.triangles > 0 {
        *all_normals &= model.all_vn;
        *some_normals |= model.some_vn;
    }
    model.id += 1;
    model.triangles = 0;
    model.all_vn = true;
    model.some_vn = false;
    model.others.clear();
}

/// Replays the model statements and merges the triangles (see the module doc).
pub(super) fn merge(parsed: Parsed, mtl: &mut dyn MtlSource) -> Result<FastMerged, Fallback> {
    let Parsed {
        positions: raw_pos,
        normals: raw_nrm,
        any_vn,
        chunks,
    } = parsed;
    let total_tris: usize = chunks.iter().map(|c| c.tris.len()).sum();
    // Per position: (model stamp, vt, vn, new index) of its first vertex in the current model.
    // Per position: (model stamp, new index) of its first vertex in the current model, and that
    // vertex's (vt, vn), kept only when some corner of the file has one (else always missing).
    let any_extra = chunks.iter().any(|c| c.extra.is_some());
    let mut first: Vec<(u32, u32)> = vec![(0, 0); raw_pos.len()];
    let mut first_extra: Vec<[u32; 2]> = if any_extra {
        vec![[MISSING; 2]; raw_pos.len()]
    } else {
        Vec::new()
    };
    // While every new vertex is the position of the same number (vertices first used in file
    // order, the common case), the positions are `raw_pos`'s prefix: nothing is copied until
    // that stops being true.
    let mut identity = true;
    let mut vertex_count = 0usize;
    let mut positions: Vec<Vec3> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::with_capacity(if any_vn { raw_pos.len() + 1 } else { 0 });
    let mut indices: Vec<[u32; 3]> = Vec::with_capacity(total_tris);
    let mut tri_mats: Vec<u32> = Vec::with_capacity(total_tris);
    let mut usemtl: Vec<(String, usize)> = Vec::new();
    let mut map: HashMap<String, usize> = HashMap::new();
    let mut current: Option<usize> = None;
    let (mut all_normals, mut some_normals, mut default_used) = (true, false, false);
    let mut dropped = Dropped::default();
    let mut model = Model {
        id: 1,
        triangles: 0,
        material: 0,
        all_vn: true,
        some_vn: false,
        others: HashMap::new(),
    };
    let no_extra = [[MISSING; 2]; 3];
    // Each chunk's triangles are freed once they are merged.
    for chunk in chunks {
        let mut next = 0;
        let mut markers = chunk.markers.iter().peekable();
        loop {
            let end = markers.peek().map_or(chunk.tris.len(), |m| m.0);
            for t in next..end {
                let tri = chunk.tris[t];
                let extra = chunk.extra.as_ref().map_or(&no_extra, |e| &e[t]);
                if model.triangles == 0 {
                    model.material = match current {
                        Some(id) if id < mtl.material_count() => id as u32,
                        _ => {
                            default_used = true;
                            DEFAULT_PENDING
                        }
                    };
                }
                model.triangles += 1;
                for e in extra {
                    let has = any_vn && e[1] != MISSING;
                    model.all_vn &= has;
                    model.some_vn |= has;
                }
                let p = tri.map(|i| raw_pos[i as usize]);
                if !dropped.keep(p) {
                    continue;
                }
                let mut out = [0u32; 3];
                for k in 0..3 {
                    let (v, e) = (tri[k], extra[k]);
                    let slot = &mut first[v as usize];
                    let seen = slot.0 == model.id;
                    let known = if seen {
                        let slot_extra = first_extra.get(v as usize).unwrap_or(&[MISSING; 2]);
                        if *slot_extra == e {
                            Some(slot.1)
                        } else {
                            model.others.get(&[v, e[0], e[1]]).copied()
                        }
                    } else {
                        None
                    };
                    out[k] = match known {
                        Some(i) => i,
                        None => {
                            let n = u32::try_from(vertex_count)
                                .ok()
                                .filter(|&n| n < u32::MAX - 1)
                                .ok_or(Fallback("more than 2^32 - 2 vertices"))?;
                            if seen {
                                model.others.insert([v, e[0], e[1]], n);
                            } else {
                                *slot = (model.id, n);
                                if let Some(x) = first_extra.get_mut(v as usize) {
                                    *x = e;
                                }
                            }
                            if identity && v != n {
                                identity = false;
                                positions = Vec::with_capacity(raw_pos.len() + 1);
                                positions.extend_from_slice(&raw_pos[..vertex_count]);
                            }
                            if !identity {
                                positions.push(p[k]);
                            }
                            vertex_count += 1;
                            if any_vn {
                                normals.push(if e[1] != MISSING {
                                    raw_nrm[e[1] as usize]
                                } else {
                                    Vec3::ZERO
                                });
                            }
                            n
                        }
                    };
                }
                indices.push(out);
                tri_mats.push(model.material);
            }
            next = end;
            let Some((_, marker)) = markers.next() else {
                break;
            };
            match marker {
                Marker::Group => {
                    if model.triangles > 0 {
                        finish(&mut model, &mut all_normals, &mut some_normals);
                    }
                }
                Marker::Usemtl { name, line } => {
                    let new = map.get(name).copied();
                    if new != current && model.triangles > 0 {
                        finish(&mut model, &mut all_normals, &mut some_normals);
                    }
                    current = new;
                    if !usemtl.iter().any(|(n, _)| n == name) {
                        usemtl.push((name.clone(), *line));
                    }
                }
                Marker::Mtllib(name) => {
                    if let Some(lib) = mtl.load(name)? {
                        map.extend(lib);
                    }
                }
            }
        }
    }
    finish(&mut model, &mut all_normals, &mut some_normals);
    drop(first);
    drop(first_extra);
    let positions = if identity {
        let mut kept = raw_pos;
        kept.truncate(vertex_count);
        // Room for the padding vertex only (unused trailing positions are given back).
        kept.shrink_to(vertex_count + 1);
        kept
    } else {
        drop(raw_pos);
        positions
    };
    Ok(FastMerged {
        positions,
        indices,
        normals,
        all_normals: all_normals && any_vn,
        some_normals,
        materials: tri_mats,
        default_used,
        usemtl,
        dropped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lines that mix every ASCII white-space byte, non-ASCII white space and other characters.
    fn tricky_lines() -> Vec<String> {
        let pieces = [
            "v", "vt", "f", "1/2/3", "-4//5", "+7", "", "/", "//", "a/b/c/d", "1.5e3", "\u{a0}",
            "\u{3000}", "é", "\u{1c}", "#x", "\t", "\x0b", "\x0c", "\r", " ", "  ",
        ];
        let mut out = Vec::new();
        let mut state = 12345u64;
        for _ in 0..3000 {
            let mut line = String::new();
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let n = (state >> 60) as usize;
            for _ in 0..n {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                line.push_str(pieces[(state >> 33) as usize % pieces.len()]);
            }
            out.push(line);
        }
        out
    }

    #[test]
    fn words_are_split_whitespace() {
        for line in tricky_lines() {
            let fast: Vec<&str> = Words::new(&line).collect();
            let std: Vec<&str> = line.split_whitespace().collect();
            assert_eq!(fast, std, "{line:?}");
        }
    }

    #[test]
    fn slash_parts_are_split_at_slash() {
        for line in tricky_lines() {
            let fast: Vec<&str> = slash_parts(&line).collect();
            let std: Vec<&str> = line.split('/').collect();
            assert_eq!(fast, std, "{line:?}");
        }
    }

    #[test]
    fn parse_i64_is_the_standard_parse() {
        let mut words: Vec<String> = [
            "0",
            "-0",
            "+0",
            "1",
            "-1",
            "+",
            "-",
            "",
            "++1",
            "+-1",
            "1-",
            "12a",
            " 1",
            "1 ",
            "007",
            "9223372036854775807",
            "9223372036854775808",
            "-9223372036854775808",
            "-9223372036854775809",
            "99999999999999999999",
            "1.0",
            "1e3",
            "٣",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        words.extend(tricky_lines().into_iter().flat_map(|l| {
            l.split_whitespace()
                .flat_map(|w| w.split('/'))
                .map(str::to_string)
                .collect::<Vec<_>>()
        }));
        for w in words {
            assert_eq!(parse_i64(&w), w.parse::<i64>().ok(), "{w:?}");
        }
    }
}
