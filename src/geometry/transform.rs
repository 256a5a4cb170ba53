//! Affine object-to-world transforms of mesh instances (pbrt-v4 §6.2, "Transformations", and
//! §6.2.6 on normals; §7.1.4 on instancing).
//!
//! A [`Transform`] is checked once, when it is made (finite, not singular, representable in single
//! precision), and then carries everything shading and tracing need, in single precision:
//!
//! - `to_world` (points and vectors from the mesh's own space to the scene's);
//! - `to_object`, its inverse (rays into the mesh's space: `o' = M⁻¹ o`, `d' = M⁻¹ d`, so the ray
//!   parameter `t` is the same in both spaces and a hit's `t` needs no conversion);
//! - the normal matrix `(M⁻¹)ᵀ` of the linear part: a normal `n` of the mesh becomes `(M⁻¹)ᵀ n`,
//!   which stays perpendicular to the transformed surface under non-uniform scale and shear;
//! - whether it mirrors (`det M < 0`). Then `(M a) × (M b) = det M · (M⁻¹)ᵀ (a × b)`: the winding
//!   normal of a transformed triangle points against its transformed normal, i.e. mirroring
//!   reverses a triangle's winding as seen in world space.
//!
//! Products and the inverse are computed in double precision and rounded once.

use glam::{Affine3A, DAffine3, DMat3, DVec3, Mat3A, Vec3};

use super::Ray;

/// The smallest `|det M| / (|c0| |c1| |c2|)` (the volume of the parallelepiped spanned by the
/// columns of the linear part over the product of their lengths; 1 for orthogonal columns, 0 for
/// linearly dependent ones) of a transform that is not refused as singular. Below it the columns
/// are within about 10⁻⁶ rad of a common plane, and the single-precision inverse has lost most of
/// its digits.
pub const MIN_VOLUME_RATIO: f64 = 1e-6;

/// Why a transform was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TransformError {
    #[error("the transform has a non-finite entry (NaN or infinite)")]
    NonFinite,
    #[error(
        "the transform is singular: its columns are (nearly) linearly dependent (determinant \
         {det:e}, {ratio:e} of the product of the column lengths, the least accepted is \
         {MIN_VOLUME_RATIO:e}); a zero scale flattens the mesh"
    )]
    Singular { det: f64, ratio: f64 },
    #[error("the transform or its inverse leaves the range of single precision")]
    OutOfRange,
}

