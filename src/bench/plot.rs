//! `error-vs-time.svg` / `.png`: relMSE against seconds, log-log, one line per estimator through
//! the means over seeds, a translucent band from the smallest to the largest relMSE of each rung,
//! and the target as a grey line. Drawn with plotters: SVG as text, PNG into an RGB buffer that
//! the `image` crate encodes. Without a font ([`super::font`]) the plot has no text.

use super::summary::Curve;
use super::{font, BenchError};
use crate::fsutil::write_atomic;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Plot size in pixels (SVG user units).
pub const PLOT_SIZE: (u32, u32) = (960, 640);

/// Line colours, one per estimator in order (Okabe–Ito's colour-blind-safe set, then two more).
pub const COLOURS: [RGBColor; 10] = [
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(204, 121, 167),
    RGBColor(240, 228, 66),
    RGBColor(128, 128, 128),
    RGBColor(120, 60, 20),
];

/// Smallest relMSE drawn: an exact image (relMSE 0) sits on the axis instead of at -∞.
const FLOOR: f64 = 1e-12;

/// A tick label for seconds: as many decimals as the value needs, no float noise.
pub fn seconds_label(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let decimals = (-v.log10()).ceil().max(0.0) as usize;
    let s = format!("{v:.*}", decimals + 1);
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    s.to_string()
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Draws the plot onto `root`; `text` = captions, tick labels and legend.
pub fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    curves: &[Curve],
    target: f64,
    title: &str,
    text: bool,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let pts = curves.iter().flat_map(|c| c.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for p in pts {
        x0 = x0.min(p.seconds);
        x1 = x1.max(p.seconds);
        y0 = y0.min(p.relmse_min.max(FLOOR));
        y1 = y1.max(p.relmse_max.max(FLOOR));
    }
    y0 = y0.min(target);
    y1 = y1.max(target);
    if !(x0.is_finite() && x0 > 0.0) {
        (x0, x1) = (1e-3, 1.0);
    }
    if !y0.is_finite() {
        (y0, y1) = (1e-3, 1.0);
    }
    let (x0, x1, y0, y1) = (x0 / 1.5, x1 * 1.5, y0 / 2.0, y1 * 2.0);

    let mut builder = ChartBuilder::on(root);
    builder.margin(16);
    if text {
        builder
            .caption(title, (font::FAMILY, 22))
            .x_label_area_size(48)
            .y_label_area_size(80);
    } else {
        builder.x_label_area_size(4).y_label_area_size(4);
    }
    let mut chart = builder
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc("render time (s)")
            .y_desc("relMSE")
            .label_style((font::FAMILY, 15))
            .axis_desc_style((font::FAMILY, 17))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .x_label_formatter(&|v| seconds_label(*v));
    } else {
        mesh.x_labels(0)
            .y_labels(0)
            .disable_x_axis()
            .disable_y_axis();
    }
    mesh.draw().map_err(err)?;

    let grey = RGBColor(150, 150, 150);
    let target_line = chart
        .draw_series(LineSeries::new(
            [(x0, target), (x1, target)],
            grey.stroke_width(1),
        ))
        .map_err(err)?;
    if text {
        target_line
            .label(format!("target {target:.0e}"))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], grey));
    }
    for (i, c) in curves.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let mut band: Vec<(f64, f64)> = c
            .points
            .iter()
            .map(|p| (p.seconds, p.relmse_max.max(FLOOR)))
            .collect();
        band.extend(
            c.points
                .iter()
                .rev()
                .map(|p| (p.seconds, p.relmse_min.max(FLOOR))),
        );
        chart
            .draw_series(std::iter::once(Polygon::new(
                band,
                colour.mix(0.18).filled(),
            )))
            .map_err(err)?;
        for p in &c.points {
            // The spread of this rung as an error bar too, visible where bands overlap.
            chart
                .draw_series(std::iter::once(PathElement::new(
                    [
                        (p.seconds, p.relmse_min.max(FLOOR)),
                        (p.seconds, p.relmse_max.max(FLOOR)),
                    ],
                    colour.stroke_width(1),
                )))
                .map_err(err)?;
        }
        let line: Vec<(f64, f64)> = c
            .points
            .iter()
            .map(|p| (p.seconds, p.relmse.max(FLOOR)))
            .collect();
        let series = chart
            .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
            .map_err(err)?;
        if text {
            series.label(c.estimator.clone()).legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 24, y)], colour.stroke_width(2))
            });
        }
        chart
            .draw_series(line.into_iter().map(|q| Circle::new(q, 3, colour.filled())))
            .map_err(err)?;
    }
    if text {
        chart
            .configure_series_labels()
            .label_font((font::FAMILY, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)
}

fn plot_error(what: &Path, message: String) -> BenchError {
    BenchError::Plot {
        what: what.display().to_string(),
        message,
    }
}

/// The plot as SVG text.
pub fn svg_text(curves: &[Curve], target: f64, title: &str, text: bool) -> Result<String, String> {
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, PLOT_SIZE).into_drawing_area();
        draw(&root, curves, target, title, text)?;
    }
    Ok(s)
}

