//! Lane types for code written once over W lanes: [`F32s`], [`F64s`], [`U32s`], their
//! comparisons' [`Mask`] and the vectors [`V3s`] and [`DV3s`] (x, y, z lanes apart, structure of
//! arrays). Every operation is an `#[inline(always)]` loop over `[f32; W]` (or `[f64; W]`,
//! `[u32; W]`, `[i32; W]` for masks) with no branch, so that inside a function compiled for an
//! instruction set by [`super::Isa::run`] LLVM turns each loop into vector instructions (one
//! AVX-512 register of f32 for W = 16, one AVX2 register for W = 8, two of f64), and W = 1 is
//! plain scalar code. Each lane computes the IEEE operation the scalar code would, so results do
//! not depend on W or on the instruction set (`mul_add` is the one exception: fused where the
//! target has FMA, as `f32::mul_add` is everywhere).

// Loops over lane indices are the form these kernels are written in (one index into several
// arrays of lanes), the form LLVM vectorizes.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// W lanes of `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct F32s<const W: usize>(pub [f32; W]);

/// W lanes of `f64`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct F64s<const W: usize>(pub [f64; W]);

/// W lanes of `u32`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct U32s<const W: usize>(pub [u32; W]);

/// W lanes of a condition, each -1 (every bit set) where it holds and 0 where it does not: what
/// a comparison gives and what [`F32s::select`] takes, in the form vector compares produce and
/// blends read (a lane of `bool` would be packed to bytes after each compare and widened again
/// before each blend), and the form of Embree's `valid` arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask<const W: usize>(pub [i32; W]);

/// The mask lane of `b`.
#[inline(always)]
const fn lane_of(b: bool) -> i32 {
    -(b as i32)
}

/// W three-vectors, by component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3s<const W: usize> {
    pub x: F32s<W>,
    pub y: F32s<W>,
    pub z: F32s<W>,
}

/// W three-vectors of `f64`, by component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DV3s<const W: usize> {
    pub x: F64s<W>,
    pub y: F64s<W>,
    pub z: F64s<W>,
}

/// `[$a[l] op $b[l]; W]` as a loop the vectorizer sees.
macro_rules! zip_lanes {
    ($w:expr, $a:expr, $b:expr, |$x:ident, $y:ident| $e:expr) => {{
        let (a, b) = (&$a, &$b);
        let mut out = [Default::default(); $w];
        for l in 0..$w {
            let ($x, $y) = (a[l], b[l]);
            out[l] = $e;
        }
        out
    }};
}

/// `[f($a[l]); W]`.
macro_rules! map_lanes {
    ($w:expr, $a:expr, |$x:ident| $e:expr) => {{
        let a = &$a;
        let mut out = [Default::default(); $w];
        for l in 0..$w {
            let $x = a[l];
            out[l] = $e;
        }
        out
    }};
}

macro_rules! binary_ops {
    ($ty:ident, $($trait:ident $f:ident $op:tt),*) => {$(
        impl<const W: usize> $trait for $ty<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Self(zip_lanes!(W, self.0, o.0, |a, b| a $op b))
            }
        }
    )*};
}
binary_ops!(F32s, Add add +, Sub sub -, Mul mul *, Div div /);
binary_ops!(F64s, Add add +, Sub sub -, Mul mul *, Div div /);
binary_ops!(U32s, BitAnd bitand &, BitOr bitor |);
binary_ops!(Mask, BitAnd bitand &, BitOr bitor |);

impl<const W: usize> Not for Mask<W> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        // -1 and 0 swap: every bit flips.
        Self(map_lanes!(W, self.0, |a| !a))
    }
}

