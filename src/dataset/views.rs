//! The files of each view: where its image and its layers go inside the output directory, the
//! checks that no two views write one file, which part of the list to render (`A..B`) and
//! whether a view is already complete. Every file is written atomically (a temporary file renamed
//! over the target), so a file that exists is complete.

#![forbid(unsafe_code)]

use super::transforms::View;
use super::{DatasetError, Location};
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Component, Path, PathBuf};

/// Image formats a view's `file_path` may name.
const IMAGE_EXTENSIONS: [&str; 3] = ["png", "exr", "pfm"];

/// Where one view's files go.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewFiles {
    /// Relative to the output directory, as written into the output's `transforms.json`.
    pub rgb: String,
    pub layers: Option<String>,
}

impl ViewFiles {
    /// Whether every file of the view exists under `dir`.
    pub fn complete(&self, dir: &Path) -> bool {
        dir.join(&self.rgb).is_file() && self.layers.as_ref().is_none_or(|l| dir.join(l).is_file())
    }
}

/// The files of every view: `file_path` with `extension` added when it has none (a leading `./`
/// is kept, as the NeRF synthetic files write it), and beside it `NAME.layers.exr` when layers
/// are written. Refuses absolute paths, `..`, unknown extensions and two views that would write
/// one file.
pub fn view_files(
    source: &Path,
    views: &[View],
    extension: &str,
    layers: bool,
) -> Result<Vec<ViewFiles>, DatasetError> {
    let err = |i: usize, reason: String| DatasetError::Field {
        at: Location {
            path: source.to_path_buf(),
            frame: Some(i),
            field: "file_path".into(),
        },
        reason,
    };
    let mut seen: HashMap<PathBuf, usize> = HashMap::new();
    let mut out = Vec::with_capacity(views.len());
    for (i, v) in views.iter().enumerate() {
        let p = Path::new(&v.file_path);
        if p.components()
            .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
        {
            return Err(err(i, format!("{:?} must be a relative path inside the output directory (no '..', not absolute)", v.file_path)));
        }
        let ext = p
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let rgb = match ext.as_deref() {
            Some(e) if IMAGE_EXTENSIONS.contains(&e) => v.file_path.clone(),
            None => format!("{}.{extension}", v.file_path),
            // "r_0.5" or "view.v2": a dot that is not a format; keep the name whole.
            Some(_) => format!("{}.{extension}", v.file_path),
        };
        let stem = Path::new(&rgb).with_extension("");
        let layers = layers.then(|| format!("{}.layers.exr", stem.to_string_lossy()));
        for f in std::iter::once(&rgb).chain(layers.as_ref()) {
            let key: PathBuf = Path::new(f)
                .components()
                .filter(|c| *c != Component::CurDir)
                .collect();
            if let Some(j) = seen.insert(key, i) {
                return Err(err(
                    i,
                    format!(
                        "{:?} writes {f}, as frame {j} does: every view needs its own output path",
                        v.file_path
                    ),
                ));
            }
        }
        out.push(ViewFiles { rgb, layers });
    }
    Ok(out)
}

/// `--frames A..B` (or `A..`, `..B`, `K`) against `n` views: the indices to render.
pub fn parse_frames(s: &str, n: usize) -> Result<Range<usize>, String> {
    let bad =
        || format!("--frames {s:?}: expected A..B (views A to B-1, counted from 0), A.., ..B or K");
    let num = |t: &str| t.trim().parse::<usize>().map_err(|_| bad());
    let r = match s.split_once("..") {
        Some((a, b)) => {
            let a = if a.trim().is_empty() { 0 } else { num(a)? };
            let b = if b.trim().is_empty() { n } else { num(b)? };
            a..b
        }
        None => {
            let k = num(s)?;
            k..k + 1
        }
    };
    if r.start >= r.end || r.end > n {
        return Err(format!("--frames {s:?}: the camera list has {n} views (0..{n}); {}..{} is empty or past its end", r.start, r.end));
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_ranges() {
        assert_eq!(parse_frames("2..5", 10), Ok(2..5));
        assert_eq!(parse_frames("7..", 10), Ok(7..10));
        assert_eq!(parse_frames("..3", 10), Ok(0..3));
        assert_eq!(parse_frames("4", 10), Ok(4..5));
        for bad in ["5..5", "3..11", "10", "a..b", "-1..2", ""] {
            assert!(parse_frames(bad, 10).is_err(), "{bad}");
        }
    }
}
