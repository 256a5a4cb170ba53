//! First-hit layers (arbitrary output variables, pbrt-v4's `GBufferFilm`): what the camera rays
//! hit, written beside the RGB image as one multi-layer EXR per view.
//!
//! Two kinds of value, both from camera rays the render traces anyway:
//! - **over the pixel's samples**: the shading normal `N` and the albedo averaged over the samples
//!   that hit (not renormalized: an edge pixel's `N` is shorter than 1), and `A`, the fraction
//!   of samples that hit;
//! - **from the pixel's first ray**, traced through the pixel centre `(i + 0.5, j + 0.5)` once
//!   per pixel (one extra camera ray per pixel): depth `Z` along the camera axis, distance along
//!   the ray, position `P`, the unit shading normal `Nunit` and the ids, as `u32` channels
//!   (exact for every value, where float ids are exact only to 2^24).
//!
//! A pixel whose ray misses has depth and distance `+inf`, position and normal 0 and ids
//! [`NO_ID`].

#![forbid(unsafe_code)]
// Loops over lane indices are the form these kernels are written in.
#![allow(clippy::needless_range_loop)]

use crate::accel::{HitLanes, PacketQuery, RayLanes, Width};
use crate::geometry::{Hit, Ray};
use crate::integrator::{Context, Surface};
use crate::scene::Camera;
use glam::Vec3;
use std::fmt;
use std::str::FromStr;

/// The id of a pixel whose first ray hit nothing.
pub const NO_ID: u32 = u32::MAX;

/// A layer of the first-hit EXR.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LayerKind {
    Depth,
    Distance,
    Normal,
    Albedo,
    Position,
    PrimId,
    InstanceId,
    MaterialId,
    Alpha,
}

/// Every layer, in the order of `--layers`' help and of the EXR's channels.
pub const ALL_LAYERS: [LayerKind; 9] = [
    LayerKind::Depth,
    LayerKind::Distance,
    LayerKind::Normal,
    LayerKind::Albedo,
    LayerKind::Position,
    LayerKind::PrimId,
    LayerKind::InstanceId,
    LayerKind::MaterialId,
    LayerKind::Alpha,
];

impl LayerKind {
    /// The name `--layers` takes.
    pub fn name(self) -> &'static str {
        match self {
            LayerKind::Depth => "depth",
            LayerKind::Distance => "distance",
            LayerKind::Normal => "normal",
            LayerKind::Albedo => "albedo",
            LayerKind::Position => "position",
            LayerKind::PrimId => "prim-id",
            LayerKind::InstanceId => "instance-id",
            LayerKind::MaterialId => "material-id",
            LayerKind::Alpha => "alpha",
        }
    }

    /// The EXR channels of the layer (OpenEXR's conventions: `Z` for depth, `A` for alpha,
    /// `layer.X` for vectors).
    pub fn channels(self) -> &'static [&'static str] {
        match self {
            LayerKind::Depth => &["Z"],
            LayerKind::Distance => &["distance"],
            LayerKind::Normal => &["N.X", "N.Y", "N.Z", "Nunit.X", "Nunit.Y", "Nunit.Z"],
            LayerKind::Albedo => &["albedo.R", "albedo.G", "albedo.B"],
            LayerKind::Position => &["P.X", "P.Y", "P.Z"],
            LayerKind::PrimId => &["primId"],
            LayerKind::InstanceId => &["instanceId"],
            LayerKind::MaterialId => &["materialId"],
            LayerKind::Alpha => &["A"],
        }
    }
}

impl fmt::Display for LayerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for LayerKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ALL_LAYERS
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = ALL_LAYERS.iter().map(|l| l.name()).collect();
                format!("unknown layer {s:?} (known: {})", names.join(", "))
            })
    }
}

/// Parses `--layers depth,normal,...`: known names, each once; `all` alone is every layer.
pub fn parse_layers(s: &str) -> Result<Vec<LayerKind>, String> {
    if s.trim() == "all" {
        return Ok(ALL_LAYERS.to_vec());
    }
    let mut out: Vec<LayerKind> = Vec::new();
    for name in s.split(',').map(str::trim) {
        let l: LayerKind = name.parse().map_err(|e| format!("--layers {s:?}: {e}"))?;
        if out.contains(&l) {
            return Err(format!("--layers {s:?}: {l} is named twice"));
        }
        out.push(l);
    }
    Ok(out)
}

