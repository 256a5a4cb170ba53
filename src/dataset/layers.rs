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

/// The albedo at a surface: the vertex colour, else the material's `Kd`.
fn albedo(ctx: &Context, s: &Surface) -> Vec3 {
    s.albedo
        .unwrap_or_else(|| ctx.scene.material_at(s.inst, s.prim).kd)
}

/// The layers of a window of pixels (a render tile), filled by the render loop.
#[derive(Clone, Debug)]
pub struct LayerTile {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
    /// Whether [`LayerTile::trace_centres`] ran (the tile's first pass).
    centres: bool,
    pixels: Vec<PixelLayers>,
}

impl LayerTile {
    pub fn new((x0, y0, x1, y1): (u32, u32, u32, u32)) -> LayerTile {
        let n = (x1 - x0) as usize * (y1 - y0) as usize;
        LayerTile {
            x0,
            y0,
            x1,
            y1,
            centres: false,
            pixels: vec![PixelLayers::default(); n],
        }
    }

    fn at(&mut self, x: u32, y: u32) -> &mut PixelLayers {
        let w = (self.x1 - self.x0) as usize;
        &mut self.pixels[(y - self.y0) as usize * w + (x - self.x0) as usize]
    }

    /// Adds one camera sample of pixel `(x, y)`: its surface, if the ray hit.
    #[inline]
    pub fn add_sample(&mut self, ctx: &Context, x: u32, y: u32, surface: Option<&Surface>) {
        let a = surface.map(|s| (s.ns, albedo(ctx, s)));
        let p = self.at(x, y);
        p.samples += 1;
        if let Some((n, kd)) = a {
            p.hits += 1;
            p.normal_sum += n;
            p.albedo_sum += kd;
        }
    }

    /// Adds one camera sample of each pixel `(xs[k], ys[k])`: `surfaces[k]`, if its ray hit.
    #[inline]
    pub fn add_samples(
        &mut self,
        ctx: &Context,
        (xs, ys): (&[u32], &[u32]),
        surfaces: &[Option<Surface>],
    ) {
        for ((&x, &y), s) in xs.iter().zip(ys).zip(surfaces) {
            self.add_sample(ctx, x, y, s.as_ref());
        }
    }

    /// Traces the ray through every pixel's centre of the tile and keeps its hit's values.
    pub fn trace_centres(&mut self, ctx: &Context, camera: &Camera) {
        self.centres = true;
        let width = (self.x1 - self.x0) as usize;
        let mut rays = vec![Ray::new(Vec3::ZERO, Vec3::Z); width];
        let mut hits: Vec<Option<Hit>> = vec![None; width];
        for y in self.y0..self.y1 {
            for (k, x) in (self.x0..self.x1).enumerate() {
                rays[k] = camera.generate_ray(x as f32 + 0.5, y as f32 + 0.5);
            }
            ctx.tracer.intersect_batch(&rays, &mut hits, true);
            for (k, x) in (self.x0..self.x1).enumerate() {
                if let Some(hit) = &hits[k] {
                    self.keep_centre(ctx, camera, x, y, &rays[k], hit);
                }
            }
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
        let mut rays = RayLanes::<W>::default();
        let mut active = [false; W];
        for (k, (&x, &y)) in xs.iter().zip(ys).enumerate() {
            rays.set(k, &camera.generate_ray(x as f32 + 0.5, y as f32 + 0.5));
            active[k] = true;
        }
        let mut hits = HitLanes::<W>::default();
        Width::<W>::intersect(ctx.tracer, &rays, &active, &mut hits, true);
        for (k, (&x, &y)) in xs.iter().zip(ys).enumerate() {
            if let Some(hit) = hits.get(k) {
                self.keep_centre(ctx, camera, x, y, &rays.get(k), &hit);
            }
        }
    }

    /// Keeps the values of pixel `(x, y)`'s centre ray `ray` and its hit.
    #[inline]
    fn keep_centre(
        &mut self,
        ctx: &Context,
        camera: &Camera,
        x: u32,
        y: u32,
        ray: &Ray,
        hit: &Hit,
    ) {
        let s = Surface::new(ctx.scene, ray, hit);
        let material = ctx.scene.material_index_at(hit.inst_id, hit.prim_id) as u32;
        let p = self.at(x, y);
        // The direction is unit length: t is the distance, t (d · forward) the depth.
        p.distance = hit.t;
        p.depth = hit.t * ray.d.dot(camera.forward());
        p.position = s.p;
        p.normal = s.ns.normalize();
        p.prim = hit.prim_id;
        p.inst = hit.inst_id;
        p.material = material;
    }
}

/// The layers of a whole image.
#[derive(Clone, Debug)]
pub struct LayerFilm {
    width: u32,
    height: u32,
    pixels: Vec<PixelLayers>,
}

impl LayerFilm {
    pub fn new(width: u32, height: u32) -> LayerFilm {
        LayerFilm {
            width,
            height,
            pixels: vec![PixelLayers::default(); width as usize * height as usize],
        }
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
}
