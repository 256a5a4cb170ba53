//! The instruction set the lane kernels run with, chosen at run time: the release binary is built
//! for any x86-64 and runs its kernels compiled for AVX-512 or AVX2 where the CPU has them.
//!
//! A kernel is a [`pulp::WithSimd`] whose `with_simd` is `#[inline(always)]` plain Rust over
//! arrays of lanes; [`Isa::run`] calls it inside a function compiled with the chosen target
//! features, where LLVM vectorizes its loops (16 lanes of u32/f32 per AVX-512 register, 8 per
//! AVX2 one). [`Isa::Scalar`] means no lane kernel at all: callers take their one-at-a-time path,
//! which computes the same values, and `--simd scalar` forces it so that the fallback is tested
//! on machines that have the wide units.
//!
//! Dispatch through `pulp` needs no `unsafe` here. Measured while choosing: a closure passed to
//! `pulp::Arch::dispatch` was not vectorized (its body is not inlined into the target-feature
//! function), a `WithSimd` struct with an `#[inline(always)]` body was (AVX-512, 4× the scalar
//! rate on the Sobol jitter kernel); `wide` picks its instruction set when compiling, which a
//! binary for every x86-64 cannot use.

pub mod lanes;

use std::fmt;
use std::str::FromStr;

/// An instruction set for the lane kernels.
#[derive(Clone, Copy, Debug)]
pub enum Isa {
    /// No lane kernels: every caller's one-at-a-time path.
    Scalar,
    /// AVX2 with FMA (x86-64-v3).
    Avx2(pulp::Arch),
    /// AVX-512 F/BW/CD/DQ/VL (x86-64-v4).
    Avx512(pulp::Arch),
}

impl Isa {
    /// The widest instruction set this CPU has.
    pub fn detect() -> Isa {
        Isa::avx512().or_else(Isa::avx2).unwrap_or(Isa::Scalar)
    }

    /// AVX-512, if this CPU has it.
    pub fn avx512() -> Option<Isa> {
        #[cfg(target_arch = "x86_64")]
        if let Some(v4) = pulp::x86::V4::try_new() {
            return Some(Isa::Avx512(pulp::Arch::V4(v4)));
        }
        None
    }

    /// AVX2, if this CPU has it.
    pub fn avx2() -> Option<Isa> {
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = pulp::x86::V3::try_new() {
            return Some(Isa::Avx2(pulp::Arch::V3(v3)));
        }
        None
    }

    /// Whether lane kernels run at all.
    pub fn has_lanes(self) -> bool {
        !matches!(self, Isa::Scalar)
    }

    /// Runs `kernel` compiled for this instruction set (for [`Isa::Scalar`], for baseline x86-64;
    /// callers normally take their scalar path instead).
    #[inline(always)]
    pub fn run<K: pulp::WithSimd>(self, kernel: K) -> K::Output {
        match self {
            Isa::Scalar => pulp::Arch::Scalar.dispatch(kernel),
            Isa::Avx2(arch) | Isa::Avx512(arch) => arch.dispatch(kernel),
        }
    }

    /// The name `--simd` takes.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Scalar => "scalar",
            Isa::Avx2(_) => "avx2",
            Isa::Avx512(_) => "avx512",
        }
    }
}

/// The lane count W as a type, for [`LaneIsa`].
pub struct Lanes<const W: usize>;

/// The one instruction set that runs kernels of W lanes: AVX-512 for 16, AVX2 for 8, baseline
/// x86-64 for 1. A kernel run through it is compiled for that instruction set alone ([`Isa::run`]
/// compiles one copy per instruction set, and the path loop's baseline copies at 8 and 16 lanes
/// were its largest functions, unrolled f64 lanes and all).
pub trait LaneIsa {
    /// The instruction set's token (held only where the CPU has it).
    type Arch: pulp::Simd;

    /// `isa`'s token if `isa` is this width's instruction set.
    fn arch(isa: Isa) -> Option<Self::Arch>;
}

impl LaneIsa for Lanes<1> {
    type Arch = pulp::Scalar;

    fn arch(_: Isa) -> Option<pulp::Scalar> {
        Some(pulp::Scalar::new())
    }
}

#[cfg(target_arch = "x86_64")]
impl LaneIsa for Lanes<8> {
    type Arch = pulp::x86::V3;

    fn arch(isa: Isa) -> Option<pulp::x86::V3> {
        match isa {
            Isa::Avx2(pulp::Arch::V3(v3)) => Some(v3),
            _ => None,
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl LaneIsa for Lanes<16> {
    type Arch = pulp::x86::V4;

    fn arch(isa: Isa) -> Option<pulp::x86::V4> {
        match isa {
            Isa::Avx512(pulp::Arch::V4(v4)) => Some(v4),
            _ => None,
        }
    }
}

impl Default for Isa {
    fn default() -> Isa {
        Isa::detect()
    }
}

impl PartialEq for Isa {
    fn eq(&self, other: &Isa) -> bool {
        self.name() == other.name()
    }
}

impl fmt::Display for Isa {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why `--simd` cannot have the instruction set asked for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IsaError {
    #[error("unknown instruction set {0:?}: expected auto, avx512, avx2 or scalar")]
    Unknown(String),
    #[error("this CPU has no {0}: use --simd auto (here: {1}) or scalar")]
    Unavailable(&'static str, Isa),
}

impl FromStr for Isa {
    type Err = IsaError;

    /// `auto` (the widest this CPU has), `avx512`, `avx2` or `scalar`.
    fn from_str(s: &str) -> Result<Isa, IsaError> {
        match s {
            "auto" => Ok(Isa::detect()),
            "scalar" => Ok(Isa::Scalar),
            "avx512" => Isa::avx512().ok_or(IsaError::Unavailable("AVX-512", Isa::detect())),
            "avx2" => Isa::avx2().ok_or(IsaError::Unavailable("AVX2", Isa::detect())),
            other => Err(IsaError::Unknown(other.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back() {
        for isa in [Some(Isa::Scalar), Isa::avx2(), Isa::avx512()]
            .into_iter()
            .flatten()
        {
            assert_eq!(isa.name().parse::<Isa>(), Ok(isa));
        }
        assert!(matches!("sse9".parse::<Isa>(), Err(IsaError::Unknown(_))));
        assert_eq!("auto".parse::<Isa>(), Ok(Isa::detect()));
    }
}
