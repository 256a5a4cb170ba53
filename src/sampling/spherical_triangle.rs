//! Solid angle of a spherical triangle and uniform sampling of directions inside it (Arvo 1995,
//! "Stratified Sampling of Spherical Triangles", SIGGRAPH).
//!
//! Solid angle (Van Oosterom & Strackee 1983), for unit vertices a, b, c:
//!
//!     tan(Ω/2) = |a · (b × c)| / (1 + a·b + b·c + c·a),   Ω = 2 atan2(|det|, denominator)
//!
//! Sampling (Arvo): pick the sub-triangle a b c′ of area Â = u.x Ω, where c′ lies on the arc a c at
//! arc length b̂ with
//!
//!     cos b̂ = q = ((v t − u′ s) cos α − v) / ((v s + u′ t) sin α),
//!     s = sin(Â − α), t = cos(Â − α), u′ = t − cos α, v = s + sin α cos c,
//!
//! (α the angle at a, c the arc length a b), then the point on the arc b c′ at cos = 1 − u.y (1 − c′·b).
//! Measure: solid angle; pdf = 1/Ω. Both steps are inverses of the area CDF, so stratified u gives
//! stratified directions.
//!
//! Arithmetic. Everything is f64. For small triangles Arvo's u′ and v are differences of O(1)
//! terms and 1 − q is what the next step needs, so this file uses exact rewrites instead:
//! u′ = 2 sin(Â/2) sin(α − Â/2), v = 2 sin(Â/2) cos(α − Â/2) − sin α (1 − cos c) with
//! 1 − cos c = |a − b|²/2, and 1 − q = (v (1 − cos Â) + u′ sin Â) / ((v s + u′ t) sin α) (the
//! numerator is denominator − numerator of q, simplified with angle-sum identities). Products
//! with small results (the determinant, sin α, cos α) are formed from the edge vectors b − a, c − a.
//! The one atan2 and the one sin_cos are [`super::trig`]'s polynomials, and the code has no
//! branch: [`SphericalTriangle`] holds W triangles in lanes, the light-sample lanes' form, and
//! one triangle at W = 1.

use super::trig;
use crate::simd::lanes::{DV3s, F32s, F64s, Mask, V3s};
use glam::{DVec3, Vec2, Vec3};

/// Triangles subtending less than this (sr) are degenerate for sampling: their sides are below
/// ~4.5e-5 rad, about 700 f32 ulps of a unit vector, so sampled directions could no longer resolve
/// the interior, and a light that small is a point for which area sampling is equally good.
pub const MIN_SOLID_ANGLE: f64 = 1e-9;

/// The solid angle of the spherical triangle with unit vertices a, b, c, in [0, 2π].
pub fn spherical_triangle_solid_angle(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
    solid_angle(a, b, c, triple(a, b, c).abs()) as f32
}

/// a · (b × c), computed as a · ((b − a) × (c − a)) so small triangles keep their digits.
#[inline(always)]
fn triple(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    triple_lanes(DV3s::<1>::splat(a), DV3s::splat(b), DV3s::splat(c)).0[0]
}

#[inline(always)]
fn triple_lanes<const W: usize>(a: DV3s<W>, b: DV3s<W>, c: DV3s<W>) -> F64s<W> {
    a.dot((b - a).cross(c - a))
}

/// Van Oosterom–Strackee, given |det|.
#[inline(always)]
fn solid_angle(a: DVec3, b: DVec3, c: DVec3, abs_det: f64) -> f64 {
    let (a, b, c) = (DV3s::<1>::splat(a), DV3s::splat(b), DV3s::splat(c));
    solid_angle_lanes(a, b, c, F64s([abs_det])).0[0]
}

#[inline(always)]
fn solid_angle_lanes<const W: usize>(
    a: DV3s<W>,
    b: DV3s<W>,
    c: DV3s<W>,
    abs_det: F64s<W>,
) -> F64s<W> {
    let one = F64s::splat(1.0);
    F64s::splat(2.0) * trig::atan2_lanes(abs_det, one + a.dot(b) + b.dot(c) + c.dot(a))
}

/// A direction uniformly distributed (in solid angle) inside the spherical triangle with unit
/// vertices a, b, c, and its pdf 1/Ω. None if the triangle is degenerate: Ω below
/// [`MIN_SOLID_ANGLE`], Ω within that of 2π (a great-circle "triangle"), or non-finite input.
pub fn sample_spherical_triangle(a: Vec3, b: Vec3, c: Vec3, u: Vec2) -> Option<(Vec3, f32)> {
    SphericalTriangle::new(a, b, c).sample(u)
}

