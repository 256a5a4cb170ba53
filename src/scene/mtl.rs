//! A small MTL reader for the statements the renderer uses: `newmtl`, `Kd`, `Ks`, `Ke`, `Ns`.
//!
//! `tobj` 4.0.5 parses MTL too, but it panics on a colour with fewer than three values (`Kd 0.5`)
//! and reports no line numbers, so materials are read here and handed to `tobj` by name only.
//! A colour is `r g b` or a single grey value; `spectral` and `xyz` colours are rejected. Other
//! statements (`Ka`, `Ni`, `d`, `illum`, ...) are ignored; texture maps are ignored with a warning.

use std::path::Path;

use glam::Vec3;

use super::material::Material;
use super::SceneError;

/// MTL statements that are valid but carry nothing this renderer uses: skipped silently.
/// Anything else (not a texture either) is skipped with a warning.
const KNOWN_UNUSED: &[&str] = &[
    "ka",
    "ni",
    "d",
    "tr",
    "tf",
    "illum",
    "sharpness",
    "pr",
    "pm",
    "ps",
    "pc",
    "pcr",
    "aniso",
    "anisor",
    "norm",
    "decal",
];

/// The materials of one MTL file, in file order, and what was worth a warning.
#[derive(Debug, Default)]
pub(crate) struct MtlFile {
    pub materials: Vec<Material>,
    pub warnings: Vec<String>,
}

/// Parses the text of an MTL file; `path` is only used in messages.
pub(crate) fn parse_mtl(text: &str, path: &Path) -> Result<MtlFile, SceneError> {
    let mut out = MtlFile::default();
    let mut current: Option<Material> = None;
    let mut textures: Vec<String> = Vec::new();
    let mut unknown: Vec<String> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let err = |message: String| SceneError::Obj {
            path: path.to_path_buf(),
            line: Some(line_no),
            message,
        };
        let line = raw.trim();
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        if key.starts_with('#') {
            continue;
        }
        if key == "newmtl" {
            let name = line[key.len()..].trim();
            if name.is_empty() {
                return Err(err("newmtl without a material name".into()));
            }
            if let Some(m) = current.take() {
                out.materials.push(m);
            }
            if out.materials.iter().any(|m| m.name == name) {
                out.warnings.push(format!(
                    "{}:{line_no}: material {name:?} is defined twice; the last definition is used",
                    path.display()
                ));
            }
            current = Some(Material::new(name));
            continue;
        }
        let lower = key.to_ascii_lowercase();
        if lower.starts_with("map_") || lower == "bump" || lower == "disp" || lower == "refl" {
            if !textures.contains(&key.to_string()) {
                textures.push(key.to_string());
            }
            continue;
        }
        let target = match lower.as_str() {
            "kd" | "ks" | "ke" | "ns" => lower,
            k if KNOWN_UNUSED.contains(&k) => continue,
            _ => {
                let first = format!("{key:?} (line {line_no})");
                if !unknown.iter().any(|u| u.starts_with(&format!("{key:?} "))) {
                    unknown.push(first);
                }
                continue;
            }
        };
        let Some(m) = current.as_mut() else {
            out.warnings.push(format!(
                "{}:{line_no}: {key} before any newmtl; ignored",
                path.display()
            ));
            continue;
        };
        let values: Vec<&str> = words.collect();
        if target == "ns" {
            let [v] = values[..] else {
                return Err(err(format!(
                    "Ns needs one number, found {:?}",
                    values.join(" ")
                )));
            };
            let ns = parse_number(v).map_err(|e| err(format!("Ns: {e}")))?;
            m.ns = if ns < 0.0 {
                out.warnings.push(format!(
                    "{}:{line_no}: material {:?}: negative Ns {ns} set to 0",
                    path.display(),
                    m.name
                ));
                0.0
            } else {
                ns
            };
            continue;
        }
        let mut colour = parse_colour(&values).map_err(|e| err(format!("{key}: {e}")))?;
        if colour.min_element() < 0.0 {
            out.warnings.push(format!(
                "{}:{line_no}: material {:?}: negative {key} components set to 0",
                path.display(),
                m.name
            ));
            colour = colour.max(Vec3::ZERO);
        }
        match target.as_str() {
            "kd" => m.kd = colour,
            "ks" => m.ks = colour,
            _ => m.ke = colour,
        }
    }
    if let Some(m) = current.take() {
        out.materials.push(m);
    }
    if !unknown.is_empty() {
        out.warnings.push(format!(
            "{}: unknown statement(s) skipped: {}",
            path.display(),
            unknown.join(", ")
        ));
    }
    if !textures.is_empty() {
        out.warnings.push(format!(
            "{}: texture maps are not supported and were ignored ({})",
            path.display(),
            textures.join(", ")
        ));
    }
    Ok(out)
}

/// A finite number.
fn parse_number(word: &str) -> Result<f32, String> {
    match word.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{word:?} is not a finite number")),
        Err(_) => Err(format!("{word:?} is not a number")),
    }
}

/// `r g b` or a single grey value.
fn parse_colour(values: &[&str]) -> Result<Vec3, String> {
    match values {
        [first, ..] if *first == "spectral" || *first == "xyz" => {
            Err(format!("{first} colours are not supported; give r g b"))
        }
        [v] => Ok(Vec3::splat(parse_number(v)?)),
        [r, g, b] => Ok(Vec3::new(
            parse_number(r)?,
            parse_number(g)?,
            parse_number(b)?,
        )),
        _ => Err(format!(
            "expected r g b or a single value, found {:?}",
            values.join(" ")
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<MtlFile, SceneError> {
        parse_mtl(text, Path::new("t.mtl"))
    }

    #[test]
    fn reads_kd_ks_ns_and_ke_in_both_forms() {
        let f = parse(
            "# c\nnewmtl a\nKd 0.1 0.2 0.3\nKs 0.4\nNs 20\nKe 5\n\nnewmtl b light\nKe 17 12 4\nillum 2\n",
        )
        .unwrap();
        assert_eq!(f.materials.len(), 2);
        let a = &f.materials[0];
        assert_eq!(a.kd, Vec3::new(0.1, 0.2, 0.3));
        assert_eq!(a.ks, Vec3::splat(0.4));
        assert_eq!(a.ns, 20.0);
        assert_eq!(a.ke, Vec3::splat(5.0));
        assert_eq!(f.materials[1].name, "b light");
        assert_eq!(f.materials[1].ke, Vec3::new(17.0, 12.0, 4.0));
        assert!(f.warnings.is_empty(), "{:?}", f.warnings);
    }

    #[test]
    fn bad_colour_names_the_line() {
        let e = parse("newmtl a\nKd 0.1 0.2\n").unwrap_err();
        match e {
            SceneError::Obj { line, message, .. } => {
                assert_eq!(line, Some(2));
                assert!(message.contains("Kd"), "{message}");
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(matches!(
            parse("newmtl a\nKe 1 x 2\n"),
            Err(SceneError::Obj { line: Some(2), .. })
        ));
        assert!(matches!(
            parse("newmtl a\nKd nan 0 0\n"),
            Err(SceneError::Obj { line: Some(2), .. })
        ));
        assert!(matches!(
            parse("newmtl\n"),
            Err(SceneError::Obj { line: Some(1), .. })
        ));
    }

    #[test]
    fn negative_values_and_textures_warn() {
        let f = parse("newmtl a\nKd -1 0.5 0.5\nmap_Kd tex.png\n").unwrap();
        assert_eq!(f.materials[0].kd, Vec3::new(0.0, 0.5, 0.5));
        assert_eq!(f.warnings.len(), 2, "{:?}", f.warnings);
    }
}