/// The arithmetic, selects and comparisons of a lane type of floats `$ty` over `$f`.
macro_rules! float_lanes {
    ($ty:ident, $f:ty) => {
        impl<const W: usize> Neg for $ty<W> {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                Self(map_lanes!(W, self.0, |a| -a))
            }
        }

        impl<const W: usize> $ty<W> {
            #[inline(always)]
            pub fn splat(v: $f) -> Self {
                Self([v; W])
            }

            /// `mask[l] ? a[l] : b[l]`.
            #[inline(always)]
            pub fn select(mask: Mask<W>, a: Self, b: Self) -> Self {
                let mut out = [0.0; W];
                for l in 0..W {
                    out[l] = if mask.0[l] < 0 { a.0[l] } else { b.0[l] };
                }
                Self(out)
            }

            #[inline(always)]
            pub fn min(self, o: Self) -> Self {
                Self(zip_lanes!(W, self.0, o.0, |a, b| a.min(b)))
            }

            #[inline(always)]
            pub fn max(self, o: Self) -> Self {
                Self(zip_lanes!(W, self.0, o.0, |a, b| a.max(b)))
            }

            #[inline(always)]
            pub fn sqrt(self) -> Self {
                Self(map_lanes!(W, self.0, |a| a.sqrt()))
            }

            #[inline(always)]
            pub fn abs(self) -> Self {
                Self(map_lanes!(W, self.0, |a| a.abs()))
            }

            /// `self · a + b`, fused (one rounding).
            #[inline(always)]
            pub fn mul_add(self, a: Self, b: Self) -> Self {
                let mut out = [0.0; W];
                for l in 0..W {
                    out[l] = self.0[l].mul_add(a.0[l], b.0[l]);
                }
                Self(out)
            }

            #[inline(always)]
            pub fn lt(self, o: Self) -> Mask<W> {
                Mask(zip_lanes!(W, self.0, o.0, |a, b| lane_of(a < b)))
            }

            #[inline(always)]
            pub fn le(self, o: Self) -> Mask<W> {
                Mask(zip_lanes!(W, self.0, o.0, |a, b| lane_of(a <= b)))
            }

            #[inline(always)]
            pub fn gt(self, o: Self) -> Mask<W> {
                Mask(zip_lanes!(W, self.0, o.0, |a, b| lane_of(a > b)))
            }

            #[inline(always)]
            pub fn ge(self, o: Self) -> Mask<W> {
                Mask(zip_lanes!(W, self.0, o.0, |a, b| lane_of(a >= b)))
            }

            #[inline(always)]
            pub fn eq(self, o: Self) -> Mask<W> {
                Mask(zip_lanes!(W, self.0, o.0, |a, b| lane_of(a == b)))
            }

            /// The lanes that hold neither an infinity nor a NaN.
            #[inline(always)]
            pub fn is_finite(self) -> Mask<W> {
                Mask(map_lanes!(W, self.0, |a| lane_of(a.is_finite())))
            }

            /// `self` held in `[lo, hi]` (the float's `clamp`: a NaN stays NaN).
            #[inline(always)]
            pub fn clamp(self, lo: $f, hi: $f) -> Self {
                Self(map_lanes!(W, self.0, |a| a.clamp(lo, hi)))
            }
        }

        /// Zero in every lane.
        impl<const W: usize> Default for $ty<W> {
            fn default() -> Self {
                Self([0.0; W])
            }
        }
    };
}
float_lanes!(F32s, f32);
float_lanes!(F64s, f64);

impl<const W: usize> F64s<W> {
    /// Each lane rounded to the nearest integer, halves away from zero (`f64::round`).
    #[inline(always)]
    pub fn round(self) -> Self {
        Self(map_lanes!(W, self.0, |a| a.round()))
    }

    /// Each lane rounded down (`f64::floor`).
    #[inline(always)]
    pub fn floor(self) -> Self {
        Self(map_lanes!(W, self.0, |a| a.floor()))
    }

    /// `f32` lanes widened (exact).
    #[inline(always)]
    pub fn from_f32(v: F32s<W>) -> Self {
        Self(map_lanes!(W, v.0, |a| f64::from(a)))
    }

    /// Each lane rounded to the nearest `f32` (`as f32`).
    #[inline(always)]
    pub fn to_f32(self) -> F32s<W> {
        F32s(map_lanes!(W, self.0, |a| a as f32))
    }
}

