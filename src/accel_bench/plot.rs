//! `bench-accel`'s two plots, both axes logarithmic, one colour per backend:
//!
//! - `accel-rays.svg` / `.png`: single-thread Mrays/s against the triangle count, one panel per
//!   ray kind (Embree's packets dashed);
//! - `accel-build.svg` / `.png`: build seconds against the triangle count, 1 thread solid,
//!   2 threads dashed.
//!
//! SVG as text and a PNG (an RGB buffer the `image` crate encodes). Text needs a TrueType font
//! (plotters lays it out through ab_glyph, for SVG too): a font found as for `lumiere bench`'s
//! plots (`bench::font`: `LUMIERE_FONT`, or the usual Debian places); without one the plots are
//! drawn without text.

#![forbid(unsafe_code)]

use super::{BenchError, MeshResult, RayKind};
use crate::accel::Backend;
use crate::bench::font::{available as font_available, FAMILY};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One line: a label, its colour, whether dashed, its points (triangles, value).
struct Series {
    label: String,
    colour: RGBColor,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn colour(b: Backend) -> RGBColor {
    let i = Backend::ALL.iter().position(|&x| x == b).unwrap_or(0);
    COLOURS[i % COLOURS.len()]
}

fn sorted(mut p: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    p.retain(|q| q.1 > 0.0 && q.1.is_finite());
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p
}

fn ray_series(results: &[MeshResult], kind: RayKind) -> Vec<Series> {
    let mut out = Vec::new();
    for b in Backend::ALL {
        for packets in [false, true] {
            let points: Vec<(f64, f64)> = results
                .iter()
                .flat_map(|m| &m.traces)
                .filter(|t| t.backend == b && t.kind == kind && t.packets == packets)
                .map(|t| (t.triangles as f64, t.mrays.median))
                .collect();
            if points.is_empty() {
                continue;
            }
            out.push(Series {
                label: format!("{}{}", b.name(), if packets { " packets" } else { "" }),
                colour: colour(b),
                dashed: packets,
                points: sorted(points),
            });
        }
    }
    out
}

fn build_series(results: &[MeshResult]) -> Vec<Series> {
    let mut out = Vec::new();
    for b in Backend::ALL {
        for threads in [1usize, 2] {
            let points: Vec<(f64, f64)> = results
                .iter()
                .flat_map(|m| &m.builds)
                .filter(|r| r.backend == b && r.threads == threads)
                .map(|r| (r.triangles as f64, r.seconds.median))
                .collect();
            if points.is_empty() {
                continue;
            }
            out.push(Series {
                label: format!("{} {threads} thr", b.name()),
                colour: colour(b),
                dashed: threads > 1,
                points: sorted(points),
            });
        }
    }
    out
}

fn range(series: &[Series]) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return (1.0..10.0, 1.0..10.0);
    }
    (x0 / 1.5..x1 * 1.5, y0 / 2.0..y1 * 2.0)
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    y_desc: &str,
    series: &[Series],
    text: bool,
    legend: bool,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let (xr, yr) = range(series);
    let mut builder = ChartBuilder::on(area);
    builder.margin(10);
    if text {
        builder
            .caption(title, (FAMILY, 15))
            .x_label_area_size(32)
            .y_label_area_size(48);
    }
    let mut chart = builder.build_cartesian_2d(xr.log_scale(), yr.log_scale())?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc("triangles")
            .y_desc(y_desc)
            .label_style((FAMILY, 11))
            .x_label_formatter(&|x| format!("{x:.0e}"));
    } else {
        mesh.disable_x_axis().disable_y_axis();
    }
    mesh.draw()?;
    for s in series {
        let colour = s.colour;
        let style = colour.stroke_width(2);
        let anno = if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.clone(), 6, 4, style))?
        } else {
            chart.draw_series(LineSeries::new(s.points.clone(), style))?
        };
        if text && legend {
            anno.label(s.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
            });
        }
        chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
    }
    if text && legend {
        chart
            .configure_series_labels()
            .label_font((FAMILY, 10))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerLeft)
            .draw()?;
    }
    Ok(())
}

