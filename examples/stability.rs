//! The measurements of `docs/stability.md`, printed as Markdown tables.
//!
//!     cargo run --release --example stability -- frames [normals per set, default 10^7]
//!     cargo run --release --example stability -- seams [docs/stability-seams.png]
//!     cargo run --release --example stability -- points [largest log2 N, default 24]
//!     cargo run --release --example stability -- acne [pixels per side, default 128]
//!
//! With no argument, all four at their defaults.

use std::path::Path;

use glam::{Vec2, Vec3};
use image::{Rgb, RgbImage};
use lumiere::integrator::{Context, DirectMethod, Settings};
use lumiere::metrics::{compare_with, CompareOptions};
use lumiere::render::{render, RenderOptions};
use lumiere::sampling::{fibonacci_points, sample_uniform_hemisphere, Frame, OnbKind};
use lumiere::stability::acne::{embree_tracer, measure_acne, placed_scene, Placement};
use lumiere::stability::frames::{measure, NormalSet};
use lumiere::stability::points::measure_fibonacci;

const CORNELL: &str = "scenes/cornell-box.toml";

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let what = args.first().map(String::as_str).unwrap_or("all");
    let arg = args.get(1);
    if matches!(what, "frames" | "all") {
        frames(arg.map_or(Ok(10_000_000), |a| a.parse())?);
    }
    if matches!(what, "seams" | "all") {
        seams(Path::new(
            arg.map_or("docs/stability-seams.png", String::as_str),
        ))?;
    }
    if matches!(what, "points" | "all") {
        points(arg.map_or(Ok(24), |a| a.parse())?);
    }
    if matches!(what, "acne" | "all") {
        acne(arg.map_or(Ok(128), |a| a.parse())?)?;
    }
    Ok(())
}

fn frames(count: usize) {
    println!("## Frames ({count} normals per random set)\n");
    println!("| normals | frame | count | orthogonality | normality | handedness | non-finite | worst n |");
    println!("|---|---|---:|---:|---:|---:|---:|---|");
    for set in NormalSet::ALL {
        let ns = set.normals(count, 6);
        for kind in OnbKind::ALL {
            let r = measure(kind, &ns);
            println!(
                "| {} | {kind} | {} | {:.2e} | {:.2e} | {:.2e} | {} | ({:.3e}, {:.3e}, {:.9}) |",
                set.name(),
                r.count,
                r.orthogonality,
                r.normality,
                r.handedness,
                r.non_finite,
                r.worst_n.x,
                r.worst_n.y,
                r.worst_n.z
            );
        }
    }
    println!();
}

/// Normals crossing each frame's seam, and the 2D axes the panels project onto.
fn seam_normals(kind: OnbKind) -> (Vec<(String, Vec3)>, Vec3, Vec3) {
    match kind {
        // Duff flips at n.z = 0 (copysign): normals (1, 0, z) with z from −1e−3 to +1e−3, ±0.
        OnbKind::Duff => {
            let zs = [-1e-3f32, -1e-6, -0.0, 0.0, 1e-6, 1e-3];
            let v = zs
                .iter()
                .map(|&z| (format!("z={z:+e}"), Vec3::new(1.0, 0.0, z).normalize()))
                .collect();
            (v, Vec3::Y, Vec3::Z)
        }
        // Frisvad special-cases n.z < −0.9999999 and degrades just above it.
        OnbKind::Frisvad => {
            let d = [1e-3f64, 1e-5, 3e-7, 1.2e-7, 5e-8, 1e-9];
            let v = d
                .iter()
                .map(|&d| {
                    let z = d - 1.0;
                    let r = ((1.0 - z) * (1.0 + z)).sqrt();
                    let n = glam::DVec3::new(r * 0.6, r * 0.8, z).as_vec3();
                    (format!("1+z={d:e}"), n)
                })
                .collect();
            (v, Vec3::X, Vec3::Y)
        }
        // The naive frame switches helper axis where the two smallest |components| swap.
        OnbKind::Naive => {
            let e = [-1e-3f32, -1e-6, 0.0, 1e-6, 1e-3, 1e-2];
            let v = e
                .iter()
                .map(|&e| {
                    (
                        format!("x-y={:+e}", 2.0 * e),
                        Vec3::new(0.3 + e, 0.3 - e, 1.0).normalize(),
                    )
                })
                .collect();
            let n0 = Vec3::new(0.3, 0.3, 1.0).normalize();
            let a = Vec3::new(1.0, -1.0, 0.0).normalize();
            (v, a, n0.cross(a))
        }
    }
}