/// What a render computes for the layers asked for: the work of a layer nobody asked for is
/// skipped (its channels are not written, and its values stay at [`PixelLayers::default`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LayerNeeds {
    /// The camera hits' sums: `N`, albedo and `A`'s count of hits.
    pub sums: bool,
    /// The pixel-centre ray: depth, distance, position, `Nunit` and the ids.
    pub centres: bool,
    /// The centre hit's shading point: position and `Nunit`.
    pub surface: bool,
    /// The centre hit's material index.
    pub material: bool,
}

impl LayerNeeds {
    /// The work the layers `layers` need. `normal` holds both the mean over the samples (`N`)
    /// and the centre ray's unit normal (`Nunit`), so it needs the sums and the centre ray.
    pub fn of(layers: &[LayerKind]) -> LayerNeeds {
        let has = |ks: &[LayerKind]| layers.iter().any(|l| ks.contains(l));
        use LayerKind::*;
        LayerNeeds {
            sums: has(&[Normal, Albedo, Alpha]),
            centres: has(&[
                Depth, Distance, Normal, Position, PrimId, InstanceId, MaterialId,
            ]),
            surface: has(&[Normal, Position]),
            material: has(&[MaterialId]),
        }
    }
}

/// One pixel's layers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelLayers {
    /// Camera samples taken and how many of them hit.
    pub samples: u32,
    pub hits: u32,
    /// Sums over the samples that hit.
    pub normal_sum: Vec3,
    pub albedo_sum: Vec3,
    /// From the pixel-centre ray.
    pub depth: f32,
    pub distance: f32,
    pub position: Vec3,
    pub normal: Vec3,
    pub prim: u32,
    pub inst: u32,
    pub material: u32,
}

impl Default for PixelLayers {
    fn default() -> Self {
        PixelLayers {
            samples: 0,
            hits: 0,
            normal_sum: Vec3::ZERO,
            albedo_sum: Vec3::ZERO,
            depth: f32::INFINITY,
            distance: f32::INFINITY,
            position: Vec3::ZERO,
            normal: Vec3::ZERO,
            prim: NO_ID,
            inst: NO_ID,
            material: NO_ID,
        }
    }
}

impl PixelLayers {
    /// The fraction of the samples that hit geometry.
    pub fn alpha(&self) -> f32 {
        if self.samples == 0 {
            0.0
        } else {
            self.hits as f32 / self.samples as f32
        }
    }

    /// The mean shading normal of the samples that hit (0 if none did).
    pub fn mean_normal(&self) -> Vec3 {
        self.normal_sum / self.hits.max(1) as f32
    }

    /// The mean albedo of the samples that hit (0 if none did).
    pub fn mean_albedo(&self) -> Vec3 {
        self.albedo_sum / self.hits.max(1) as f32
    }
}

/// The layers of a window of pixels (a render tile), filled by the render loop.
#[derive(Clone, Debug)]
pub struct LayerTile {
    x0: u32,
    y0: u32,
    x1: u32,
    /// Whether the centre rays were traced (the tile's first pass).
    centres: bool,
    needs: LayerNeeds,
    pixels: Vec<PixelLayers>,
}

impl LayerTile {
    /// The layers of the pixels `x0..x1` × `y0..y1`, computing only what `needs` names.
    pub fn new((x0, y0, x1, y1): (u32, u32, u32, u32), needs: LayerNeeds) -> LayerTile {
        let n = (x1 - x0) as usize * (y1 - y0) as usize;
        LayerTile {
            x0,
            y0,
            x1,
            centres: false,
            needs,
            pixels: vec![PixelLayers::default(); n],
        }
    }

    /// Whether the camera hits are wanted ([`LayerTile::add_hit`]); if not, the render loop
    /// need not hand them over.
    #[inline]
    pub fn wants_hits(&self) -> bool {
        self.needs.sums
    }

    #[inline(always)]
    fn at(&mut self, x: u32, y: u32) -> &mut PixelLayers {
        let w = (self.x1 - self.x0) as usize;
        &mut self.pixels[(y - self.y0) as usize * w + (x - self.x0) as usize]
    }