/// W spherical triangles, each spanned by three directions, with what sampling needs computed
/// once: unit f64 vertices, |a · (b × c)| and Ω. A light sampler can test Ω and then sample
/// without recomputing it. Every lane runs the same operations, so lane l's bits are those of
/// the one triangle at W = 1.
#[derive(Clone, Copy, Debug)]
pub struct SphericalTriangle<const W: usize> {
    a: DV3s<W>,
    b: DV3s<W>,
    c: DV3s<W>,
    abs_det: F64s<W>,
    omega: F64s<W>,
}

impl SphericalTriangle<1> {
    /// The triangle of the directions `a`, `b`, `c` (any length; normalized here in f64).
    #[inline(always)]
    pub fn new(a: Vec3, b: Vec3, c: Vec3) -> Self {
        Self::lanes(V3s::splat(a), V3s::splat(b), V3s::splat(c))
    }

    /// Ω in steradians (NaN for non-finite input).
    #[inline(always)]
    pub fn solid_angle(&self) -> f64 {
        self.omega.0[0]
    }

    /// [`sample_spherical_triangle`] for this triangle.
    #[inline(always)]
    pub fn sample(&self, u: Vec2) -> Option<(Vec3, f32)> {
        let w = self.direction((F32s([u.x]), F32s([u.y])));
        let pdf = (1.0 / self.omega.0[0]) as f32;
        let valid = self.valid(w, F32s([pdf])).get(0);
        valid.then_some((w.lane(0), pdf))
    }
}

impl<const W: usize> SphericalTriangle<W> {
    /// The triangles of the directions `a`, `b`, `c` of each lane.
    #[inline(always)]
    pub fn lanes(a: V3s<W>, b: V3s<W>, c: V3s<W>) -> Self {
        let (a, b, c) = (
            DV3s::from_f32(a).normalize(),
            DV3s::from_f32(b).normalize(),
            DV3s::from_f32(c).normalize(),
        );
        let abs_det = triple_lanes(a, b, c).abs();
        let omega = solid_angle_lanes(a, b, c, abs_det);
        Self {
            a,
            b,
            c,
            abs_det,
            omega,
        }
    }

    /// Ω of each lane in steradians (NaN for non-finite input).
    #[inline(always)]
    pub fn solid_angles(&self) -> F64s<W> {
        self.omega
    }

    /// The lanes where [`Self::direction`]'s `w` and the density `pdf` = 1/Ω form a sample: Ω
    /// between [`MIN_SOLID_ANGLE`] and 2π less that (which also rejects NaN) and both finite.
    #[inline(always)]
    pub fn valid(&self, w: V3s<W>, pdf: F32s<W>) -> Mask<W> {
        let (lo, hi) = (
            MIN_SOLID_ANGLE,
            2.0 * std::f64::consts::PI - MIN_SOLID_ANGLE,
        );
        let range = self.omega.ge(F64s::splat(lo)) & self.omega.le(F64s::splat(hi));
        range & w.is_finite() & pdf.is_finite()
    }

