//! Many views of one scene in one process, for multi-view datasets (NeRF, Gaussian splatting):
//! camera lists read from a nerfstudio / instant-ngp `transforms.json` ([`transforms`]) or from
//! the `[[camera]]` tables of a `.toml` file ([`toml_cameras`]), or made as an orbit around the
//! scene ([`orbit`]); first-hit layers beside each image ([`layers`], [`exr_layers`]); and the
//! views' output paths and completeness checks ([`views`]). The scene and its BVH are built
//! once by the caller and every view renders from them.

#![forbid(unsafe_code)]

pub mod exr_layers;
pub mod layers;
pub mod orbit;
pub mod toml_cameras;
pub mod transforms;
pub mod views;

pub use layers::{LayerFilm, LayerKind, LayerNeeds, LayerTile, ALL_LAYERS};
pub use transforms::{CameraList, Intrinsics, View};

use std::fmt;
use std::path::PathBuf;

/// Where in a camera file a problem is: the file, the frame (0-based, as listed) and the field.
#[derive(Clone, Debug, PartialEq)]
pub struct Location {
    pub path: PathBuf,
    pub frame: Option<usize>,
    pub field: String,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(i) = self.frame {
            write!(f, ": frame {i}")?;
        }
        if !self.field.is_empty() {
            write!(f, ": {}", self.field)?;
        }
        Ok(())
    }
}

/// Why a camera list could not be read or a view's files written.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("{at}: {reason}")]
    Field { at: Location, reason: String },
    #[error("reading {path}: {reason}")]
    Read { path: PathBuf, reason: String },
    #[error("writing {path}: {reason}")]
    Write { path: PathBuf, reason: String },
}
