//! The first-hit layers as one multi-layer OpenEXR file (channels named `layer.X` in one part,
//! the convention compositors read as layers): floats as 32-bit float channels, ids as 32-bit
//! unsigned channels, run-length encoded scan lines in increasing order, so that one image always
//! gives the same bytes. Written atomically (`crate::fsutil`).

#![forbid(unsafe_code)]

use super::layers::{LayerFilm, LayerKind};
use super::DatasetError;
use exr::prelude::*;
use std::path::Path;

/// The samples of one channel.
#[derive(Clone, Debug, PartialEq)]
pub enum ChannelData {
    F32(Vec<f32>),
    U32(Vec<u32>),
}

/// The channels of `layers`, in `LayerKind::channels` order, each over the image's pixels
/// (row 0 at the top).
pub fn layer_channels(film: &LayerFilm, layers: &[LayerKind]) -> Vec<(&'static str, ChannelData)> {
    let px = film.pixels();
    let f = |g: &dyn Fn(&super::layers::PixelLayers) -> f32| {
        ChannelData::F32(px.iter().map(g).collect())
    };
    let u = |g: &dyn Fn(&super::layers::PixelLayers) -> u32| {
        ChannelData::U32(px.iter().map(g).collect())
    };
    let mut out = Vec::new();
    for &l in layers {
        let names = l.channels();
        let data: Vec<ChannelData> = match l {
            LayerKind::Depth => vec![f(&|p| p.depth)],
            LayerKind::Distance => vec![f(&|p| p.distance)],
            LayerKind::Normal => vec![
                f(&|p| p.mean_normal().x),
                f(&|p| p.mean_normal().y),
                f(&|p| p.mean_normal().z),
                f(&|p| p.normal.x),
                f(&|p| p.normal.y),
                f(&|p| p.normal.z),
            ],
            LayerKind::Albedo => vec![
                f(&|p| p.mean_albedo().x),
                f(&|p| p.mean_albedo().y),
                f(&|p| p.mean_albedo().z),
            ],
            LayerKind::Position => vec![
                f(&|p| p.position.x),
                f(&|p| p.position.y),
                f(&|p| p.position.z),
            ],
            LayerKind::PrimId => vec![u(&|p| p.prim)],
            LayerKind::InstanceId => vec![u(&|p| p.inst)],
            LayerKind::MaterialId => vec![u(&|p| p.material)],
            LayerKind::Alpha => vec![f(&|p| p.alpha())],
        };
        out.extend(names.iter().copied().zip(data));
    }
    out
}

/// Writes `layers` of `film` to `path` (an `.exr`), atomically.
pub fn write_layers(
    path: &Path,
    film: &LayerFilm,
    layers: &[LayerKind],
) -> std::result::Result<(), DatasetError> {
    let err = |reason: String| DatasetError::Write {
        path: path.to_path_buf(),
        reason,
    };
    let channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = layer_channels(film, layers)
        .into_iter()
        .map(|(name, data)| {
            let samples = match data {
                ChannelData::F32(v) => FlatSamples::F32(v),
                ChannelData::U32(v) => FlatSamples::U32(v),
            };
            AnyChannel::new(name, samples)
        })
        .collect();
    let size = (film.width() as usize, film.height() as usize);
    let layer = Layer::new(
        size,
        LayerAttributes::default(),
        // Scan lines in increasing order: the same image gives the same bytes (tiles in
        // unspecified order are written as the compressing threads finish them).
        Encoding {
            compression: Compression::RLE,
            blocks: Blocks::ScanLines,
            line_order: LineOrder::Increasing,
        },
        AnyChannels::sort(channels),
    );
    let mut bytes = std::io::Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut bytes)
        .map_err(|e| err(format!("encoding EXR: {e}")))?;
    crate::fsutil::write_atomic(path, bytes.get_ref())
        .map_err(|e| err(format!("{}: {}", e.step.action(), e.source)))
}

/// Reads every channel of the first part of an EXR file, by name, with its sample type kept.
pub fn read_channels(path: &Path) -> std::result::Result<Vec<(String, ChannelData)>, DatasetError> {
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| DatasetError::Read {
            path: path.to_path_buf(),
            reason: format!("decoding EXR: {e}"),
        })?;
    Ok(image
        .layer_data
        .channel_data
        .list
        .into_iter()
        .map(|c| {
            let data = match c.sample_data {
                FlatSamples::U32(v) => ChannelData::U32(v),
                other => ChannelData::F32(other.values_as_f32().collect()),
            };
            (c.name.to_string(), data)
        })
        .collect())
}
