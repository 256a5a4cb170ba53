//! The transform keys of a scene file's `[[mesh]]` and `[[mesh.instance]]` tables, read into an
//! affine map in double precision (pbrt-v4 §6.2: translations, scalings, rotations about an axis
//! and their composition).
//!
//! - `translate = [x, y, z]`;
//! - `rotate = [rx, ry, rz]`: Euler angles in degrees about the fixed X, then Y, then Z axis
//!   (R = R_z · R_y · R_x), or `rotate = { axis = [x, y, z], degrees = a }`: `a` degrees about
//!   the axis, counter-clockwise when the axis points at the viewer (right-handed);
//! - `scale = s` (uniform) or `scale = [sx, sy, sz]` (per axis; a negative factor mirrors);
//! - `matrix = [[m00, m01, m02, m03], [m10, ...], [m20, ...]]` (optionally a fourth row
//!   `[0, 0, 0, 1]`): the full affine map, rows as written, applied to column vectors
//!   (`p' = M p`, translation in the last column). It cannot be combined with the other three.
//!
//! Without `matrix`, the map is `T · R · S`: a point is scaled first, then rotated, then
//! translated. Every map is checked by [`Transform::new`] (finite, not singular).

use std::fmt;

use glam::{DAffine3, DMat3, DVec3};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;

use crate::geometry::Transform;

/// `rotate`: Euler angles (degrees, X then Y then Z) or an axis and an angle in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rotation {
    Euler([f64; 3]),
    Axis { axis: [f64; 3], degrees: f64 },
}

/// `scale`: one factor or one per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    Uniform(f64),
    PerAxis([f64; 3]),
}

/// The transform keys of one table, as written.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TransformKeys {
    pub translate: Option<[f64; 3]>,
    pub rotate: Option<Rotation>,
    pub scale: Option<Scale>,
    pub matrix: Option<Vec<Vec<f64>>>,
}

impl TransformKeys {
    /// The affine map the keys describe (the identity without any), checked by
    /// [`Transform::new`]; the message names the offending key.
    pub fn to_affine(&self) -> Result<DAffine3, String> {
        let m = if let Some(rows) = &self.matrix {
            if self.translate.is_some() || self.rotate.is_some() || self.scale.is_some() {
                return Err(
                    "`matrix` cannot be combined with `translate`, `rotate` or `scale`".into(),
                );
            }
            matrix(rows)?
        } else {
            let t = DVec3::from(self.translate.unwrap_or([0.0; 3]));
            let r = match self.rotate {
                None => DMat3::IDENTITY,
                Some(Rotation::Euler([x, y, z])) => {
                    DMat3::from_rotation_z(z.to_radians())
                        * DMat3::from_rotation_y(y.to_radians())
                        * DMat3::from_rotation_x(x.to_radians())
                }
                Some(Rotation::Axis { axis, degrees }) => {
                    let a = DVec3::from(axis);
                    let len = a.length();
                    if !(len > 0.0 && len.is_finite() && degrees.is_finite()) {
                        return Err(format!(
                            "rotate: the axis {axis:?} must be a finite non-zero vector and the \
                             angle {degrees} finite"
                        ));
                    }
                    DMat3::from_axis_angle(a / len, degrees.to_radians())
                }
            };
            let s = match self.scale {
                None => DVec3::ONE,
                Some(Scale::Uniform(s)) => DVec3::splat(s),
                Some(Scale::PerAxis(s)) => DVec3::from(s),
            };
            DAffine3::from_mat3_translation(r * DMat3::from_diagonal(s), t)
        };
        Transform::new(m).map_err(|e| {
            let keys: Vec<&str> = [
                ("translate", self.translate.is_some()),
                ("rotate", self.rotate.is_some()),
                ("scale", self.scale.is_some()),
                ("matrix", self.matrix.is_some()),
            ]
            .iter()
            .filter(|(_, given)| *given)
            .map(|(k, _)| *k)
            .collect();
            format!("{}: {e}", keys.join(", "))
        })?;
        Ok(m)
    }
}

/// `matrix`: three rows of four numbers, or four with the last `[0, 0, 0, 1]`.
fn matrix(rows: &[Vec<f64>]) -> Result<DAffine3, String> {
    if !(rows.len() == 3 || rows.len() == 4) || rows.iter().any(|r| r.len() != 4) {
        return Err(format!(
            "matrix: expected 3 or 4 rows of 4 numbers, got {} rows of {:?} numbers",
            rows.len(),
            rows.iter().map(Vec::len).collect::<Vec<_>>()
        ));
    }
    if let Some(last) = rows.get(3) {
        if last.as_slice() != [0.0, 0.0, 0.0, 1.0] {
            return Err(format!(
                "matrix: the fourth row must be [0, 0, 0, 1] (an affine map), got {last:?}"
            ));
        }
    }
    let col = |j: usize| DVec3::new(rows[0][j], rows[1][j], rows[2][j]);
    Ok(DAffine3::from_cols(col(0), col(1), col(2), col(3)))
}

