//! BSDF samples of many path vertices in lanes: [`Bsdf::sample`] of each, with the diffuse-only
//! BSDFs' samples ([`Bsdf::sample_diffuse`], which has no branch) computed over the lanes and the
//! glossy ones one at a time. The same operations per lane as the one-sample call, so the same
//! bits.

use super::bounce::Bounce;
use super::{Bsdf, BsdfSample};
use crate::sampling::OnbKind;
use crate::simd::{for_lanes, lane3, set3, Isa};
use glam::{Vec2, Vec3};

/// Vertices per chunk.
const LANES: usize = 16;

/// `out[k]` = the BSDF sample of `bounces[k]` from its numbers (`None` where there is none),
/// local frames built by `onb`, in lanes compiled for `isa`.
pub fn sample(isa: Isa, onb: OnbKind, bounces: &[Bounce], out: &mut [Option<BsdfSample>]) {
    isa.run(SampleLanes { onb, bounces, out });
}

struct SampleLanes<'a> {
    onb: OnbKind,
    bounces: &'a [Bounce],
    out: &'a mut [Option<BsdfSample>],
}

/// A chunk's inputs and results, by lane (structure of arrays: the loop over lanes then loads
/// and stores whole registers).
struct Chunk {
    wo: [[f32; LANES]; 3],
    n: [[f32; LANES]; 3],
    kd: [[f32; LANES]; 3],
    u: [[f32; LANES]; 2],
    wi: [[f32; LANES]; 3],
    f: [[f32; LANES]; 3],
    pdf: [f32; LANES],
    valid: [bool; LANES],
}

impl pulp::WithSimd for SampleLanes<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<T: pulp::Simd>(self, _simd: T) {
        let SampleLanes { onb, bounces, out } = self;
        let (a, a3) = ([0.0; LANES], [[0.0; LANES]; 3]);
        let mut c = Chunk {
            wo: a3,
            n: a3,
            kd: a3,
            u: [a; 2],
            wi: a3,
            f: a3,
            pdf: a,
            valid: [false; LANES],
        };
        for (chunk, out) in bounces.chunks(LANES).zip(out.chunks_mut(LANES)) {
            let m = chunk.len().min(out.len());
            for (l, b) in chunk[..m].iter().enumerate() {
                set3(&mut c.wo, l, b.s.wo);
                set3(&mut c.n, l, b.bsdf.n);
                set3(&mut c.kd, l, b.bsdf.kd);
                (c.u[0][l], c.u[1][l]) = (b.u.x, b.u.y);
            }
            for_lanes!(m, LANES, |l| {
                // The diffuse-only BSDF of the lane (glossy lanes are redone below).
                let bsdf = Bsdf {
                    kd: lane3(&c.kd, l),
                    ks: Vec3::ZERO,
                    ns: 0.0,
                    n: lane3(&c.n, l),
                };
                let u = Vec2::new(c.u[0][l], c.u[1][l]);
                let (bs, valid) = bsdf.sample_diffuse(lane3(&c.wo, l), u, onb);
                set3(&mut c.wi, l, bs.wi);
                set3(&mut c.f, l, bs.f);
                (c.pdf[l], c.valid[l]) = (bs.pdf, valid);
            });
            for (l, (b, out)) in chunk[..m].iter().zip(out.iter_mut()).enumerate() {
                *out = if b.bsdf.has_glossy() {
                    b.bsdf.sample(b.s.wo, b.u, onb)
                } else {
                    c.valid[l].then(|| BsdfSample {
                        wi: lane3(&c.wi, l),
                        f: lane3(&c.f, l),
                        pdf: c.pdf[l],
                    })
                };
            }
        }
    }
}