fn hue(t: f32) -> Rgb<u8> {
    let c = |o: f32| ((0.5 + 0.5 * (std::f32::consts::TAU * (t + o)).cos()) * 230.0 + 25.0) as u8;
    Rgb([c(0.0), c(1.0 / 3.0), c(2.0 / 3.0)])
}

fn seams(path: &Path) -> anyhow::Result<()> {
    const PANEL: u32 = 80;
    const POINTS: u32 = 64;
    let cols = 6u32;
    let mut img = RgbImage::from_pixel(cols * PANEL, 3 * PANEL, Rgb([16, 16, 16]));
    println!("## Seams: 64 Fibonacci directions through each frame, across its flip\n");
    println!("| frame | normals (left to right) | azimuth of point 63 (the white one, next to the horizon) in each panel (degrees) |");
    println!("|---|---|---|");
    for (row, kind) in [OnbKind::Naive, OnbKind::Frisvad, OnbKind::Duff]
        .into_iter()
        .enumerate()
    {
        let (normals, e1, e2) = seam_normals(kind);
        let mut az = Vec::new();
        for (col, (_, n)) in normals.iter().enumerate() {
            let f = Frame::new(kind, *n);
            let (x0, y0) = (col as u32 * PANEL, row as u32 * PANEL);
            for x in 0..PANEL {
                img.put_pixel(x0 + x, y0, Rgb([60, 60, 60]));
            }
            for y in 0..PANEL {
                img.put_pixel(x0, y0 + y, Rgb([60, 60, 60]));
            }
            for (i, u) in fibonacci_points(POINTS, 0.0).enumerate() {
                let w = f.to_world(sample_uniform_hemisphere(u));
                let q = Vec2::new(w.dot(e1), w.dot(e2));
                if i + 1 == POINTS as usize {
                    az.push(q.y.atan2(q.x).to_degrees());
                }
                let c = Vec2::splat(PANEL as f32 / 2.0) + q * (PANEL as f32 * 0.45);
                let last = i + 1 == POINTS as usize;
                let r = if last { 3 } else { 1 };
                let colour = if last {
                    Rgb([255, 255, 255])
                } else {
                    hue(i as f32 / POINTS as f32)
                };
                for dy in -r..=r {
                    for dx in -r..=r {
                        let (px, py) = (c.x as i32 + dx, c.y as i32 + dy);
                        if px > 0 && py > 0 && (px as u32) < PANEL && (py as u32) < PANEL {
                            img.put_pixel(x0 + px as u32, y0 + py as u32, colour);
                        }
                    }
                }
            }
        }
        let names: Vec<&str> = normals.iter().map(|(s, _)| s.as_str()).collect();
        let az: Vec<String> = az.iter().map(|a| format!("{a:.1}")).collect();
        println!("| {kind} | {} | {} |", names.join(", "), az.join(", "));
    }
    img.save(path)?;
    // Where Duff's seam meets a real scene: shading normals of the Cornell box with n.z = ±0.
    let file = lumiere::scene::SceneFile::load(Path::new(CORNELL))?;
    let scene = lumiere::scene::load_obj(&file.obj_path(), &file.load_options())?;
    // Triangles whose normal lies in the seam plane n.z = 0, keyed by the plane they lie in: a
    // plane whose triangles have both signs of zero shows the seam in the middle of a wall.
    let mut planes: std::collections::BTreeMap<String, (u32, u32)> = Default::default();
    for prim in 0..scene.triangle_count() as u32 {
        let n = scene.geometric_normal(prim);
        if n.z == 0.0 {
            let a = scene.mesh.triangle(prim)[0];
            let key = format!("n = ({:.3}, {:.3}), d = {:.1}", n.x, n.y, n.dot(a));
            let e = planes.entry(key).or_default();
            if n.z.is_sign_negative() {
                e.1 += 1
            } else {
                e.0 += 1
            }
        }
    }
    let split = planes.values().filter(|(p, m)| *p > 0 && *m > 0).count();
    let (plus, minus) = planes
        .values()
        .fold((0, 0), |(a, b), (p, m)| (a + p, b + m));
    println!("\nCornell box: {} planes with n.z = ±0 ({plus} triangles +0, {minus} −0); planes whose triangles disagree on the sign: {split}", planes.len());
    for (k, v) in &planes {
        println!("  {k}: {} with +0, {} with −0", v.0, v.1);
    }
    println!("\nwritten {}\n", path.display());
    Ok(())
}

