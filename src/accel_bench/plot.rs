//! The `bench-accel` plot: single-thread Mrays/s of each ray kind (left) and build time (right)
//! against the triangle count, both axes logarithmic, one colour per backend and variant, one
//! marker shape per ray kind. SVG as text and a small PNG (an RGB buffer the `image` crate
//! encodes). Text needs a TrueType font (plotters lays it out through ab_glyph, for SVG too): a
//! font found as for `lumiere bench`'s plots (`bench::font`: `LUMIERE_FONT`, or the usual Debian
//! places); without one both plots are drawn without text.

#![forbid(unsafe_code)]

use super::BenchRow;
use crate::bench::font::{available as font_available, FAMILY};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A ray kind (or the build) and how to read its value from a row.
type Quantity = (&'static str, fn(&BenchRow) -> f64);

/// One series: a backend and variant, one ray kind.
struct Series {
    label: String,
    colour: RGBColor,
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

fn configs(rows: &[BenchRow]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in rows {
        let name = format!("{} {}", r.backend, r.variant);
        if !out.contains(&name) {
            out.push(name);
        }
    }
    out
}

fn series(rows: &[BenchRow], kinds: &[Quantity]) -> Vec<(usize, Series)> {
    let mut out = Vec::new();
    for (c, config) in configs(rows).iter().enumerate() {
        for (k, (kind, value)) in kinds.iter().enumerate() {
            let points = rows
                .iter()
                .filter(|r| &format!("{} {}", r.backend, r.variant) == config)
                .map(|r| (r.triangles as f64, value(r)))
                .filter(|p| p.1 > 0.0)
                .collect();
            // One legend entry per configuration (markers tell the ray kind).
            let _ = kind;
            let label = config.clone();
            out.push((
                k,
                Series {
                    label,
                    colour: COLOURS[c % COLOURS.len()],
                    points,
                },
            ));
        }
    }
    out
}

fn range(series: &[(usize, Series)]) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let pts = series.iter().flat_map(|s| s.1.points.iter());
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
    series: &[(usize, Series)],
    text: bool,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let (xr, yr) = range(series);
    let mut builder = ChartBuilder::on(area);
    builder.margin(12);
    if text {
        builder
            .caption(title, (FAMILY, 16))
            .x_label_area_size(36)
            .y_label_area_size(52);
    }
    let mut chart = builder.build_cartesian_2d(xr.log_scale(), yr.log_scale())?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc("triangles")
            .y_desc(y_desc)
            .label_style((FAMILY, 12))
            .x_label_formatter(&|x| format!("{x:.0e}"));
    } else {
        mesh.disable_x_axis().disable_y_axis();
    }
    mesh.draw()?;
    for (kind, s) in series {
        let colour = s.colour;
        let line = chart.draw_series(LineSeries::new(s.points.clone(), colour.stroke_width(2)))?;
        if text && *kind == 0 {
            line.label(s.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
            });
        }
        let pts = s.points.clone().into_iter();
        match kind {
            0 => {
                chart.draw_series(pts.map(|p| Circle::new(p, 4, colour.filled())))?;
            }
            1 => {
                chart.draw_series(pts.map(|p| TriangleMarker::new(p, 5, colour.filled())))?;
            }
            _ => {
                chart.draw_series(pts.map(|p| Cross::new(p, 4, colour.stroke_width(2))))?;
            }
        }
    }
    if text {
        chart
            .configure_series_labels()
            .label_font((FAMILY, 11))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    rows: &[BenchRow],
    text: bool,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 * 3 / 5);
    let rays: [Quantity; 3] = [
        ("camera", |r| r.camera_mrays),
        ("random", |r| r.random_mrays),
        ("shadow", |r| r.shadow_mrays),
    ];
    panel(
        &left,
        "Mrays/s: o camera, ^ random, x shadow",
        "Mrays/s",
        &series(rows, &rays),
        text,
    )?;
    let build: [Quantity; 1] = [("", |r| r.build_s)];
    panel(&right, "build time", "seconds", &series(rows, &build), text)?;
    root.present()?;
    Ok(())
}

/// The plot as SVG text.
pub fn svg(rows: &[BenchRow], size: (u32, u32)) -> DrawResult<String> {
    let mut out = String::new();
    let text = font_available();
    draw(
        SVGBackend::with_string(&mut out, size).into_drawing_area(),
        rows,
        text,
    )?;
    Ok(out)
}

/// The plot as PNG bytes.
pub fn png(rows: &[BenchRow], size: (u32, u32)) -> DrawResult<Vec<u8>> {
    let mut rgb = vec![255u8; (size.0 * size.1 * 3) as usize];
    let text = font_available();
    draw(
        BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(),
        rows,
        text,
    )?;
    let img = image::RgbImage::from_raw(size.0, size.1, rgb).ok_or("PNG buffer size")?;
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::Backend;

    fn row(backend: Backend, n: usize, m: f64) -> BenchRow {
        BenchRow {
            backend,
            variant: "medium".into(),
            triangles: n,
            build_s: n as f64 * 1e-6,
            memory_bytes: 0,
            camera_mrays: m,
            camera_batch_mrays: m,
            random_mrays: m / 4.0,
            random_batch_mrays: m / 4.0,
            shadow_mrays: m / 3.0,
            shadow_batch_mrays: m / 3.0,
            hit_fractions: [0.5; 3],
        }
    }

    #[test]
    fn svg_has_a_line_per_series_and_png_decodes() {
        let rows: Vec<BenchRow> = [10_000, 100_000, 1_000_000]
            .iter()
            .flat_map(|&n| [row(Backend::Embree, n, 8.0), row(Backend::Obvhs, n, 2.0)])
            .collect();
        let s = svg(&rows, (900, 400)).unwrap();
        // Both configurations' colours, and a line per series at least (the grid and the
        // cross markers are polylines too).
        assert!(s.matches("<polyline").count() >= 8, "{s}");
        assert!(s.contains("#1F77B4") && s.contains("#D62728"), "{s}");
        if font_available() {
            assert!(s.contains("obvhs medium") && s.contains("Mrays/s"));
        }
        let p = png(&rows, (450, 200)).unwrap();
        let img = image::load_from_memory(&p).unwrap();
        assert_eq!((img.width(), img.height()), (450, 200));
    }
}