/// An affine object-to-world transform, checked and with its inverse and normal matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    to_world: Affine3A,
    to_object: Affine3A,
    /// `(M⁻¹)ᵀ` of the linear part.
    normal: Mat3A,
    /// `det M < 0`.
    mirrored: bool,
    /// Exactly the identity: every method returns its argument unchanged (bit for bit).
    identity: bool,
    /// `det M`.
    det: f64,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform {
        to_world: Affine3A::IDENTITY,
        to_object: Affine3A::IDENTITY,
        normal: Mat3A::IDENTITY,
        mirrored: false,
        identity: true,
        det: 1.0,
    };

    /// Checks `m` (finite, not singular by [`MIN_VOLUME_RATIO`], it and its inverse within single
    /// precision) and rounds it, its inverse and its normal matrix to single precision.
    pub fn new(m: DAffine3) -> Result<Self, TransformError> {
        let cols = [
            m.matrix3.x_axis,
            m.matrix3.y_axis,
            m.matrix3.z_axis,
            m.translation,
        ];
        if !cols.iter().all(|c| c.is_finite()) {
            return Err(TransformError::NonFinite);
        }
        if m == DAffine3::IDENTITY {
            return Ok(Self::IDENTITY);
        }
        let det = m.matrix3.determinant();
        let lengths = cols[0].length() * cols[1].length() * cols[2].length();
        let ratio = det.abs() / lengths;
        // Also false for NaN (a zero column gives 0 / 0).
        if !(ratio >= MIN_VOLUME_RATIO && det.is_finite()) {
            return Err(TransformError::Singular {
                det,
                ratio: if ratio.is_nan() { 0.0 } else { ratio },
            });
        }
        let inverse = m.inverse();
        let normal: DMat3 = inverse.matrix3.transpose();
        let to_world = affine_f32(m);
        let to_object = affine_f32(inverse);
        let normal_f32 = Mat3A::from_cols(
            normal.x_axis.as_vec3().into(),
            normal.y_axis.as_vec3().into(),
            normal.z_axis.as_vec3().into(),
        );
        if !(to_world.is_finite() && to_object.is_finite() && normal_f32.is_finite()) {
            return Err(TransformError::OutOfRange);
        }
        Ok(Self {
            to_world,
            to_object,
            normal: normal_f32,
            mirrored: det < 0.0,
            identity: false,
            det,
        })
    }

    /// [`Transform::new`] of a single-precision affine map.
    pub fn from_affine(m: Affine3A) -> Result<Self, TransformError> {
        Self::new(DAffine3::from_cols(
            m.matrix3.x_axis.as_dvec3(),
            m.matrix3.y_axis.as_dvec3(),
            m.matrix3.z_axis.as_dvec3(),
            m.translation.as_dvec3(),
        ))
    }

    /// Whether this is exactly the identity.
    #[inline(always)]
    pub fn is_identity(&self) -> bool {
        self.identity
    }

    /// Whether it mirrors (`det M < 0`): the winding of every triangle is reversed in world space.
    #[inline(always)]
    pub fn is_mirrored(&self) -> bool {
        self.mirrored
    }

    /// `det M` of the linear part (in double precision, before rounding).
    pub fn determinant(&self) -> f64 {
        self.det
    }

    /// The object-to-world map in single precision (what Embree is given).
    pub fn to_world(&self) -> Affine3A {
        self.to_world
    }

    /// The world-to-object map in single precision.
    pub fn to_object(&self) -> Affine3A {
        self.to_object
    }

    /// A point of the mesh in world space.
    #[inline(always)]
    pub fn point(&self, p: Vec3) -> Vec3 {
        if self.identity {
            return p;
        }
        self.to_world.transform_point3(p)
    }

    /// A triangle's corners in world space (in the mesh's order).
    #[inline(always)]
    pub fn triangle(&self, tri: [Vec3; 3]) -> [Vec3; 3] {
        if self.identity {
            return tri;
        }
        tri.map(|p| self.to_world.transform_point3(p))
    }

    /// A normal of the mesh in world space, `(M⁻¹)ᵀ n`, not normalized.
    #[inline(always)]
    pub fn normal(&self, n: Vec3) -> Vec3 {
        if self.identity {
            return n;
        }
        self.normal * n
    }

    /// A world-space ray in the mesh's space, with the same `t` range (its direction is not
    /// normalized, so `t` keeps its meaning).
    #[inline(always)]
    pub fn ray_to_object(&self, ray: &Ray) -> Ray {
        if self.identity {
            return *ray;
        }
        Ray {
            o: self.to_object.transform_point3(ray.o),
            d: self.to_object.transform_vector3(ray.d),
            tnear: ray.tnear,
            tfar: ray.tfar,
        }
    }

    /// A box around the world-space image of the box `[lo, hi]`: its eight corners transformed in
    /// double precision, then widened by a relative 2⁻²⁰ so that rounding of the single-precision
    /// map used for the points themselves cannot put one outside it.
    pub fn bounds(&self, lo: Vec3, hi: Vec3) -> (Vec3, Vec3) {
        if self.identity {
            return (lo, hi);
        }
        let m = DAffine3::from_cols(
            self.to_world.matrix3.x_axis.as_dvec3(),
            self.to_world.matrix3.y_axis.as_dvec3(),
            self.to_world.matrix3.z_axis.as_dvec3(),
            self.to_world.translation.as_dvec3(),
        );
        let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
        let mut out = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for i in 0..8 {
            let c = DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            let w = m.transform_point3(c);
            out = (out.0.min(w), out.1.max(w));
        }
        let pad = out.0.abs().max(out.1.abs()) * (1.0 / (1u64 << 20) as f64) + 1e-30;
        ((out.0 - pad).as_vec3(), (out.1 + pad).as_vec3())
    }
}