fn points(max_log2: u32) {
    println!("## Fibonacci point sets\n");
    println!("| N | distinct points | distinct directions | distinct azimuths (f64) | distinct azimuths (f32) | min spacing / √(2π/N) | mean NN / √(2π/N) | coincident pairs |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for k in (8..=max_log2)
        .step_by(4)
        .chain((!max_log2.is_multiple_of(4)).then_some(max_log2))
    {
        let n = 1u32 << k;
        let r = measure_fibonacci(n);
        println!(
            "| 2^{k} | {} | {} | {} | {} | {:.3} | {:.3} | {} |",
            r.distinct_points,
            r.distinct_directions,
            r.distinct_azimuths,
            r.distinct_azimuths_f32,
            r.spacing.min / r.ideal,
            r.spacing.mean_nn / r.ideal,
            r.spacing.coincident_pairs
        );
    }
    println!();
}

fn acne(side: u32) -> anyhow::Result<()> {
    let (spp, samples) = (2u32, 8u32);
    println!("## Acne on the Cornell box ({side}x{side} px, {spp} spp, {samples} light samples, area estimator)\n");
    let settings = |seed| Settings {
        direct: DirectMethod::Area,
        samples,
        seed,
        ..Settings::default()
    };
    let render_at = |p: Placement, seed: u64| -> anyhow::Result<_> {
        let (scene, camera) = placed_scene(Path::new(CORNELL), p, side, side)?;
        let tracer = embree_tracer(&scene)?;
        let ctx = Context::new(&scene, &tracer, settings(seed));
        let opts = RenderOptions {
            samples: 0..spp,
            spp,
            crop: None,
            threads: None,
            progress: false,
            ..Default::default()
        };
        let out = render(&ctx, &camera, &opts, None)?;
        let report = measure_acne(&ctx, &camera, spp);
        Ok((out.film.to_image(), out.film.rejected(), report))
    };
    let no_flip = CompareOptions {
        flip: false,
        ..CompareOptions::default()
    };
    let (reference, _, _) = render_at(Placement::scaled(1.0), 0)?;
    let (other_seed, _, _) = render_at(Placement::scaled(1.0), 1)?;
    let bound = compare_with(&other_seed, &reference, &no_flip)?.rel_mse;
    println!("| placement | shadow rays | occluded | acne (receiver) | acne (light) | acne rate | light samples lost | direction rays | self hits | film rejected | relMSE vs unit scale (seed-pair bound {bound:.2e}) |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for p in Placement::SWEEP.into_iter().chain(Placement::TINY) {
        let (img, rejected, r) = render_at(p, 0)?;
        let rel = compare_with(&img, &reference, &no_flip)?.rel_mse;
        println!(
            "| {} | {} | {} | {} | {} | {:.2e} | {:.2e} | {} | {} | {rejected} | {rel:.2e} |",
            p.label(),
            r.shadow_rays,
            r.occluded,
            r.acne_receiver,
            r.acne_light,
            r.acne_rate(),
            r.lost_rate(),
            r.direction_rays,
            r.direction_self_hits
        );
    }
    println!();
    Ok(())
}
