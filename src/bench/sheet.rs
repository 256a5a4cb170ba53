//! `equal-time.png`: a contact sheet of each estimator's image at one time budget, tone-mapped to
//! sRGB, with the estimator, N, relMSE and seconds written under each tile. Tiles wider than
//! [`MAX_TILE`] are shrunk by an integer box filter (stated in the label) so the PNG stays small.

use super::{font, BenchError};
use crate::film::{tonemap, Image};
use crate::fsutil::write_atomic;
use plotters::prelude::*;
use std::path::Path;

/// Largest tile edge in pixels.
pub const MAX_TILE: u32 = 192;
/// Smallest cell width, so the labels fit (images narrower than this are enlarged).
pub const MIN_CELL: u32 = 184;
/// Tiles per row.
pub const COLUMNS: u32 = 4;
/// Height of the label strip under each tile.
pub const LABEL_HEIGHT: u32 = 40;
/// Gap between tiles.
const GAP: u32 = 4;
/// Background of the sheet.
const BACKGROUND: u8 = 40;

/// One tile of the sheet.
pub struct Tile<'a> {
    pub image: &'a Image,
    /// First line under the tile (estimator and N).
    pub title: String,
    /// Second line (error and time).
    pub detail: String,
}

/// The integer shrink factor for an image of `w × h`.
pub fn shrink_factor(w: u32, h: u32) -> u32 {
    w.max(h).div_ceil(MAX_TILE).max(1)
}

/// The integer (nearest-neighbour) enlargement for an image of `w × h` smaller than a cell.
pub fn grow_factor(w: u32, h: u32) -> u32 {
    if w.max(h) >= MAX_TILE {
        1
    } else {
        (MAX_TILE / w.max(h).max(1)).max(1)
    }
}

/// The sheet as RGB8 bytes and its size.
pub fn sheet_rgb(tiles: &[Tile], text: bool) -> Result<(Vec<u8>, u32, u32), String> {
    let Some(first) = tiles.first() else {
        return Err("no images for the contact sheet".into());
    };
    let (iw, ih) = (first.image.width, first.image.height);
    if tiles
        .iter()
        .any(|t| (t.image.width, t.image.height) != (iw, ih))
    {
        return Err("contact sheet images differ in size".into());
    }
    let k = shrink_factor(iw, ih);
    let g = grow_factor(iw, ih);
    let (tw, th) = ((iw / k).max(1), (ih / k).max(1));
    let cols = COLUMNS.min(tiles.len() as u32);
    let rows = (tiles.len() as u32).div_ceil(cols);
    let cell_w = (tw * g).max(MIN_CELL) + GAP;
    let cell_h = th * g + LABEL_HEIGHT + GAP;
    let (w, h) = (cols * cell_w + GAP, rows * cell_h + GAP);
    let mut buf = vec![BACKGROUND; w as usize * h as usize * 3];
    for (i, t) in tiles.iter().enumerate() {
        let (cx, cy) = (
            GAP + (i as u32 % cols) * cell_w,
            GAP + (i as u32 / cols) * cell_h,
        );
        let small = shrink(t.image, k, tw, th);
        let rgb = tonemap(&small, 0.0);
        for y in 0..th * g {
            for x in 0..tw * g {
                let from = (((y / g) * tw + x / g) * 3) as usize;
                let at = (((cy + y) * w + cx + x) * 3) as usize;
                buf[at..at + 3].copy_from_slice(&rgb[from..from + 3]);
            }
        }
    }
    if text {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let style = TextStyle::from((font::FAMILY, 14)).color(&WHITE);
        for (i, t) in tiles.iter().enumerate() {
            let (cx, cy) = (
                GAP + (i as u32 % cols) * cell_w,
                GAP + (i as u32 / cols) * cell_h,
            );
            let y = (cy + th * g + 4) as i32;
            root.draw_text(&t.title, &style, (cx as i32 + 2, y))
                .map_err(|e| e.to_string())?;
            root.draw_text(&t.detail, &style, (cx as i32 + 2, y + 17))
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok((buf, w, h))
}

/// Box-filters `im` by `k` into `tw × th`.
fn shrink(im: &Image, k: u32, tw: u32, th: u32) -> Image {
    if k == 1 {
        return im.clone();
    }
    let mut out = Image::new(tw, th);
    let norm = 1.0 / (k * k) as f32;
    for y in 0..th {
        for x in 0..tw {
            let mut sum = glam::Vec3::ZERO;
            for dy in 0..k {
                for dx in 0..k {
                    sum += im.get(x * k + dx, y * k + dy);
                }
            }
            out.set(x, y, sum * norm);
        }
    }
    out
}

/// Writes the sheet as a PNG.
pub fn write_sheet(path: &Path, tiles: &[Tile]) -> Result<(), BenchError> {
    let fail = |message: String| BenchError::Plot {
        what: path.display().to_string(),
        message,
    };
    let (rgb, w, h) = sheet_rgb(tiles, font::available()).map_err(fail)?;
    let png = super::plot::png_bytes(&rgb, w, h).map_err(fail)?;
    write_atomic(path, &png).map_err(|e| BenchError::io(path, e.source))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn tiles_land_in_their_cells_shrunk() {
        let white = Image::from_data(400, 200, vec![Vec3::ONE; 80_000]).unwrap();
        let black = Image::new(400, 200);
        let tile = |im| Tile {
            image: im,
            title: "a".into(),
            detail: "b".into(),
        };
        let tiles = [tile(&white), tile(&black), tile(&white)];
        let (buf, w, h) = sheet_rgb(&tiles, false).unwrap();
        assert_eq!(shrink_factor(400, 200), 3);
        let (tw, th) = (133, 66);
        let cell = MIN_CELL + GAP;
        assert_eq!((w, h), (3 * cell + GAP, th + LABEL_HEIGHT + 2 * GAP));
        let px = |x: u32, y: u32| buf[((y * w + x) * 3) as usize];
        assert_eq!(px(GAP + 10, GAP + 10), 255);
        assert_eq!(px(GAP + tw + 10, GAP + 10), BACKGROUND);
        assert_eq!(px(GAP + cell + 10, GAP + 10), 0);
        assert_eq!(px(GAP + 2 * cell + 10, GAP + 10), 255);
        assert_eq!(px(1, 1), BACKGROUND);
        // A small image is enlarged by a whole factor: 16 px becomes 16 × 12 = 192.
        let small = Image::from_data(16, 16, vec![Vec3::ONE; 256]).unwrap();
        let (buf, w, h) = sheet_rgb(&[tile(&small)], false).unwrap();
        assert_eq!(
            (w, h),
            (MAX_TILE + 2 * GAP, MAX_TILE + LABEL_HEIGHT + 2 * GAP)
        );
        assert_eq!(
            buf[(((GAP + MAX_TILE - 1) * w + GAP + MAX_TILE - 1) * 3) as usize],
            255
        );
        let other = Image::new(10, 10);
        assert!(sheet_rgb(&[tile(&white), tile(&other)], false).is_err());
    }
}
