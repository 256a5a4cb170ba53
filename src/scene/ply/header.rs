//! The PLY header: the format line, the elements with their counts and properties, and where
//! the data starts.
//!
//! ```text
//! ply
//! format binary_little_endian 1.0        (or ascii, binary_big_endian)
//! comment ...                            (comment and obj_info lines are skipped)
//! Created by ...                         (free text: skipped, see below)
//! element vertex 8
//! property float x                       (char uchar short ushort int uint float double,
//! property list uchar int vertex_indices  or int8 uint8 int16 uint16 int32 uint32 float32 float64)
//! end_header
//! ```
//! Lines end with LF or CR LF. The header is read at most [`MAX_HEADER_BYTES`] far, so a file
//! without `end_header` is an error, not an unbounded read.
//!
//! Old exporters (Blender 2.4x, VCG, some scanner tools) wrote free text into the header without
//! the `comment` keyword, e.g. `Created by Blender3D 247 - www.blender.org, source file: ...`.
//! After the format line, a line whose first word is not a PLY keyword is kept in
//! [`Header::free_text`] and otherwise skipped (the loader warns about it); everything else
//! about the header must still be well formed. Before the format line such a line is an error.

/// How far the header is searched for `end_header`.
pub(super) const MAX_HEADER_BYTES: usize = 1 << 20;

/// How the data after the header is encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Format {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    /// Bytes in the binary formats.
    pub(super) fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    pub(super) fn is_integer(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }

    /// The largest value of an unsigned integer type (the scale of colour channels); 1 for the
    /// others.
    pub(super) fn colour_scale(self) -> f64 {
        match self {
            Self::U8 => 255.0,
            Self::U16 => 65535.0,
            Self::U32 => u32::MAX as f64,
            Self::I8 => 127.0,
            Self::I16 => 32767.0,
            Self::I32 => i32::MAX as f64,
            Self::F32 | Self::F64 => 1.0,
        }
    }

    /// Decodes a value of this type from the front of `b` (at least [`Scalar::size`] bytes).
    #[inline]
    pub(super) fn decode_f64(self, b: &[u8], big: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let a: [u8; $n] = b[..$n].try_into().unwrap_or([0; $n]);
                if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }
            }};
        }
        match self {
            Self::I8 => f64::from(b[0] as i8),
            Self::U8 => f64::from(b[0]),
            Self::I16 => f64::from(get!(i16, 2)),
            Self::U16 => f64::from(get!(u16, 2)),
            Self::I32 => f64::from(get!(i32, 4)),
            Self::U32 => f64::from(get!(u32, 4)),
            Self::F32 => f64::from(get!(f32, 4)),
            Self::F64 => get!(f64, 8),
        }
    }

    /// Decodes an integer of this type from the front of `b`; `None` for the float types.
    #[inline]
    pub(super) fn decode_int(self, b: &[u8], big: bool) -> Option<i64> {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let a: [u8; $n] = b[..$n].try_into().unwrap_or([0; $n]);
                i64::from(if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                })
            }};
        }
        Some(match self {
            Self::I8 => i64::from(b[0] as i8),
            Self::U8 => i64::from(b[0]),
            Self::I16 => get!(i16, 2),
            Self::U16 => get!(u16, 2),
            Self::I32 => get!(i32, 4),
            Self::U32 => get!(u32, 4),
            Self::F32 | Self::F64 => return None,
        })
    }
}

/// A property: one scalar, or a list (a count, then that many items).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Property {
    pub name: String,
    pub kind: Kind,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Element {
    pub name: String,
    pub count: u64,
    pub properties: Vec<Property>,
}

impl Element {
    /// The record size in the binary formats when every property is a scalar.
    pub(super) fn fixed_size(&self) -> Option<usize> {
        self.properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => Some(s.size()),
                Kind::List { .. } => None,
            })
            .sum()
    }

    /// The fewest bytes (binary) a record can take: lists empty.
    pub(super) fn min_binary_size(&self) -> usize {
        self.properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size(),
                Kind::List { count, .. } => count.size(),
            })
            .sum()
    }

    /// The fewest words (ASCII) a record can take: one per property.
    pub(super) fn min_ascii_words(&self) -> usize {
        self.properties.len()
    }

    pub(super) fn property(&self, name: &str) -> Option<usize> {
        self.properties.iter().position(|p| p.name == name)
    }
}