    /// Counts `n` more camera samples of pixel `(x, y)` (their hits come through
    /// [`LayerTile::add_hit`]).
    #[inline]
    pub fn count_samples(&mut self, x: u32, y: u32, n: u32) {
        self.at(x, y).samples += n;
    }

    /// Adds one camera sample of pixel `(x, y)` that hit a point with shading normal `ns` and
    /// diffuse albedo `kd` (the BSDF's: the vertex colour, or the material's `Kd`).
    #[inline]
    pub fn add_hit(&mut self, x: u32, y: u32, ns: Vec3, kd: Vec3) {
        let p = self.at(x, y);
        p.hits += 1;
        p.normal_sum += ns;
        p.albedo_sum += kd;
    }

    /// Starts a pixel block of the fused loop, whose pixel `(x, y)` takes the samples `r` of
    /// `pixels` (at most W of them): counts the samples, and (if a layer needs them) traces the
    /// centre rays of the pixels that take their first sample here as one packet, just before
    /// the block's own camera rays (which then find much of the same BVH in the caches).
    pub fn start_block<const W: usize>(
        &mut self,
        ctx: &Context,
        camera: &Camera,
        pixels: &[(u32, u32, std::ops::Range<u32>)],
    ) where
        Width<W>: PacketQuery<W>,
    {
        let (mut cx, mut cy, mut c) = ([0; W], [0; W], 0);
        for (x, y, r) in pixels {
            self.count_samples(*x, *y, r.len() as u32);
            if r.start == 0 && !r.is_empty() {
                (cx[c], cy[c]) = (*x, *y);
                c += 1;
            }
        }
        if c > 0 && self.needs.centres {
            self.trace_centre_packet::<W>(ctx, camera, (&cx[..c], &cy[..c]));
        }
    }

    /// Traces the rays through the centres of the pixels `(xs[k], ys[k])` (at most W, a pixel
    /// block of the fused loop) as one coherent packet of W lanes and keeps their hits' values.
    pub fn trace_centre_packet<const W: usize>(
        &mut self,
        ctx: &Context,
        camera: &Camera,
        (xs, ys): (&[u32], &[u32]),
    ) where
        Width<W>: PacketQuery<W>,
    {
        self.centres = true;
        let n = xs.len();
        let mut lanes = RayLanes::<W>::default();
        let mut rays = [Ray::new(Vec3::ZERO, Vec3::Z); W];
        let mut active = [false; W];
        for k in 0..n {
            rays[k] = camera.generate_ray(xs[k] as f32 + 0.5, ys[k] as f32 + 0.5);
            lanes.set(k, &rays[k]);
            active[k] = true;
        }
        let mut hit_lanes = HitLanes::<W>::default();
        Width::<W>::intersect(ctx.tracer, &lanes, &active, &mut hit_lanes, true);
        let hits: [Option<Hit>; W] = std::array::from_fn(|k| hit_lanes.get(k));
        self.keep_centres(ctx, camera, (xs, ys), (&rays, &hits));
    }

    /// Keeps the values of the centre rays `rays[k]` of the pixels `(xs[k], ys[k])` that hit
    /// (`hits[k]`). Many centre rays of a dataset view miss: the shading point is set up for the
    /// hits alone, one at a time ([`Surface::new`]; a set-up of all the lanes took more
    /// instructions), and only if the position or the normal is asked for.
    #[inline]
    fn keep_centres(
        &mut self,
        ctx: &Context,
        camera: &Camera,
        (xs, ys): (&[u32], &[u32]),
        (rays, hits): (&[Ray], &[Option<Hit>]),
    ) {
        let forward = camera.forward();
        for k in 0..xs.len() {
            let Some(hit) = &hits[k] else { continue };
            let ray = &rays[k];
            let needs = self.needs;
            let surface = needs.surface.then(|| {
                let s = Surface::new(ctx.scene, ray, hit);
                (s.p, s.ns.normalize())
            });
            let material = if needs.material {
                ctx.scene.material_index_at(hit.inst_id, hit.prim_id) as u32
            } else {
                NO_ID
            };
            let p = self.at(xs[k], ys[k]);
            // The direction is unit length: t is the distance, t (d · forward) the depth.
            p.distance = hit.t;
            p.depth = hit.t * ray.d.dot(forward);
            if let Some((position, normal)) = surface {
                (p.position, p.normal) = (position, normal);
            }
            p.prim = hit.prim_id;
            p.inst = hit.inst_id;
            p.material = material;
        }
    }
}