impl<const W: usize> U32s<W> {
    #[inline(always)]
    pub fn splat(v: u32) -> Self {
        Self([v; W])
    }

    /// Lane-wise wrapping addition.
    #[inline(always)]
    pub fn wrapping_add(self, o: Self) -> Self {
        Self(zip_lanes!(W, self.0, o.0, |a, b| a.wrapping_add(b)))
    }

    /// `mask[l] ? a[l] : b[l]`.
    #[inline(always)]
    pub fn select(mask: Mask<W>, a: Self, b: Self) -> Self {
        let mut out = [0; W];
        for l in 0..W {
            out[l] = if mask.0[l] < 0 { a.0[l] } else { b.0[l] };
        }
        Self(out)
    }

    #[inline(always)]
    pub fn eq(self, o: Self) -> Mask<W> {
        Mask(zip_lanes!(W, self.0, o.0, |a, b| lane_of(a == b)))
    }
}

impl<const W: usize> Mask<W> {
    #[inline(always)]
    pub fn splat(v: bool) -> Self {
        Self([lane_of(v); W])
    }

    /// The mask set where `b` is.
    #[inline(always)]
    pub fn from_bools(b: [bool; W]) -> Self {
        Self(b.map(lane_of))
    }

    /// Lane `l` as a `bool`.
    #[inline(always)]
    pub fn get(self, l: usize) -> bool {
        self.0[l] != 0
    }

    /// Sets lane `l` to `v`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, v: bool) {
        self.0[l] = lane_of(v);
    }

    /// Every lane as a `bool`.
    #[inline(always)]
    pub fn bools(self) -> [bool; W] {
        self.0.map(|m| m != 0)
    }

    /// The first `n` lanes set, the others clear.
    #[inline(always)]
    pub fn first(n: usize) -> Self {
        Self(std::array::from_fn(|l| lane_of(l < n)))
    }

    /// Whether some lane is set.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }

    /// Whether every lane is set.
    #[inline(always)]
    pub fn all(self) -> bool {
        self.0.iter().fold(-1, |a, &b| a & b) != 0
    }

    /// How many lanes are set.
    #[inline(always)]
    pub fn count(self) -> u64 {
        // Each set lane is -1: the negated sum counts them.
        let sum = self.0.iter().fold(0i32, |a, &b| a.wrapping_add(b));
        u64::from(sum.unsigned_abs())
    }
}

/// The vector operations of `$v`, three lanes of `$ty` (glam's `$g` per lane).
macro_rules! vec3_lanes {
    ($v:ident, $ty:ident, $g:ty) => {
        impl<const W: usize> $v<W> {
            #[inline(always)]
            pub fn new(x: $ty<W>, y: $ty<W>, z: $ty<W>) -> Self {
                Self { x, y, z }
            }

            /// Every lane `v`.
            #[inline(always)]
            pub fn splat(v: $g) -> Self {
                Self::new($ty::splat(v.x), $ty::splat(v.y), $ty::splat(v.z))
            }

            /// Lane `l` as a vector.
            #[inline(always)]
            pub fn lane(&self, l: usize) -> $g {
                <$g>::new(self.x.0[l], self.y.0[l], self.z.0[l])
            }

            /// Stores `v` in lane `l`.
            #[inline(always)]
            pub fn set_lane(&mut self, l: usize, v: $g) {
                (self.x.0[l], self.y.0[l], self.z.0[l]) = (v.x, v.y, v.z);
            }

            /// The dot product, summed x, y, z in order (glam's order).
            #[inline(always)]
            pub fn dot(self, o: Self) -> $ty<W> {
                self.x * o.x + self.y * o.y + self.z * o.z
            }

            /// Each component divided by the lane's `s` (a division, as glam's `Vec3 / f32`).
            #[inline(always)]
            pub fn divided_by(self, s: $ty<W>) -> Self {
                Self::new(self.x / s, self.y / s, self.z / s)
            }

            /// Each component times the lane's scale.
            #[inline(always)]
            pub fn scale(self, s: $ty<W>) -> Self {
                Self::new(self.x * s, self.y * s, self.z * s)
            }

            /// `mask[l] ? a[l] : b[l]`.
            #[inline(always)]
            pub fn select(mask: Mask<W>, a: Self, b: Self) -> Self {
                Self::new(
                    $ty::select(mask, a.x, b.x),
                    $ty::select(mask, a.y, b.y),
                    $ty::select(mask, a.z, b.z),
                )
            }
        }

        impl<const W: usize> Default for $v<W> {
            fn default() -> Self {
                Self::splat(<$g>::ZERO)
            }
        }

        impl<const W: usize> Add for $v<W> {
            type Output = Self;
            #[inline(always)]
            fn add(self, o: Self) -> Self {
                Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
            }
        }

        impl<const W: usize> Sub for $v<W> {
            type Output = Self;
            #[inline(always)]
            fn sub(self, o: Self) -> Self {
                Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
            }
        }

        /// Component-wise product.
        impl<const W: usize> Mul for $v<W> {
            type Output = Self;
            #[inline(always)]
            fn mul(self, o: Self) -> Self {
                Self::new(self.x * o.x, self.y * o.y, self.z * o.z)
            }
        }
    };
}
vec3_lanes!(V3s, F32s, glam::Vec3);
vec3_lanes!(DV3s, F64s, glam::DVec3);