/// A parsed header.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Header {
    pub format: Format,
    pub elements: Vec<Element>,
    /// Byte offset of the first data byte (just after the `end_header` line).
    pub data_offset: usize,
    /// Lines after the format line whose first word is no PLY keyword, skipped: (1-based line
    /// number, the line).
    pub free_text: Vec<(usize, String)>,
}

/// Parses the header at the start of `bytes` (which may hold data after it). Errors name the
/// header line (1-based).
pub(super) fn parse(bytes: &[u8]) -> Result<Header, String> {
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut free_text = Vec::new();
    loop {
        let Some(len) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err(if bytes.len() >= MAX_HEADER_BYTES {
                format!("no end_header line in the first {MAX_HEADER_BYTES} bytes")
            } else {
                "the header ends before its end_header line".into()
            });
        };
        line_no += 1;
        let raw = &bytes[pos..pos + len];
        pos += len + 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let err = |m: String| format!("header line {line_no}: {m}");
        let Ok(line) = std::str::from_utf8(raw) else {
            return Err(err("not text".into()));
        };
        if line_no == 1 {
            if line.trim_end() != "ply" {
                return Err("not a PLY file: the first line is not \"ply\"".into());
            }
            continue;
        }
        let mut words = line.split_ascii_whitespace();
        let Some(key) = words.next() else { continue };
        let args: Vec<&str> = words.collect();
        match key {
            "comment" | "obj_info" => {}
            "format" => {
                if format.is_some() {
                    return Err(err("a second format line".into()));
                }
                let f = match args.as_slice() {
                    ["ascii", v] => (Format::Ascii, *v),
                    ["binary_little_endian", v] => (Format::BinaryLittleEndian, *v),
                    ["binary_big_endian", v] => (Format::BinaryBigEndian, *v),
                    _ => {
                        return Err(err(format!(
                            "unsupported format line {line:?} (expected ascii, \
                             binary_little_endian or binary_big_endian, and a version)"
                        )))
                    }
                };
                if f.1 != "1.0" && f.1 != "1" {
                    return Err(err(format!("unsupported PLY version {:?}", f.1)));
                }
                format = Some(f.0);
            }
            "element" => {
                let [name, count] = args.as_slice() else {
                    return Err(err(format!(
                        "expected \"element NAME COUNT\", found {line:?}"
                    )));
                };
                let count: u64 = count
                    .parse()
                    .map_err(|_| err(format!("element count {count:?} is not a whole number")))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            "property" => {
                let Some(element) = elements.last_mut() else {
                    return Err(err("a property before any element".into()));
                };
                let scalar = |t: &str| {
                    Scalar::parse(t).ok_or_else(|| err(format!("unknown property type {t:?}")))
                };
                let (kind, name) = match args.as_slice() {
                    ["list", count, item, name] => {
                        let count = scalar(count)?;
                        if !count.is_integer() {
                            return Err(err(format!(
                                "list {name:?}: its count type must be an integer type"
                            )));
                        }
                        (
                            Kind::List {
                                count,
                                item: scalar(item)?,
                            },
                            name,
                        )
                    }
                    [t, name] => (Kind::Scalar(scalar(t)?), name),
                    _ => {
                        return Err(err(format!(
                            "expected \"property TYPE NAME\" or \"property list COUNT_TYPE \
                             ITEM_TYPE NAME\", found {line:?}"
                        )))
                    }
                };
                if element.property(name).is_some() {
                    return Err(err(format!(
                        "element {:?} has two properties named {name:?}",
                        element.name
                    )));
                }
                element.properties.push(Property {
                    name: name.to_string(),
                    kind,
                });
            }
            "end_header" => {
                let format = format.ok_or_else(|| "the header has no format line".to_string())?;
                return Ok(Header {
                    format,
                    elements,
                    data_offset: pos,
                    free_text,
                });
            }
            _ if format.is_some() => free_text.push((line_no, line.to_string())),
            other => {
                return Err(err(format!(
                    "unknown header keyword {other:?} before the format line"
                )))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_elements_properties_and_the_data_offset() {
        let text = b"ply\r\nformat binary_big_endian 1.0\r\ncomment made by hand\r\n\
            element vertex 3\r\nproperty double x\r\nproperty float32 y\r\nproperty float z\r\n\
            element face 1\r\nproperty list uint8 uint vertex_index\r\nend_header\r\nDATA";
        let h = parse(text).unwrap();
        assert_eq!(h.format, Format::BinaryBigEndian);
        assert_eq!(&text[h.data_offset..], b"DATA");
        assert_eq!(h.elements.len(), 2);
        assert_eq!(h.elements[0].fixed_size(), Some(16));
        assert_eq!(
            h.elements[1].properties[0].kind,
            Kind::List {
                count: Scalar::U8,
                item: Scalar::U32
            }
        );
        assert_eq!(h.elements[1].fixed_size(), None);
        assert_eq!(h.elements[1].min_binary_size(), 1);
        assert_eq!(h.elements[1].min_ascii_words(), 1);
    }

    #[test]
    fn bad_headers_are_errors_naming_the_line() {
        let cases: [(&[u8], &str); 10] = [
            (b"plx\nformat ascii 1.0\nend_header\n", "not a PLY file"),
            (
                b"ply\nformat binary 1.0\nend_header\n",
                "unsupported format line",
            ),
            (b"ply\nformat ascii 2.0\nend_header\n", "version"),
            (b"ply\nelement vertex 3\nend_header\n", "no format line"),
            (
                b"ply\nformat ascii 1.0\nproperty float x\nend_header\n",
                "line 3",
            ),
            (
                b"ply\nformat ascii 1.0\nelement vertex -3\nend_header\n",
                "whole number",
            ),
            (
                b"ply\nformat ascii 1.0\nelement v 1\nproperty half x\nend_header\n",
                "unknown property type",
            ),
            (
                b"ply\nformat ascii 1.0\nelement f 1\nproperty list float int i\nend_header\n",
                "integer type",
            ),
            (
                b"ply\nformat ascii 1.0\nelement vertex 1\n",
                "ends before its end_header",
            ),
            (
                b"ply\nbogus\nformat ascii 1.0\nend_header\n",
                "unknown header keyword \"bogus\" before the format line",
            ),
        ];
        for (text, needle) in cases {
            let e = parse(text).unwrap_err();
            assert!(e.contains(needle), "{e:?} lacks {needle:?}");
        }
    }

    #[test]
    fn free_text_after_the_format_line_is_kept_and_skipped() {
        let text = b"ply\r\nformat ascii 1.0\r\nCreated by Blender3D 247 - www.blender.org\r\n\
            element vertex 1\r\nproperty float x\r\nVCG  exported\r\nend_header\r\n";
        let h = parse(text).unwrap();
        assert_eq!(
            h.free_text,
            vec![
                (3, "Created by Blender3D 247 - www.blender.org".to_string()),
                (6, "VCG  exported".to_string())
            ]
        );
        assert_eq!(h.elements.len(), 1);
        assert_eq!(h.elements[0].properties.len(), 1);
        // A free-text line does not excuse a broken header around it.
        for (text, needle) in [
            (
                &b"ply\nformat ascii 1.0\nCreated by me\nproperty float x\nend_header\n"[..],
                "a property before any element",
            ),
            (
                b"ply\nformat ascii 1.0\nCreated by me\nelement v 1\nproperty half x\nend_header\n",
                "unknown property type",
            ),
            (
                b"ply\nformat ascii 1.0\nCreated by me\nelement v 1\n",
                "ends before its end_header",
            ),
        ] {
            let e = parse(text).unwrap_err();
            assert!(e.contains(needle), "{e:?} lacks {needle:?}");
        }
    }

    #[test]
    fn decodes_every_scalar_type_in_both_byte_orders() {
        let v = -2.5f64;
        for big in [false, true] {
            let enc = |b: Vec<u8>| {
                if big {
                    b.into_iter().rev().collect()
                } else {
                    b
                }
            };
            let f32b = enc((v as f32).to_le_bytes().to_vec());
            let f64b = enc(v.to_le_bytes().to_vec());
            assert_eq!(Scalar::F32.decode_f64(&f32b, big), v);
            assert_eq!(Scalar::F64.decode_f64(&f64b, big), v);
            assert_eq!(
                Scalar::I16.decode_int(&enc((-7i16).to_le_bytes().to_vec()), big),
                Some(-7)
            );
            assert_eq!(
                Scalar::U32.decode_int(&enc(4_000_000_000u32.to_le_bytes().to_vec()), big),
                Some(4_000_000_000)
            );
            assert_eq!(Scalar::I8.decode_int(&[0xff], big), Some(-1));
            assert_eq!(Scalar::F32.decode_int(&f32b, big), None);
        }
    }
}