fn draw_rays<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    results: &[MeshResult],
    text: bool,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let areas = root.split_evenly((2, 2));
    for (i, (area, kind)) in areas.iter().zip(RayKind::ALL).enumerate() {
        let title = format!("{} rays, 1 thread", kind.name());
        panel(
            area,
            &title,
            "Mrays/s",
            &ray_series(results, kind),
            text,
            i == 0,
        )?;
    }
    root.present()?;
    Ok(())
}

fn draw_build<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    results: &[MeshResult],
    text: bool,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    panel(
        &root,
        "build time (1 thread solid, 2 dashed)",
        "seconds",
        &build_series(results),
        text,
        true,
    )?;
    root.present()?;
    Ok(())
}

type Drawer<'a> = fn(DrawingArea<SVGBackend<'a>, Shift>, &[MeshResult], bool) -> DrawResult<()>;

/// A plot as SVG text.
fn svg(results: &[MeshResult], size: (u32, u32), rays: bool) -> DrawResult<String> {
    let mut out = String::new();
    let text = font_available();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        let f: Drawer = if rays { draw_rays } else { draw_build };
        f(root, results, text)?;
    }
    Ok(out)
}

/// A plot as PNG bytes.
fn png(results: &[MeshResult], size: (u32, u32), rays: bool) -> DrawResult<Vec<u8>> {
    let mut rgb = vec![255u8; (size.0 * size.1 * 3) as usize];
    let text = font_available();
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        if rays {
            draw_rays(root, results, text)?;
        } else {
            draw_build(root, results, text)?;
        }
    }
    let img = image::RgbImage::from_raw(size.0, size.1, rgb).ok_or("PNG buffer size")?;
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )?;
    Ok(bytes)
}

/// Writes `accel-rays.{svg,png}` and `accel-build.{svg,png}` into `out_dir`.
pub fn write_plots(results: &[MeshResult], out_dir: &Path) -> Result<(), BenchError> {
    let err = |path: &Path, e: String| BenchError::Io {
        path: path.display().to_string(),
        source: std::io::Error::other(e),
    };
    for (name, rays, size) in [
        ("accel-rays", true, (1000, 760)),
        ("accel-build", false, (640, 420)),
    ] {
        let path = out_dir.join(format!("{name}.svg"));
        let s = svg(results, size, rays).map_err(|e| err(&path, e.to_string()))?;
        std::fs::write(&path, s).map_err(|e| err(&path, e.to_string()))?;
        let path = out_dir.join(format!("{name}.png"));
        let p = png(results, size, rays).map_err(|e| err(&path, e.to_string()))?;
        std::fs::write(&path, p).map_err(|e| err(&path, e.to_string()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel_bench::{BuildRow, Spread, TraceRow};

    #[test]
    fn svg_has_a_line_per_backend_and_png_decodes() {
        let s = |m: f64| Spread {
            median: m,
            min: m,
            max: m,
        };
        let results: Vec<MeshResult> = [10_000usize, 100_000, 1_000_000]
            .iter()
            .map(|&n| MeshResult {
                label: n.to_string(),
                triangles: n,
                builds: vec![BuildRow {
                    backend: Backend::Obvhs,
                    triangles: n,
                    threads: 1,
                    seconds: s(n as f64 * 1e-6),
                    bytes: 0,
                }],
                traces: [Backend::Embree, Backend::Obvhs]
                    .iter()
                    .flat_map(|&b| {
                        RayKind::ALL.map(|kind| TraceRow {
                            backend: b,
                            triangles: n,
                            kind,
                            packets: false,
                            rays: 1,
                            mrays: s(if b == Backend::Embree { 8.0 } else { 2.0 }),
                            hit_fraction: 0.5,
                        })
                    })
                    .collect(),
                ..MeshResult::default()
            })
            .collect();
        let text = svg(&results, (900, 600), true).unwrap();
        // Both backends' colours, and a line per series and panel at least.
        assert!(text.matches("<polyline").count() >= 8, "{text}");
        assert!(
            text.contains("#1F77B4") && text.contains("#D62728"),
            "{text}"
        );
        if font_available() {
            assert!(text.contains("obvhs") && text.contains("Mrays/s"));
        }
        let b = svg(&results, (600, 400), false).unwrap();
        assert!(b.contains("#D62728"), "{b}");
        let p = png(&results, (450, 300), true).unwrap();
        let img = image::load_from_memory(&p).unwrap();
        assert_eq!((img.width(), img.height()), (450, 300));
    }
}