    /// The unit direction `u` picks in each lane's triangle, without the checks of
    /// [`Self::valid`] (meaningless where they fail).
    #[inline(always)]
    pub fn direction(&self, u: (F32s<W>, F32s<W>)) -> V3s<W> {
        let Self {
            a,
            b,
            c,
            abs_det,
            omega,
        } = *self;
        let k = F64s::splat;
        let (ab, ac) = (b - a, c - a);
        // α, the angle at a: sin α and cos α from the tangent directions of the arcs a b and a c
        // (|a × (b − a)| |a × (c − a)| sin α = |det|, and the same product times cos α).
        let cos_num = a.cross(ab).dot(a.cross(ac));
        let r = (abs_det * abs_det + cos_num * cos_num).sqrt();
        let (sin_alpha, cos_alpha) = (abs_det / r, cos_num / r);
        let one_minus_cos_c = k(0.5) * ab.length_squared();

        // Step 1: the sub-triangle area Â = u.x Ω. Every angle below is Â/2, Â or α combined by
        // the angle-sum identities, so a single sin_cos serves (no atan2 for α).
        let area = F64s::from_f32(u.0) * omega;
        let (sin_half, cos_half) = trig::sin_cos_lanes(k(0.5) * area);
        let sin_area = k(2.0) * sin_half * cos_half;
        let one_minus_cos_area = k(2.0) * sin_half * sin_half;
        let cos_area = k(1.0) - one_minus_cos_area;
        // s = sin(Â − α), t = cos(Â − α); sin_d, cos_d of α − Â/2.
        let s = sin_area * cos_alpha - cos_area * sin_alpha;
        let t = cos_area * cos_alpha + sin_area * sin_alpha;
        let sin_d = sin_alpha * cos_half - cos_alpha * sin_half;
        let cos_d = cos_alpha * cos_half + sin_alpha * sin_half;
        let uu = k(2.0) * sin_half * sin_d;
        let v = k(2.0) * sin_half * cos_d - sin_alpha * one_minus_cos_c;
        let den = (v * s + uu * t) * sin_alpha;
        let ratio = ((v * one_minus_cos_area + uu * sin_area) / den).clamp(0.0, 2.0);
        // Â = 0: c′ = a.
        let one_minus_q = F64s::select(den.eq(k(0.0)), k(0.0), ratio);
        let q = k(1.0) - one_minus_q;
        let sin_b = (one_minus_q * (k(2.0) - one_minus_q)).max(k(0.0)).sqrt();
        // Unit vector ⊥ a in the plane of a and c, towards c.
        let c_perp = (ac - a.scale(ac.dot(a))).normalize();
        let c_hat = a.scale(q) + c_perp.scale(sin_b);

        // Step 2: the point on the arc b c′ at 1 − cos = u.y (1 − c′ · b).
        let d = c_hat - b;
        let one_minus_cb = k(0.5) * d.length_squared();
        let one_minus_z = F64s::from_f32(u.1) * one_minus_cb;
        let z = k(1.0) - one_minus_z;
        let sin_z = (one_minus_z * (k(2.0) - one_minus_z)).max(k(0.0)).sqrt();
        // c′ − (c′·b) b = (c′ − b) + (1 − c′·b) b, without cancellation.
        let towards = d + b.scale(one_minus_cb);
        let len = towards.length();
        let along = b.scale(z) + towards.divided_by(len).scale(sin_z);
        let w = DV3s::select(len.gt(k(0.0)), along, b);
        w.normalize().to_f32()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2::{chi2_test, SIGNIFICANCE};
    use crate::sampling::test_support::{
        assert_within_se, mean_and_se, subtriangle_bin, subtriangle_corners,
    };
    use crate::sampling::Rng;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    /// Angular slack for "inside": a few f32 ulps of a unit vector (2^-24 ≈ 6e-8 each).
    const INSIDE_TOLERANCE: f64 = 2.5e-7;

    fn uniform_sphere(rng: &mut Rng) -> DVec3 {
        let z = 1.0 - 2.0 * rng.next_f64();
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = 2.0 * PI * rng.next_f64();
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    }

    /// Signed angular distances of w from the three edge planes, oriented so inside is positive.
    fn edge_distances(a: Vec3, b: Vec3, c: Vec3, w: DVec3) -> [f64; 3] {
        let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
        let sign = triple(a, b, c).signum();
        [a.cross(b), b.cross(c), c.cross(a)].map(|n| sign * w.dot(n.normalize()))
    }

    fn inside(a: Vec3, b: Vec3, c: Vec3, w: DVec3) -> bool {
        edge_distances(a, b, c, w).iter().all(|&d| d >= 0.0)
    }

    fn unit(x: f64, y: f64, z: f64) -> Vec3 {
        DVec3::new(x, y, z).normalize().as_vec3()
    }

    /// A mix of triangles: the octant, large, thin, clockwise, tiny (just above the threshold).
    fn test_triangles() -> Vec<[Vec3; 3]> {
        let mut v = vec![
            [Vec3::X, Vec3::Y, Vec3::Z],
            [Vec3::Y, Vec3::X, Vec3::Z],
            [
                unit(1.0, 0.0, 0.1),
                unit(-0.5, 0.8, 0.1),
                unit(-0.5, -0.8, 0.1),
            ],
            [
                unit(1.0, 0.0, 0.0),
                unit(0.0, 1.0, 0.0),
                unit(0.7, 0.7, 0.01),
            ],
            [
                unit(0.0, 0.0, 1.0),
                unit(0.01, 0.0, 1.0),
                unit(0.0, 0.01, 1.0),
            ],
            [
                unit(0.3, 0.2, -1.0),
                unit(0.3001, 0.2, -1.0),
                unit(0.3, 0.2001, -1.0),
            ],
        ];
        let mut rng = Rng::new(71, 0, 0);
        for _ in 0..50 {
            v.push([0; 3].map(|_| uniform_sphere(&mut rng).as_vec3()));
        }
        v
    }

    #[test]
    fn solid_angle_closed_forms() {
        assert!(
            (spherical_triangle_solid_angle(Vec3::X, Vec3::Y, Vec3::Z) - (PI / 2.0) as f32).abs()
                < 1e-6
        );
        // Pole and two equator points φ apart: the triangle is half a lune, of area φ.
        for phi in [0.3f64, 1.0, 2.5] {
            let b = DVec3::new(phi.cos(), phi.sin(), 0.0).as_vec3();
            let omega = spherical_triangle_solid_angle(Vec3::Z, Vec3::X, b);
            assert!((f64::from(omega) - phi).abs() < 1e-6, "φ = {phi}: {omega}");
        }
        // Degenerate: coincident and collinear vertices.
        assert_eq!(
            spherical_triangle_solid_angle(Vec3::X, Vec3::X, Vec3::Z),
            0.0
        );
        assert_eq!(
            spherical_triangle_solid_angle(Vec3::X, unit(1.0, 1.0, 0.0), Vec3::Y),
            0.0
        );
    }

    #[test]
    fn solid_angle_matches_monte_carlo_on_the_sphere() {
        // Fraction of uniform sphere directions inside, times 4π: a Bernoulli mean whose standard
        // error is estimated from the samples.
        const N: usize = 400_000;
        let mut rng = Rng::new(72, 0, 0);
        let dirs: Vec<DVec3> = (0..N).map(|_| uniform_sphere(&mut rng)).collect();
        for [a, b, c] in test_triangles().into_iter().take(12) {
            let est = mean_and_se(
                dirs.iter()
                    .map(|&w| if inside(a, b, c, w) { 4.0 * PI } else { 0.0 }),
            );
            let omega = f64::from(spherical_triangle_solid_angle(a, b, c));
            assert_within_se("Ω", est, omega, 1e-6);
        }
    }

    #[test]
    fn solid_angle_matches_quadrature_of_the_flat_triangle() {
        // Ω = ∫_T (x · n̂) / |x|³ dA over the flat triangle a b c (its radial projection is the
        // spherical triangle). Centroid rule on k² sub-triangles is O(h²): the error of the finer
        // rule is about a third of the difference between the two; the test allows the whole
        // difference.
        let quad = |a: DVec3, b: DVec3, c: DVec3, k: usize| {
            let n = (b - a).cross(c - a);
            let sub_area = 0.5 * n.length() / (k * k) as f64;
            let nh = n.normalize();
            let mut sum = 0.0;
            for i in 0..k {
                for j in 0..k - i {
                    for upright in [true, false] {
                        if !upright && i + j + 1 >= k {
                            continue;
                        }
                        let cs = subtriangle_corners(i, j, upright, k);
                        let (bb, gg) = cs
                            .iter()
                            .fold((0.0, 0.0), |s, p| (s.0 + p.0 / 3.0, s.1 + p.1 / 3.0));
                        let x = a + bb * (b - a) + gg * (c - a);
                        sum += x.dot(nh).abs() / x.length().powi(3) * sub_area;
                    }
                }
            }
            sum
        };
        for [a, b, c] in test_triangles().into_iter().take(10) {
            let (ad, bd, cd) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
            let (coarse, fine) = (quad(ad, bd, cd, 64), quad(ad, bd, cd, 128));
            let omega = f64::from(spherical_triangle_solid_angle(a, b, c));
            let tol = (fine - coarse).abs() + 1e-6 * omega.max(1e-3);
            assert!(
                (omega - fine).abs() <= tol,
                "Ω {omega}, quadrature {fine} (coarse {coarse})"
            );
        }
    }

    #[test]
    fn samples_land_inside_with_pdf_one_over_omega() {
        let mut rng = Rng::new(73, 0, 0);
        for [a, b, c] in test_triangles() {
            let omega = spherical_triangle_solid_angle(a, b, c);
            for _ in 0..2_000 {
                let (w, pdf) =
                    sample_spherical_triangle(a, b, c, rng.next_2d()).expect("non-degenerate");
                assert!((w.length() - 1.0).abs() < 1e-6);
                let d = edge_distances(a, b, c, w.as_dvec3());
                assert!(
                    d.iter().all(|&x| x >= -INSIDE_TOLERANCE),
                    "{a} {b} {c}: {w} at {d:?}"
                );
                assert!((pdf * omega - 1.0).abs() < 1e-5);
            }
            // The corners of u-space reach the vertices: u.x = 0 gives the arc b a, u = (1, 1) c.
            let (w, _) = sample_spherical_triangle(a, b, c, Vec2::new(0.0, 0.0)).unwrap();
            assert!((w - b).length() < 1e-5);
            let (w, _) = sample_spherical_triangle(a, b, c, Vec2::new(0.0, 0.999_999_9)).unwrap();
            assert!((w - a).length() < 1e-4 * (a - b).length().max(1e-2));
        }
    }

    #[test]
    fn degenerate_triangles_give_none() {
        let u = Vec2::new(0.3, 0.7);
        assert!(sample_spherical_triangle(Vec3::X, Vec3::X, Vec3::Z, u).is_none());
        assert!(sample_spherical_triangle(Vec3::X, unit(1.0, 1.0, 0.0), Vec3::Y, u).is_none());
        assert!(sample_spherical_triangle(Vec3::X, -Vec3::X, Vec3::Y, u).is_none());
        let tiny = [
            unit(0.0, 0.0, 1.0),
            unit(1e-5, 0.0, 1.0),
            unit(0.0, 1e-5, 1.0),
        ];
        assert!(sample_spherical_triangle(tiny[0], tiny[1], tiny[2], u).is_none());
        assert!(sample_spherical_triangle(Vec3::NAN, Vec3::Y, Vec3::Z, u).is_none());
    }

    #[test]
    fn chi_square_over_subtriangles() {
        const K: usize = 8;
        const N: usize = 100_000;
        let mut rng = Rng::new(74, 0, 0);
        for [a, b, c] in test_triangles().into_iter().take(8) {
            // In f64 throughout, with the vertices normalized as the sampler normalizes them:
            // rounding to f32 would move a tiny bin's edges.
            let [ad, bd, cd] = [a, b, c].map(|v| v.as_dvec3().normalize());
            let n = (bd - ad).cross(cd - ad);
            let omega = solid_angle(ad, bd, cd, triple(ad, bd, cd).abs());
            // Bins: the radial projections of the k² flat sub-triangles, exact spherical triangles.
            let mut expected = vec![0.0; 2 * K * K];
            let mut total = 0.0;
            for i in 0..K {
                for j in 0..K - i {
                    for upright in [true, false] {
                        if !upright && i + j + 1 >= K {
                            continue;
                        }
                        let [p, q, r] = subtriangle_corners(i, j, upright, K)
                            .map(|(bb, gg)| (ad + bb * (bd - ad) + gg * (cd - ad)).normalize());
                        let o = solid_angle(p, q, r, triple(p, q, r).abs());
                        total += o;
                        let slot = if upright {
                            i * K + j
                        } else {
                            K * K + i * K + j
                        };
                        expected[slot] = N as f64 * o / omega;
                    }
                }
            }
            // Solid angle is additive: the bins tile the triangle.
            assert!(
                (total - omega).abs() < 1e-9 * omega,
                "Σ bins {total} vs Ω {omega}"
            );
            let mut counts = vec![0u64; 2 * K * K];
            for _ in 0..N {
                let (w, _) = sample_spherical_triangle(a, b, c, rng.next_2d()).unwrap();
                let w = w.as_dvec3();
                let x = w * (ad.dot(n) / w.dot(n)); // hit point on the flat triangle's plane
                let nn = n.length_squared();
                let beta = (x - ad).cross(cd - ad).dot(n) / nn;
                let gamma = (bd - ad).cross(x - ad).dot(n) / nn;
                counts[subtriangle_bin(beta, gamma, K)] += 1;
            }
            let r = chi2_test(&counts, &expected);
            assert!(r.p_value > SIGNIFICANCE, "{a} {b} {c}: {r:?}");
        }
    }

    proptest! {
        #[test]
        fn samples_are_unit_inside_and_finite(
            x in 0.0f32..1.0, y in 0.0f32..1.0,
            (za, pa, zb, pb, zc, pc) in (-1.0f64..1.0, 0.0f64..std::f64::consts::TAU, -1.0f64..1.0, 0.0f64..std::f64::consts::TAU, -1.0f64..1.0, 0.0f64..std::f64::consts::TAU),
        ) {
            let v = |z: f64, p: f64| {
                let r = (1.0 - z * z).sqrt();
                DVec3::new(r * p.cos(), r * p.sin(), z).as_vec3()
            };
            let (a, b, c) = (v(za, pa), v(zb, pb), v(zc, pc));
            if let Some((w, pdf)) = sample_spherical_triangle(a, b, c, Vec2::new(x, y)) {
                prop_assert!((w.length() - 1.0).abs() < 1e-6);
                prop_assert!(pdf.is_finite() && pdf > 0.0);
                let d = edge_distances(a, b, c, w.as_dvec3());
                prop_assert!(d.iter().all(|&e| e >= -INSIDE_TOLERANCE), "{:?}", d);
            }
        }
    }
}