impl<const W: usize> V3s<W> {
    /// The lanes whose three components are all zero.
    #[inline(always)]
    pub fn is_zero(self) -> Mask<W> {
        let zero = F32s::splat(0.0);
        self.x.eq(zero) & self.y.eq(zero) & self.z.eq(zero)
    }

    /// The largest component of each lane (glam's `max_element`: `x.max(y).max(z)`).
    #[inline(always)]
    pub fn max_element(self) -> F32s<W> {
        self.x.max(self.y).max(self.z)
    }

    /// The lanes whose three components are finite (glam's `is_finite`).
    #[inline(always)]
    pub fn is_finite(self) -> Mask<W> {
        self.x.is_finite() & self.y.is_finite() & self.z.is_finite()
    }
}

/// No lane set.
impl<const W: usize> Default for Mask<W> {
    fn default() -> Self {
        Self([0; W])
    }
}

impl<const W: usize> DV3s<W> {
    /// `f32` lanes widened (glam's `as_dvec3`).
    #[inline(always)]
    pub fn from_f32(v: V3s<W>) -> Self {
        Self::new(
            F64s::from_f32(v.x),
            F64s::from_f32(v.y),
            F64s::from_f32(v.z),
        )
    }

    /// Each component rounded to `f32` (glam's `as_vec3`).
    #[inline(always)]
    pub fn to_f32(self) -> V3s<W> {
        V3s::new(self.x.to_f32(), self.y.to_f32(), self.z.to_f32())
    }

    /// The cross product (glam's `cross`, term for term).
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        Self::new(
            self.y * o.z - o.y * self.z,
            self.z * o.x - o.z * self.x,
            self.x * o.y - o.x * self.y,
        )
    }

    #[inline(always)]
    pub fn length_squared(self) -> F64s<W> {
        self.dot(self)
    }

    #[inline(always)]
    pub fn length(self) -> F64s<W> {
        self.dot(self).sqrt()
    }

    /// The unit vector, `self · (1 / |self|)` as glam's `normalize` (NaN for a zero vector).
    #[inline(always)]
    pub fn normalize(self) -> Self {
        self.scale(F64s::splat(1.0) / self.length())
    }
}

/// A small kernel for checking the generated code: `out[l] = sqrt(max(a · b + c, 0))` over
/// chunks of W lanes, compiled for the instruction set [`super::Isa::run`] picks. With W = 16
/// under AVX-512 its loop is `zmm` code (see `docs/performance.md`).
pub struct Demo<'a, const W: usize> {
    pub a: &'a [f32],
    pub b: &'a [f32],
    pub c: &'a [f32],
    pub out: &'a mut [f32],
}

