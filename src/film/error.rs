//! Errors of the film module. Every error that concerns a file names it.

use std::path::PathBuf;

/// What can go wrong while accumulating, encoding, writing or reading images.
#[derive(Debug, thiserror::Error)]
pub enum FilmError {
    /// The file's extension is not one we can write or read.
    #[error("{path}: unsupported image extension {ext:?} (supported: {supported})")]
    UnsupportedExtension {
        /// The offending file.
        path: PathBuf,
        /// Its extension, empty when it has none.
        ext: String,
        /// The supported extensions, comma-separated.
        supported: String,
    },
    /// An operating-system error while creating, writing, renaming or reading a file.
    #[error("{path}: {action}: {source}")]
    Io {
        /// The file the operation was about (the target, not the temporary file).
        path: PathBuf,
        /// What was being done, e.g. "creating temporary file".
        action: &'static str,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The `image` crate failed to encode or decode a PNG or EXR.
    #[error("{path}: {action}: {source}")]
    Codec {
        /// The file being written or read.
        path: PathBuf,
        /// "encoding PNG", "decoding EXR", ...
        action: &'static str,
        /// The underlying error.
        #[source]
        source: ::image::ImageError,
    },
    /// A PFM file does not follow the format.
    #[error("{path}: invalid PFM file: {reason}")]
    Pfm {
        /// The file being read.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// An image's pixel buffer does not hold `width × height` pixels.
    #[error("image data holds {len} pixels, but {width}x{height} needs {expected}")]
    DataLength {
        /// Declared width.
        width: u32,
        /// Declared height.
        height: u32,
        /// `width × height`.
        expected: u64,
        /// Pixels actually present.
        len: usize,
    },
    /// Two films (or a film and raw buffers) of different sizes were combined.
    #[error("film size mismatch: {a_width}x{a_height} vs {b_width}x{b_height}")]
    SizeMismatch {
        /// Width of the film being added to.
        a_width: u32,
        /// Height of the film being added to.
        a_height: u32,
        /// Width of the other film.
        b_width: u32,
        /// Height of the other film.
        b_height: u32,
    },
}
