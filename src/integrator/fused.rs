//! The path loop: W camera samples traced from the camera ray to the film by one function
//! ([`render_tile`], then [`vertex::paths`]), generic over W (16 lanes under AVX-512, 8 under
//! AVX2, 1 for the scalar instruction set and for [`crate::integrator::li`]), as Mitsuba 3's LLVM
//! megakernel and Embree's `pathtracer_ispc` run their path loops: the packet's path state (β, L,
//! the ray, the depth, the previous vertex's MIS terms, the active mask) stays in local lane
//! variables from the camera ray to the film; a lane whose path ended is masked, not compacted.
//! Each bounce is one packet closest-hit query ([`PacketQuery::intersect`], COHERENT for the
//! camera rays, INCOHERENT after), and the vertex's light samples, MIS's BSDF
//! samples and the direction estimators' rays are packets of W too ([`vertex`]). Each lane draws
//! its random numbers from its own stream keyed by (seed, pixel, sample), so the image depends
//! neither on W nor on the tile order.

// Loops over lane indices are the form these kernels are written in (one index into several
// arrays of lanes), the form LLVM vectorizes.
#![allow(clippy::needless_range_loop)]

mod bsdf;
pub(crate) mod light;
mod mis;
pub(super) mod shading;
pub mod vertex;

use super::{Context, Stats};
use crate::accel::{PacketQuery, RayLanes, Width};
use crate::dataset::LayerTile;
use crate::film::FilmTile;
use crate::geometry::Ray;
use crate::sampling::{SampleStream, Sampler};
use crate::scene::Camera;
use crate::simd::{Isa, LaneIsa, Lanes};
use glam::{Vec2, Vec3};
use pulp::Simd;

/// The pixel block of one packet: 4 × 4 pixels for 16 lanes, 4 × 2 for 8, one pixel for 1.
pub const fn block(w: usize) -> (u32, u32) {
    match w {
        16 => (4, 4),
        8 => (4, 2),
        _ => (1, 1),
    }
}

/// The lanes the fused loop runs with under `isa`.
pub fn width(isa: Isa) -> usize {
    match isa {
        Isa::Avx512(_) => 16,
        Isa::Avx2(_) => 8,
        Isa::Scalar => 1,
    }
}

/// The camera samples of one packet: lane `k` < `n` is sample `samples[k]` of pixel
/// `(xs[k], ys[k])`.
struct Packet<const W: usize> {
    xs: [u32; W],
    ys: [u32; W],
    samples: [u32; W],
    n: usize,
}

/// Renders the samples `samples(x, y)` of the pixels of `tile` with the fused loop of width W:
/// pixel by pixel (the tile's pixels in blocks of [`block`]`(W)`), each pixel's samples in index
/// order, a packet of the next W of those camera samples. Where a pixel takes W samples or a
/// multiple of W, a packet is W samples of one pixel (as Mitsuba 3's LLVM wavefronts pack
/// consecutive samples of a pixel): its camera rays, their first hits and those hits' light
/// samples lie close together, which Embree traverses as almost one ray. On a 14M-triangle mesh
/// (covering a quarter of a 512² image, so hundreds of triangles per pixel it covers; 16 spp) the
/// path render took 0.77× the time of packets
/// of a 4 × 4 pixel block at one sample index (docs/performance.md). Where pixels take different
/// counts, packets run on across pixels, every lane filled but the tile's last packet's. Each
/// pixel receives its samples in index order, so the film depends neither on W nor on the packing.
/// With `layers`, each camera sample's first hit is added to them at the camera vertex.
#[allow(clippy::too_many_arguments)]
pub fn render_tile<const W: usize>(
    isa: Isa,
    ctx: &Context,
    camera: &Camera,
    sampler: &Sampler,
    samples: &dyn Fn(u32, u32) -> std::ops::Range<u32>,
    tile: &mut FilmTile,
    mut layers: Option<&mut LayerTile>,
    stats: &mut Stats,
) where
    Width<W>: PacketQuery<W>,
    Lanes<W>: LaneIsa,
{
    let Some(arch) = Lanes::<W>::arch(isa) else {
        // W lanes run under their instruction set only ([`width`]); with another, one at a time.
        return render_tile::<1>(
            Isa::Scalar,
            ctx,
            camera,
            sampler,
            samples,
            tile,
            layers,
            stats,
        );
    };
    let (x0, y0, x1, y1) = tile.bounds();
    let (bw, bh) = block(W);
    let mut pixels = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
    for by in (y0..y1).step_by(bh as usize) {
        for bx in (x0..x1).step_by(bw as usize) {
            let first = pixels.len();
            for y in by..(by + bh).min(y1) {
                for x in bx..(bx + bw).min(x1) {
                    pixels.push((x, y, samples(x, y)));
                }
            }
            if let Some(l) = layers.as_deref_mut() {
                l.start_block::<W>(ctx, camera, &pixels[first..]);
            }
        }
    }
    let mut p = Packet {
        xs: [0; W],
        ys: [0; W],
        samples: [0; W],
        n: 0,
    };
    let mut trace = |p: &Packet<W>, stats: &mut Stats, layers: Option<&mut LayerTile>| {
        stats.camera_packets += 1;
        let l = arch.vectorize(Fused {
            isa,
            ctx,
            camera,
            sampler,
            packet: p,
            stats: &mut *stats,
            // The camera hits go to the layers only if some layer sums them.
            layers: layers.filter(|l| l.wants_hits()),
        });
        for k in 0..p.n {
            tile.add_sample_in_batch(p.xs[k], p.ys[k], l[k], sampler.batch_of(p.samples[k]));
        }
    };
    for (x, y, range) in &pixels {
        for s in range.clone() {
            (p.xs[p.n], p.ys[p.n], p.samples[p.n]) = (*x, *y, s);
            p.n += 1;
            if p.n == W {
                trace(&p, stats, layers.as_deref_mut());
                p.n = 0;
            }
        }
    }
    if p.n > 0 {
        trace(&p, stats, layers);
    }
}