impl<const W: usize> pulp::WithSimd for Demo<'_, W> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let chunks = self
            .a
            .chunks_exact(W)
            .zip(self.b.chunks_exact(W))
            .zip(self.c.chunks_exact(W))
            .zip(self.out.chunks_exact_mut(W));
        // A copy, not `std::array::from_fn`: that one stayed a call out of the kernel.
        let load = |s: &[f32]| {
            let mut v = F32s::<W>::splat(0.0);
            v.0.copy_from_slice(s);
            v
        };
        for (((a, b), c), out) in chunks {
            let v = load(a)
                .mul_add(load(b), load(c))
                .max(F32s::splat(0.0))
                .sqrt();
            out.copy_from_slice(&v.0);
        }
    }
}

/// Runs [`Demo`] with 16 lanes under `isa` (`a`, `b`, `c` and `out` of one length, a multiple
/// of 16).
#[inline(never)]
pub fn demo16(isa: super::Isa, a: &[f32], b: &[f32], c: &[f32], out: &mut [f32]) {
    isa.run(Demo::<16> { a, b, c, out });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_compute_what_scalars_compute() {
        let a = F32s::<8>([1.0, -2.0, 3.5, 0.0, f32::NAN, 4.0, -0.5, 9.0]);
        let b = F32s::<8>::splat(2.0);
        let s = a * b + a - b / a;
        for l in 0..8 {
            let (x, y) = (a.0[l], b.0[l]);
            let want = x * y + x - y / x;
            assert!(s.0[l] == want || (s.0[l].is_nan() && want.is_nan()));
        }
        let m = a.gt(F32s::splat(0.5));
        assert_eq!(
            m.bools(),
            [true, false, true, false, false, true, false, true]
        );
        assert_eq!(m.count(), 4);
        assert_eq!((!m).count(), 4);
        assert_eq!(
            Mask::<8>::first(3).bools(),
            [true, true, true, false, false, false, false, false]
        );
        assert!(!Mask::<8>::splat(false).any() && Mask::<8>::splat(true).all());
        assert!(m.any() && !m.all() && (m | !m).all());
        let sel = F32s::select(m, a, b);
        assert_eq!(sel.0[1], 2.0);
        assert_eq!(sel.0[2], 3.5);
        assert_eq!(a.max(b).0[0], 2.0);
        assert_eq!(a.min(b).0[0], 1.0);
        assert_eq!(F32s::<1>([9.0]).sqrt().0, [3.0]);
        assert_eq!(a.mul_add(b, b).0[2], 9.0);
        let v = V3s::<8>::splat(glam::Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(v.dot(v).0[4], 14.0);
        assert_eq!((v - v + v * v).lane(3), glam::Vec3::new(1.0, 4.0, 9.0));
        assert_eq!(v.max_element().0[0], 3.0);
        let u = U32s::<4>([1, 2, 3, u32::MAX]).wrapping_add(U32s::splat(1));
        assert_eq!(u.0, [2, 3, 4, 0]);
    }

    #[test]
    fn demo_kernel_is_the_scalar_formula_on_every_isa() {
        let n = 64;
        let a: Vec<f32> = (0..n).map(|i| i as f32 * 0.37 - 3.0).collect();
        let b: Vec<f32> = (0..n).map(|i| (i as f32).sin()).collect();
        let c: Vec<f32> = (0..n).map(|i| (i as f32).cos()).collect();
        for isa in [Some(super::super::Isa::Scalar), super::super::Isa::avx2()]
            .into_iter()
            .chain([super::super::Isa::avx512()])
            .flatten()
        {
            let mut out = vec![0.0; n];
            demo16(isa, &a, &b, &c, &mut out);
            for i in 0..n {
                assert_eq!(out[i], a[i].mul_add(b[i], c[i]).max(0.0).sqrt(), "{isa}");
            }
        }
    }
}