impl<'de> Deserialize<'de> for Rotation {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Rotation;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "Euler angles in degrees `[rx, ry, rz]` or `{ axis = [x, y, z], degrees = a }`",
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Rotation, A::Error> {
                Ok(Rotation::Euler(three(seq, &self)?))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Rotation, A::Error> {
                let (mut axis, mut degrees) = (None, None);
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "axis" => axis = Some(map.next_value::<[f64; 3]>()?),
                        "degrees" => degrees = Some(map.next_value::<f64>()?),
                        other => return Err(de::Error::unknown_field(other, &["axis", "degrees"])),
                    }
                }
                Ok(Rotation::Axis {
                    axis: axis.ok_or_else(|| de::Error::missing_field("axis"))?,
                    degrees: degrees.ok_or_else(|| de::Error::missing_field("degrees"))?,
                })
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for Scale {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Scale;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number (uniform scale) or `[sx, sy, sz]`")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Scale, E> {
                Ok(Scale::Uniform(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Scale, E> {
                Ok(Scale::Uniform(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Scale, E> {
                Ok(Scale::Uniform(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Scale, A::Error> {
                Ok(Scale::PerAxis(three(seq, &self)?))
            }
        }
        d.deserialize_any(V)
    }
}

/// Exactly three numbers from `seq`.
fn three<'de, A: SeqAccess<'de>>(
    mut seq: A,
    expected: &dyn de::Expected,
) -> Result<[f64; 3], A::Error> {
    let mut v = Vec::with_capacity(3);
    while let Some(x) = seq.next_element::<f64>()? {
        v.push(x);
    }
    let n = v.len();
    v.try_into()
        .map_err(|_| de::Error::invalid_length(n, expected))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize)]
    struct T {
        rotate: Option<Rotation>,
        scale: Option<Scale>,
    }

    fn parse(s: &str) -> Result<T, String> {
        toml::from_str(s).map_err(|e: toml::de::Error| e.to_string())
    }

    #[test]
    fn reads_both_rotation_and_scale_forms() {
        let t = parse("rotate = [0, 90, 0]\nscale = 2").unwrap();
        assert_eq!(t.rotate, Some(Rotation::Euler([0.0, 90.0, 0.0])));
        assert_eq!(t.scale, Some(Scale::Uniform(2.0)));
        let t =
            parse("rotate = { axis = [0, 0, 1], degrees = 45.5 }\nscale = [1, 2.5, -1]").unwrap();
        assert_eq!(
            t.rotate,
            Some(Rotation::Axis {
                axis: [0.0, 0.0, 1.0],
                degrees: 45.5
            })
        );
        assert_eq!(t.scale, Some(Scale::PerAxis([1.0, 2.5, -1.0])));
        for bad in [
            "rotate = [1, 2]",
            "rotate = { axis = [0, 1, 0] }",
            "rotate = { axis = [0, 1, 0], degrees = 3, turns = 1 }",
            "scale = \"big\"",
            "scale = [1, 2, 3, 4]",
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
        assert!(
            parse("rotate = { axis = [0, 1, 0], degrees = 3, turns = 1 }")
                .unwrap_err()
                .contains("turns")
        );
    }

    #[test]
    fn composes_scale_then_rotate_then_translate() {
        let keys = TransformKeys {
            translate: Some([10.0, 0.0, 0.0]),
            rotate: Some(Rotation::Axis {
                axis: [0.0, 0.0, 2.0],
                degrees: 90.0,
            }),
            scale: Some(Scale::PerAxis([2.0, 1.0, 1.0])),
            matrix: None,
        };
        let m = keys.to_affine().unwrap();
        // x = 1 → scaled to 2 → rotated onto +y → translated.
        let p = m.transform_point3(DVec3::X);
        assert!((p - DVec3::new(10.0, 2.0, 0.0)).length() < 1e-12, "{p}");
        // Euler: X first, then Y, then Z.
        let e = TransformKeys {
            rotate: Some(Rotation::Euler([90.0, 0.0, 90.0])),
            ..Default::default()
        };
        let p = e.to_affine().unwrap().transform_point3(DVec3::Y);
        // Y → (about X) → Z → (about Z) stays Z.
        assert!((p - DVec3::Z).length() < 1e-12, "{p}");
        let q = e.to_affine().unwrap().transform_point3(DVec3::X);
        // X → (about X) stays X → (about Z) → Y.
        assert!((q - DVec3::Y).length() < 1e-12, "{q}");
    }

    #[test]
    fn matrix_rows_and_errors() {
        let keys = TransformKeys {
            matrix: Some(vec![
                vec![1.0, 0.0, 0.0, 5.0],
                vec![0.0, 2.0, 0.0, 6.0],
                vec![0.0, 0.0, 3.0, 7.0],
                vec![0.0, 0.0, 0.0, 1.0],
            ]),
            ..Default::default()
        };
        let p = keys.to_affine().unwrap().transform_point3(DVec3::ONE);
        assert_eq!(p, DVec3::new(6.0, 8.0, 10.0));
        let mut bad = keys.clone();
        bad.matrix.as_mut().unwrap()[3][0] = 1.0;
        assert!(bad.to_affine().unwrap_err().contains("fourth row"));
        let mut both = keys.clone();
        both.scale = Some(Scale::Uniform(2.0));
        assert!(both.to_affine().unwrap_err().contains("cannot be combined"));
        let singular = TransformKeys {
            scale: Some(Scale::PerAxis([1.0, 0.0, 1.0])),
            ..Default::default()
        };
        let e = singular.to_affine().unwrap_err();
        assert!(e.starts_with("scale: ") && e.contains("singular"), "{e}");
        let nan = TransformKeys {
            translate: Some([0.0, f64::NAN, 0.0]),
            ..Default::default()
        };
        assert!(nan.to_affine().unwrap_err().contains("non-finite"));
        let zero_axis = TransformKeys {
            rotate: Some(Rotation::Axis {
                axis: [0.0; 3],
                degrees: 10.0,
            }),
            ..Default::default()
        };
        assert!(zero_axis.to_affine().unwrap_err().contains("axis"));
    }
}