/// The plot as an RGB8 buffer of [`PLOT_SIZE`].
pub fn rgb_buffer(
    curves: &[Curve],
    target: f64,
    title: &str,
    text: bool,
) -> Result<Vec<u8>, String> {
    let (w, h) = PLOT_SIZE;
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root, curves, target, title, text)?;
    }
    Ok(buf)
}

/// Encodes an RGB8 buffer as PNG bytes.
pub fn png_bytes(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, String> {
    use image::ImageEncoder as _;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Best,
        image::codecs::png::FilterType::Adaptive,
    )
    .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
    .map_err(err)?;
    Ok(out)
}

/// Writes `error-vs-time.svg` and `error-vs-time.png` into `dir`.
pub fn write_plots(
    dir: &Path,
    curves: &[Curve],
    target: f64,
    title: &str,
) -> Result<(), BenchError> {
    let text = font::available();
    let svg = dir.join("error-vs-time.svg");
    let s = svg_text(curves, target, title, text).map_err(|m| plot_error(&svg, m))?;
    write_atomic(&svg, s.as_bytes()).map_err(|e| BenchError::io(&svg, e.source))?;
    let png = dir.join("error-vs-time.png");
    let buf = rgb_buffer(curves, target, title, text).map_err(|m| plot_error(&png, m))?;
    let bytes = png_bytes(&buf, PLOT_SIZE.0, PLOT_SIZE.1).map_err(|m| plot_error(&png, m))?;
    write_atomic(&png, &bytes).map_err(|e| BenchError::io(&png, e.source))
}

#[cfg(test)]
mod tests {
    use super::super::summary::CurvePoint;
    use super::*;

    fn curve(name: &str, scale: f64) -> Curve {
        Curve {
            estimator: name.into(),
            points: (0..4)
                .map(|i| {
                    let e = scale / 4f64.powi(i);
                    CurvePoint {
                        samples: 1 << (2 * i),
                        seconds: 0.01 * 4f64.powi(i),
                        relmse: e,
                        relmse_min: 0.8 * e,
                        relmse_max: 1.2 * e,
                        runs: 2,
                    }
                })
                .collect(),
        }
    }

    #[test]
    fn seconds_labels_are_short() {
        assert_eq!(seconds_label(0.001), "0.001");
        assert_eq!(seconds_label(0.0060000000001), "0.006");
        assert_eq!(seconds_label(0.25), "0.25");
        assert_eq!(seconds_label(20.0), "20");
        assert_eq!(seconds_label(1.5), "1.5");
    }

    #[test]
    fn draws_without_text_and_with_it_when_a_font_exists() {
        let cs = [curve("area", 0.1), curve("uniform", 3.0)];
        // Without a font: no <text>, but one polyline per estimator and the target.
        let s = svg_text(&cs, 0.01, "t", false).unwrap();
        assert!(
            s.starts_with("<svg") && !s.contains("<text"),
            "{}",
            &s[s.find("<text").unwrap_or(0)..][..300]
        );
        assert!(s.matches("<polyline").count() >= 3);
        let buf = rgb_buffer(&cs, 0.01, "t", false).unwrap();
        // Something other than the white background was drawn.
        assert!(buf.iter().filter(|&&b| b != 255).count() > 1000);
        // Area's line colour (Okabe–Ito black is the first) appears in the bitmap.
        assert!(buf.chunks(3).any(|p| p == [0, 0, 0]));
        if font::available() {
            let s = svg_text(&cs, 0.01, "title", true).unwrap();
            assert!(
                s.contains("\nuniform\n") && s.contains("\nrelMSE\n"),
                "labels missing"
            );
            rgb_buffer(&cs, 0.01, "title", true).unwrap();
        }
        let png = png_bytes(&buf, PLOT_SIZE.0, PLOT_SIZE.1).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
