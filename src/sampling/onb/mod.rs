//! Orthonormal bases (local shading frames) around a unit normal `n`: `t`, `b`, `n` right-handed
//! (`t × b = n`), so that local directions have cos θ = z. One file per construction:
//!
//! - [`naive`](OnbKind::Naive): the lecture's frame, a helper axis and two cross products.
//! - [`frisvad`](OnbKind::Frisvad): Frisvad 2012, branch-free except near n = −z; loses precision
//!   as n.z → −1.
//! - [`duff`](OnbKind::Duff): Duff et al. 2017, "Building an Orthonormal Basis, Revisited": the
//!   copysign branch that is stable for every unit normal. The default.

mod duff;
mod frisvad;
mod naive;

use std::fmt;
use std::str::FromStr;

use glam::Vec3;
use thiserror::Error;

/// Which construction [`Frame::new`] uses (the `--onb` option).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum OnbKind {
    /// Smallest |component| of n replaced by 1, two cross products, normalized.
    Naive,
    /// Frisvad 2012, as published.
    Frisvad,
    /// Duff et al. 2017, revised: stable everywhere.
    #[default]
    Duff,
}

impl OnbKind {
    /// Every kind, in the order of [`OnbKind::NAMES`].
    pub const ALL: [OnbKind; 3] = [OnbKind::Naive, OnbKind::Frisvad, OnbKind::Duff];
    /// The names [`FromStr`] accepts and [`Display`](fmt::Display) prints.
    pub const NAMES: [&'static str; 3] = ["naive", "frisvad", "duff"];

    /// The command-line name of this kind.
    pub fn name(self) -> &'static str {
        match self {
            OnbKind::Naive => "naive",
            OnbKind::Frisvad => "frisvad",
            OnbKind::Duff => "duff",
        }
    }
}

impl fmt::Display for OnbKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown frame name.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[error("unknown orthonormal basis {0:?}: expected one of naive, frisvad, duff")]
pub struct ParseOnbKindError(pub String);

impl FromStr for OnbKind {
    type Err = ParseOnbKindError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        OnbKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| ParseOnbKindError(s.to_owned()))
    }
}

/// A right-handed orthonormal frame: tangent `t`, bitangent `b`, normal `n`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub t: Vec3,
    pub b: Vec3,
    pub n: Vec3,
}

impl Frame {
    /// The frame around the unit normal `n` built by `kind`.
    #[inline(always)]
    pub fn new(kind: OnbKind, n: Vec3) -> Frame {
        match kind {
            OnbKind::Naive => Frame::naive(n),
            OnbKind::Frisvad => Frame::frisvad(n),
            OnbKind::Duff => Frame::duff(n),
        }
    }