fn affine_f32(m: DAffine3) -> Affine3A {
    Affine3A::from_cols(
        m.matrix3.x_axis.as_vec3().into(),
        m.matrix3.y_axis.as_vec3().into(),
        m.matrix3.z_axis.as_vec3().into(),
        m.translation.as_vec3().into(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scaled(s: DVec3) -> DAffine3 {
        DAffine3::from_scale(s)
    }

    #[test]
    fn identity_is_exact_and_recognized() {
        let t = Transform::new(DAffine3::IDENTITY).unwrap();
        assert!(t.is_identity() && !t.is_mirrored());
        let p = Vec3::new(-0.0, 1.5, -3.25);
        assert_eq!(t.point(p).x.to_bits(), p.x.to_bits());
        assert_eq!(Transform::default(), Transform::IDENTITY);
    }

    #[test]
    fn normals_use_the_inverse_transpose() {
        // A plane x + y = 0 has normal (1, 1, 0); stretching x by 4 tilts the plane towards the
        // y axis, and its normal must stay perpendicular to it.
        let t = Transform::new(scaled(DVec3::new(4.0, 1.0, 1.0))).unwrap();
        let tangent = t.point(Vec3::new(1.0, -1.0, 0.0)) - t.point(Vec3::ZERO);
        let n = t.normal(Vec3::new(1.0, 1.0, 0.0));
        assert!(n.dot(tangent).abs() < 1e-6, "{n} · {tangent}");
        assert!(!t.is_mirrored());
    }

    #[test]
    fn mirroring_reverses_the_winding() {
        let t = Transform::new(scaled(DVec3::new(1.0, 1.0, -1.0))).unwrap();
        assert!(t.is_mirrored());
        assert_eq!(t.determinant(), -1.0);
        // A triangle tilted out of the mirror plane z = 0.
        let tri = [Vec3::ZERO, Vec3::new(1.0, 0.0, 1.0), Vec3::Y];
        let winding = |[a, b, c]: [Vec3; 3]| (b - a).cross(c - a);
        let n_obj = winding(tri);
        let n_world = winding(t.triangle(tri));
        // The winding normal in world space points against the transformed normal.
        assert!(n_world.dot(t.normal(n_obj)) < 0.0);
    }

    #[test]
    fn rays_keep_their_parameter() {
        let m = DAffine3::from_scale_rotation_translation(
            DVec3::new(2.0, 0.5, 3.0),
            glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7),
            DVec3::new(5.0, -1.0, 2.0),
        );
        let t = Transform::new(m).unwrap();
        let ray = Ray::segment(
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(-0.3, 0.2, 1.0),
            0.1,
            7.0,
        );
        let local = t.ray_to_object(&ray);
        for s in [0.5f32, 2.0, 6.0] {
            let back = t.point(local.at(s));
            assert!(
                (back - ray.at(s)).length() < 1e-5,
                "{back} vs {}",
                ray.at(s)
            );
        }
        assert_eq!((local.tnear, local.tfar), (0.1, 7.0));
    }

    #[test]
    fn bounds_contain_every_transformed_corner() {
        let m = DAffine3::from_rotation_z(0.3) * scaled(DVec3::new(1.0, 2.0, 3.0));
        let t = Transform::new(m).unwrap();
        let (lo, hi) = (Vec3::new(-1.0, 0.0, 2.0), Vec3::new(3.0, 1.0, 2.5));
        let (wlo, whi) = t.bounds(lo, hi);
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            let w = t.point(c);
            assert!(
                w.cmpge(wlo).all() && w.cmple(whi).all(),
                "{w} outside {wlo}..{whi}"
            );
        }
    }

    #[test]
    fn refuses_singular_non_finite_and_out_of_range() {
        assert!(matches!(
            Transform::new(scaled(DVec3::new(1.0, 0.0, 1.0))),
            Err(TransformError::Singular { .. })
        ));
        // Two equal columns.
        let m = DAffine3::from_cols(DVec3::X, DVec3::X, DVec3::Z, DVec3::ZERO);
        assert!(matches!(
            Transform::new(m),
            Err(TransformError::Singular { .. })
        ));
        let mut m = DAffine3::IDENTITY;
        m.translation.y = f64::NAN;
        assert_eq!(Transform::new(m), Err(TransformError::NonFinite));
        m.translation.y = f64::INFINITY;
        assert_eq!(Transform::new(m), Err(TransformError::NonFinite));
        assert_eq!(
            Transform::new(scaled(DVec3::splat(1e39))),
            Err(TransformError::OutOfRange)
        );
        // Tiny but well-conditioned is accepted.
        assert!(Transform::new(scaled(DVec3::splat(1e-3))).is_ok());
        let e = Transform::new(scaled(DVec3::new(1.0, 0.0, 1.0))).unwrap_err();
        assert!(e.to_string().contains("singular"), "{e}");
    }
}
