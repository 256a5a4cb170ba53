//! A font for plot text, found at run time: plotters draws text through ab_glyph from font bytes,
//! so no system font library is needed, only a TrueType file. `LUMIERE_FONT` names one (or `none`
//! for plots without text); otherwise the usual places of Debian's fonts-dejavu-core and a few
//! other distributions' are tried. Without a font, plots and the contact sheet are drawn without
//! text rather than failing.

use plotters::style::{register_font, FontStyle};
use std::path::Path;
use std::sync::OnceLock;

/// Font files tried in order when `LUMIERE_FONT` is unset.
const CANDIDATES: [&str; 5] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
];

/// The family name plot code asks for.
pub const FAMILY: &str = "sans-serif";

/// Whether a font is registered for [`FAMILY`] (looked for once per process).
pub fn available() -> bool {
    static FOUND: OnceLock<bool> = OnceLock::new();
    *FOUND.get_or_init(|| match std::env::var_os("LUMIERE_FONT") {
        Some(v) if v == "none" => false,
        Some(v) => register(Path::new(&v)),
        None => CANDIDATES.iter().any(|p| register(Path::new(p))),
    })
}

fn register(path: &Path) -> bool {
    let Ok(bytes) = std::fs::read(path) else {
        return false;
    };
    // Registered fonts live for the whole process (plotters keeps `&'static` bytes): one leak
    // of one file, once.
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    register_font(FAMILY, FontStyle::Normal, bytes).is_ok()
}