    /// Local (t, b, n) coordinates to world: `v.x t + v.y b + v.z n`.
    #[inline(always)]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        v.x * self.t + v.y * self.b + v.z * self.n
    }

    /// World to local coordinates: `(v·t, v·b, v·n)`; exact inverse of `to_world` when orthonormal.
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.t), v.dot(self.b), v.dot(self.n))
    }

    /// The largest deviation from orthonormality: max over |t·t − 1|, |b·b − 1|, |t·b|, |t·n|,
    /// |b·n| and the handedness error |t × b − n|∞. Computed in f64 so it measures the frame, not
    /// the check. Assumes `n` is unit (it is the caller's normal).
    pub fn orthonormality_error(&self) -> f64 {
        let (t, b, n) = (self.t.as_dvec3(), self.b.as_dvec3(), self.n.as_dvec3());
        [
            (t.dot(t) - 1.0).abs(),
            (b.dot(b) - 1.0).abs(),
            t.dot(b).abs(),
            t.dot(n).abs(),
            b.dot(n).abs(),
            (t.cross(b) - n).abs().max_element(),
        ]
        .into_iter()
        .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Rng;
    use glam::DVec3;

    /// Duff's bound, with margin: the paper reports errors of a few f32 ulps (~1e-7).
    const DUFF_MAX_ERROR: f64 = 1e-6;

    /// Unit normals: axes, ±0 components, random directions, and a dense log-uniform sweep of
    /// 1 + z from 1e-9 to 1 near n = −z (and the same near +z).
    fn test_normals() -> Vec<Vec3> {
        let mut ns = Vec::new();
        for sx in [0.0f32, -0.0] {
            for sy in [0.0f32, -0.0] {
                for z in [1.0f32, -1.0] {
                    ns.push(Vec3::new(sx, sy, z));
                    ns.push(Vec3::new(z, sx, sy));
                    ns.push(Vec3::new(sy, z, sx));
                }
            }
        }
        let s = std::f32::consts::FRAC_1_SQRT_2;
        ns.extend([
            Vec3::new(s, s, 0.0),
            Vec3::new(-s, 0.0, -s),
            Vec3::new(0.0, s, -s),
        ]);
        let mut rng = Rng::new(2017, 0, 0);
        const SWEEP: usize = 20_000;
        for i in 0..SWEEP {
            // log10(1 + z) uniform in [−9, 0].
            let one_plus_z = 10f64.powf(-9.0 * (i as f64 + 0.5) / SWEEP as f64);
            let z = one_plus_z - 1.0;
            let r = (one_plus_z * (2.0 - one_plus_z)).sqrt();
            let phi = 2.0 * std::f64::consts::PI * rng.next_f64();
            let n = DVec3::new(r * phi.cos(), r * phi.sin(), z);
            ns.push(n.as_vec3());
            ns.push(DVec3::new(n.x, n.y, -n.z).as_vec3());
        }
        for _ in 0..SWEEP {
            let z = 2.0 * rng.next_f64() - 1.0;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = 2.0 * std::f64::consts::PI * rng.next_f64();
            ns.push(DVec3::new(r * phi.cos(), r * phi.sin(), z).as_vec3());
        }
        ns
    }

    #[test]
    fn duff_is_orthonormal_and_right_handed_everywhere() {
        for n in test_normals() {
            let f = Frame::new(OnbKind::Duff, n);
            assert!(
                f.orthonormality_error() < DUFF_MAX_ERROR,
                "n = {n:?}: {f:?}"
            );
            assert!(f.t.is_finite() && f.b.is_finite());
        }
    }

    #[test]
    fn naive_is_orthonormal_and_right_handed_everywhere() {
        for n in test_normals() {
            let f = Frame::new(OnbKind::Naive, n);
            assert!(
                f.orthonormality_error() < DUFF_MAX_ERROR,
                "n = {n:?}: {f:?}"
            );
        }
    }

    #[test]
    fn frisvad_error_grows_as_one_over_one_plus_z() {
        // n.z carries a rounding error of up to ε/2 (ε = 2^-24), which 1/(1 + n.z) amplifies into
        // a relative error ε/(2(1 + n.z)) of terms of size up to 2: the frame error is about
        // ε/(1 + n.z). Allow 4 ε/(1 + n.z) for the few roundings that follow, plus Duff's floor.
        let eps = f64::from(f32::EPSILON) / 2.0;
        for n in test_normals().into_iter().filter(|n| n.z >= -0.999_999_9) {
            let f = Frame::new(OnbKind::Frisvad, n);
            let bound = 4.0 * eps / (1.0 + f64::from(n.z)) + DUFF_MAX_ERROR;
            assert!(f.orthonormality_error() < bound, "n = {n:?}: {f:?}");
        }
    }

    #[test]
    fn frisvad_loses_precision_near_minus_z() {
        // Duff et al. 2017 (fig. 2): just above Frisvad's −0.9999999 threshold, 1/(1 + n.z) is
        // computed from a catastrophically cancelled sum and the frame is visibly not orthonormal.
        let worst = test_normals()
            .into_iter()
            .filter(|n| n.z < -0.9999 && n.z >= -0.9999999)
            .map(|n| Frame::new(OnbKind::Frisvad, n).orthonormality_error())
            .fold(0.0, f64::max);
        assert!(
            worst > 1e-3,
            "Frisvad's worst error near −z was only {worst}"
        );
    }

    #[test]
    fn local_world_round_trip() {
        let mut rng = Rng::new(5, 0, 0);
        for n in test_normals().into_iter().step_by(97) {
            for kind in OnbKind::ALL {
                let f = Frame::new(kind, n);
                if f.orthonormality_error() > DUFF_MAX_ERROR {
                    continue; // Frisvad near −z: measured above, not a round-trip question.
                }
                let v = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32());
                assert!((f.to_local(f.to_world(v)) - v).abs().max_element() < 1e-5);
                assert!((f.to_world(Vec3::Z) - n).abs().max_element() < 1e-6);
            }
        }
    }

    #[test]
    fn onb_kind_parses_and_prints() {
        for (kind, name) in OnbKind::ALL.into_iter().zip(OnbKind::NAMES) {
            assert_eq!(name.parse::<OnbKind>(), Ok(kind));
            assert_eq!(kind.to_string(), name);
        }
        assert_eq!(OnbKind::default(), OnbKind::Duff);
        let err = "gram-schmidt".parse::<OnbKind>().unwrap_err().to_string();
        for name in OnbKind::NAMES {
            assert!(err.contains(name), "{err}");
        }
    }
}