/// The layers of a whole image.
#[derive(Clone, Debug)]
pub struct LayerFilm {
    width: u32,
    height: u32,
    needs: LayerNeeds,
    pixels: Vec<PixelLayers>,
}

impl LayerFilm {
    /// A film of every layer.
    pub fn new(width: u32, height: u32) -> LayerFilm {
        LayerFilm::of(width, height, &ALL_LAYERS)
    }

    /// A film of the layers `layers` alone: a render computes only what they need
    /// ([`LayerNeeds::of`]); the other values stay at their defaults.
    pub fn of(width: u32, height: u32, layers: &[LayerKind]) -> LayerFilm {
        LayerFilm {
            width,
            height,
            needs: LayerNeeds::of(layers),
            pixels: vec![PixelLayers::default(); width as usize * height as usize],
        }
    }

    /// What a render computes into this film.
    pub fn needs(&self) -> LayerNeeds {
        self.needs
    }

    /// Clears every pixel for the next view of the same size (the allocation is kept).
    pub fn reset(&mut self, width: u32, height: u32) {
        self.width = width;
        self.height = height;
        self.pixels.clear();
        self.pixels
            .resize(width as usize * height as usize, PixelLayers::default());
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// Pixel `(x, y)` (row 0 at the top).
    pub fn pixel(&self, x: u32, y: u32) -> &PixelLayers {
        &self.pixels[y as usize * self.width as usize + x as usize]
    }

    pub fn pixels(&self) -> &[PixelLayers] {
        &self.pixels
    }

    /// Adds a rendered tile's samples and copies its centre-ray values.
    pub fn merge_tile(&mut self, tile: LayerTile) {
        let tw = (tile.x1 - tile.x0) as usize;
        for (k, t) in tile.pixels.into_iter().enumerate() {
            let (x, y) = (tile.x0 as usize + k % tw, tile.y0 as usize + k / tw);
            let p = &mut self.pixels[y * self.width as usize + x];
            p.samples += t.samples;
            p.hits += t.hits;
            p.normal_sum += t.normal_sum;
            p.albedo_sum += t.albedo_sum;
            if tile.centres {
                (p.depth, p.distance, p.position, p.normal) =
                    (t.depth, t.distance, t.position, t.normal);
                (p.prim, p.inst, p.material) = (t.prim, t.inst, t.material);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layer_names_parse_and_round_trip() {
        for l in ALL_LAYERS {
            assert_eq!(l.name().parse::<LayerKind>(), Ok(l));
        }
        assert_eq!(
            parse_layers("depth, prim-id,alpha"),
            Ok(vec![LayerKind::Depth, LayerKind::PrimId, LayerKind::Alpha])
        );
        let e = parse_layers("depth,speed").unwrap_err();
        assert!(
            e.contains("unknown layer \"speed\"") && e.contains("material-id"),
            "{e}"
        );
        assert!(parse_layers("alpha,alpha").unwrap_err().contains("twice"));
        assert_eq!(parse_layers("all"), Ok(ALL_LAYERS.to_vec()));
        assert!(parse_layers("all,depth")
            .unwrap_err()
            .contains("unknown layer \"all\""));
    }

    #[test]
    fn each_layer_needs_only_its_own_work() {
        use LayerKind::*;
        let n = |ls: &[LayerKind]| {
            let n = LayerNeeds::of(ls);
            (n.sums, n.centres, n.surface, n.material)
        };
        assert_eq!(n(&ALL_LAYERS), (true, true, true, true));
        assert_eq!(n(&[Alpha, Albedo]), (true, false, false, false));
        // `normal` holds the samples' mean and the centre ray's unit normal.
        assert_eq!(n(&[Normal]), (true, true, true, false));
        assert_eq!(
            n(&[Depth, Distance, PrimId, InstanceId]),
            (false, true, false, false)
        );
        assert_eq!(n(&[Position]), (false, true, true, false));
        assert_eq!(n(&[MaterialId]), (false, true, false, true));
        assert_eq!(n(&[]), (false, false, false, false));
    }
}
