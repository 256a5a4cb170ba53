//! Frame errors over stress sets of unit normals. Every error is computed in f64 from the f32
//! frame, so it measures the construction, not the check:
//!
//! - orthogonality: max(|t·b|, |t·n|, |b·n|);
//! - normality: max(|t·t − 1|, |b·b − 1|);
//! - handedness: |t × b − n|∞.
//!
//! The normal sets ([`NormalSet`]) are drawn in f64 and rounded once to f32, as a renderer's
//! normals are: uniform on the sphere, dense near n = −z (and +z) with 1 + |z| log-uniform down
//! to [`MIN_ONE_PLUS_Z`], and the special normals (axes with every sign of zero, diagonals,
//! tiny and subnormal tangential components next to ±z).

use glam::{DVec3, Vec3};

use crate::sampling::{Frame, OnbKind, Rng};

/// The smallest 1 + z of the dense sweeps near ±z (1e−9; f32 rounds z to −1 below
/// about 3e−8, so the last decades test n = (tiny, tiny, −1)).
pub const MIN_ONE_PLUS_Z: f64 = 1e-9;

/// A family of unit normals.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalSet {
    /// Axes with every combination of ±0, the 45° diagonals, tiny and subnormal tangential
    /// components next to ±z.
    Special,
    /// Uniform on the sphere.
    Uniform,
    /// 1 + z log-uniform in [1e−9, 1]: dense near n = −z.
    NearMinusZ,
    /// 1 − z log-uniform in [1e−9, 1]: dense near n = +z.
    NearPlusZ,
}

impl NormalSet {
    pub const ALL: [NormalSet; 4] = [
        NormalSet::Special,
        NormalSet::Uniform,
        NormalSet::NearMinusZ,
        NormalSet::NearPlusZ,
    ];

    pub fn name(self) -> &'static str {
        match self {
            NormalSet::Special => "special (axes, ±0, tiny x/y)",
            NormalSet::Uniform => "uniform on the sphere",
            NormalSet::NearMinusZ => "near −z (1+z ≥ 1e−9)",
            NormalSet::NearPlusZ => "near +z (1−z ≥ 1e−9)",
        }
    }

    /// `count` normals of this set (the special set has a fixed size and ignores `count`).
    pub fn normals(self, count: usize, seed: u64) -> Vec<Vec3> {
        let mut rng = Rng::new(seed, self as u64, 0);
        match self {
            NormalSet::Special => special_normals(),
            NormalSet::Uniform => (0..count)
                .map(|_| {
                    let z = 2.0 * rng.next_f64() - 1.0;
                    polar(z, rng.next_f64())
                })
                .collect(),
            NormalSet::NearMinusZ | NormalSet::NearPlusZ => (0..count)
                .map(|i| {
                    // Stratified in log10(1 ± z), jittered, so the sweep is dense at every decade.
                    let u = (i as f64 + rng.next_f64()) / count as f64;
                    let d = 10f64.powf(MIN_ONE_PLUS_Z.log10() * u);
                    let z = if self == NormalSet::NearMinusZ {
                        d - 1.0
                    } else {
                        1.0 - d
                    };
                    polar(z, rng.next_f64())
                })
                .collect(),
        }
    }
}

/// The unit normal with height `z` and azimuth 2π `u`, in f64, rounded once to f32.
fn polar(z: f64, u: f64) -> Vec3 {
    let r = ((1.0 - z) * (1.0 + z)).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * u;
    DVec3::new(r * phi.cos(), r * phi.sin(), z).as_vec3()
}

fn special_normals() -> Vec<Vec3> {
    let mut ns = Vec::new();
    for a in [0.0f32, -0.0] {
        for b in [0.0f32, -0.0] {
            for one in [1.0f32, -1.0] {
                ns.extend([
                    Vec3::new(a, b, one),
                    Vec3::new(one, a, b),
                    Vec3::new(b, one, a),
                ]);
            }
        }
    }
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let t = 1.0 / 3f32.sqrt();
    for sx in [1.0f32, -1.0] {
        for sy in [1.0f32, -1.0] {
            ns.extend([
                Vec3::new(sx * s, sy * s, 0.0),
                Vec3::new(sx * s, 0.0, sy * s),
                Vec3::new(0.0, sx * s, sy * s),
            ]);
            for sz in [1.0f32, -1.0] {
                ns.push(Vec3::new(sx * t, sy * t, sz * t));
            }
        }
    }
    // Tiny and subnormal tangential parts next to ±z (|n| rounds to 1 in f32).
    for e in [1e-3f32, 1e-4, 3e-5, 1e-6, 1e-10, 1e-20, 1e-38, 1e-40, 1e-45] {
        for z in [1.0f32, -1.0] {
            let c = ((1.0 - f64::from(e) * f64::from(e)).sqrt() * f64::from(z)) as f32;
            ns.extend([
                Vec3::new(e, 0.0, c),
                Vec3::new(0.0, -e, c),
                Vec3::new(-e, e, c),
            ]);
        }
    }
    // Just above and below Frisvad's −0.9999999 threshold.
    for z in [-0.999_999_9f32, -0.999_999_94, -0.999_999_8, -0.999_999_7] {
        let r = (1.0 - f64::from(z) * f64::from(z)).max(0.0).sqrt();
        for phi in [0.0f64, 0.7, 1.9, 4.0] {
            ns.push(Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z));
        }
    }
    ns
}

/// The three errors of one frame (see the module doc), in f64.
pub fn frame_errors(f: &Frame) -> (f64, f64, f64) {
    let (t, b, n) = (f.t.as_dvec3(), f.b.as_dvec3(), f.n.as_dvec3());
    let orth = t.dot(b).abs().max(t.dot(n).abs()).max(b.dot(n).abs());
    let norm = (t.dot(t) - 1.0).abs().max((b.dot(b) - 1.0).abs());
    let hand = (t.cross(b) - n).abs().max_element();
    let nan = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
    (nan(orth), nan(norm), nan(hand))
}

/// The worst errors of a frame construction over a set of normals.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameReport {
    pub count: usize,
    pub orthogonality: f64,
    pub normality: f64,
    pub handedness: f64,
    /// The normal with the worst of the three errors.
    pub worst_n: Vec3,
    /// Frames with a non-finite component.
    pub non_finite: usize,
}

impl FrameReport {
    /// The largest of the three errors.
    pub fn max_error(&self) -> f64 {
        self.orthogonality.max(self.normality).max(self.handedness)
    }
}

/// Measures `kind` over `normals`.
pub fn measure(kind: OnbKind, normals: &[Vec3]) -> FrameReport {
    let mut r = FrameReport {
        count: normals.len(),
        ..FrameReport::default()
    };
    let mut worst = -1.0;
    for &n in normals {
        let f = Frame::new(kind, n);
        if !(f.t.is_finite() && f.b.is_finite()) {
            r.non_finite += 1;
        }
        let (o, m, h) = frame_errors(&f);
        r.orthogonality = r.orthogonality.max(o);
        r.normality = r.normality.max(m);
        r.handedness = r.handedness.max(h);
        let e = o.max(m).max(h);
        if e > worst {
            worst = e;
            r.worst_n = n;
        }
    }
    r
}