/// The radiance of each camera sample of `packet` (lanes `0..packet.n`), traced by the fused
/// loop inside a function compiled for the instruction set of W lanes ([`LaneIsa`]; `isa` is
/// that one) (the camera hits added to `layers`).
struct Fused<'a, const W: usize> {
    isa: Isa,
    ctx: &'a Context<'a>,
    camera: &'a Camera,
    sampler: &'a Sampler,
    packet: &'a Packet<W>,
    stats: &'a mut Stats,
    layers: Option<&'a mut LayerTile>,
}

impl<const W: usize> pulp::WithSimd for Fused<'_, W>
where
    Width<W>: PacketQuery<W>,
{
    type Output = [Vec3; W];

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> [Vec3; W] {
        let (isa, packet) = (self.isa, self.packet);
        let mut rays = RayLanes::<W>::default();
        let mut streams = camera_rays(isa, self.camera, self.sampler, packet, &mut rays);
        let px = (&packet.xs[..packet.n], &packet.ys[..packet.n]);
        let io = (self.stats, self.layers.map(|l| (l, px)));
        vertex::paths(self.ctx, rays, &mut streams, packet.n, io)
    }
}

/// The camera rays of the packet's lanes and their streams: jitters and directions in lanes
/// where the sampler has them ([`Sampler::pixel_jitters`]; each lane's stream then starts as the
/// kernel left it), else one at a time from each lane's stream.
/// Lanes from `packet.n` on get a placeholder stream.
#[inline(always)]
fn camera_rays<const W: usize>(
    isa: Isa,
    camera: &Camera,
    sampler: &Sampler,
    packet: &Packet<W>,
    rays: &mut RayLanes<W>,
) -> [SampleStream; W] {
    let n = packet.n;
    let px = (&packet.xs[..n], &packet.ys[..n]);
    let (mut jx, mut jy) = ([0f32; W], [0f32; W]);
    let mut index = [0u32; W];
    let (mut ux, mut uy) = ([0f32; W], [0f32; W]);
    let first = (&mut index[..n], &mut ux[..n], &mut uy[..n]);
    let jitter = (&mut jx[..n], &mut jy[..n]);
    let lanes = sampler.pixel_jitters(isa, &packet.samples[..n], px, jitter, first);
    if let Some(tile) = lanes {
        let mut d = [[0f32; W]; 3];
        let [dx, dy, dz] = &mut d;
        let out = (&mut dx[..n], &mut dy[..n], &mut dz[..n]);
        camera.ray_directions(isa, px, (&jx[..n], &jy[..n]), out);
        for k in 0..n {
            let dir = Vec3::new(d[0][k], d[1][k], d[2][k]);
            rays.set(k, &Ray::new(camera.eye(), dir));
        }
        std::array::from_fn(|k| tile.stream(packet.samples[k], index[k], Vec2::new(ux[k], uy[k])))
    } else {
        let mut streams: [SampleStream; W] =
            std::array::from_fn(|k| sampler.stream(packet.xs[k], packet.ys[k], packet.samples[k]));
        for (k, stream) in streams[..n].iter_mut().enumerate() {
            let (x, y) = (packet.xs[k], packet.ys[k]);
            let j = stream.get_pixel_2d();
            rays.set(k, &camera.generate_ray(x as f32 + j.x, y as f32 + j.y));
        }
        streams
    }
}
