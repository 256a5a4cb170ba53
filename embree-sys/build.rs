//! Finds Debian's Embree (3 or 4), generates bindings from its headers and compiles the C shim.
//!
//! Search order, first match wins:
//! 1. `EMBREE_DIR`: `$EMBREE_DIR/include/embree{4,3}/rtcore.h` and `$EMBREE_DIR/lib` (or `lib64`);
//! 2. pkg-config: `embree4`, then `embree3`;
//! 3. the system include paths: `/usr/include/embree4`, then `/usr/include/embree3`
//!    (Debian bookworm ships 3.13.5 there without a pkg-config file; trixie ships 4.x).
//!
//! Exports to dependents (`links = "embree"`): `DEP_EMBREE_VERSION` (e.g. `3.13.5`),
//! `DEP_EMBREE_MAJOR`, `DEP_EMBREE_INCLUDE` and `DEP_EMBREE_LIB`.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};

/// What the search found.
struct Embree {
    /// Directory that holds `embree3/` or `embree4/`.
    include: PathBuf,
    /// Directory that holds the shared library, when it is not on the linker's default path.
    lib: Option<PathBuf>,
    major: u32,
    /// Where the finding came from, for the log.
    source: String,
}

const SYSTEM_INCLUDES: [&str; 2] = ["/usr/include", "/usr/local/include"];

fn env_var(name: &str) -> Option<String> {
    println!("cargo:rerun-if-env-changed={name}");
    let v = env::var(name).ok().filter(|s| !s.is_empty());
    println!("embree-sys: {name}={}", v.as_deref().unwrap_or("(unset)"));
    v
}

/// The newest major whose `rtcore.h` is under `include`.
fn major_under(include: &Path) -> Option<u32> {
    [4, 3]
        .into_iter()
        .find(|m| include.join(format!("embree{m}/rtcore.h")).is_file())
}

fn from_embree_dir(dir: &Path) -> Result<Embree, String> {
    let include = dir.join("include");
    let major = major_under(&include).ok_or_else(|| {
        format!(
            "EMBREE_DIR={} has neither include/embree4/rtcore.h nor include/embree3/rtcore.h",
            dir.display()
        )
    })?;
    let lib = ["lib", "lib64"]
        .iter()
        .map(|l| dir.join(l))
        .find(|p| p.is_dir())
        .ok_or_else(|| format!("EMBREE_DIR={} has no lib/ directory", dir.display()))?;
    Ok(Embree {
        include,
        lib: Some(lib),
        major,
        source: format!("EMBREE_DIR={}", dir.display()),
    })
}

fn from_pkg_config() -> Option<Embree> {
    for (name, major) in [("embree4", 4), ("embree3", 3)] {
        match pkg_config::Config::new()
            .cargo_metadata(false)
            .env_metadata(true)
            .probe(name)
        {
            Ok(lib) => {
                let include = lib
                    .include_paths
                    .iter()
                    .find(|p| p.join(format!("embree{major}/rtcore.h")).is_file())
                    .cloned()
                    .or_else(|| {
                        SYSTEM_INCLUDES
                            .iter()
                            .map(PathBuf::from)
                            .find(|p| p.join(format!("embree{major}/rtcore.h")).is_file())
                    })?;
                return Some(Embree {
                    include,
                    lib: lib.link_paths.first().cloned(),
                    major,
                    source: format!("pkg-config {name} {}", lib.version),
                });
            }
            Err(e) => println!("embree-sys: pkg-config {name}: not found ({e})"),
        }
    }
    None
}

fn from_system() -> Option<Embree> {
    SYSTEM_INCLUDES.iter().find_map(|inc| {
        let include = PathBuf::from(inc);
        major_under(&include).map(|major| Embree {
            source: format!("system headers {inc}/embree{major}"),
            include,
            lib: None,
            major,
        })
    })
}

/// Reads `RTC_VERSION_STRING` from `rtcore_config.h`.
fn header_version(e: &Embree) -> Result<String, String> {
    let path = e.include.join(format!("embree{}/rtcore_config.h", e.major));
    let text = fs::read_to_string(&path)
        .map_err(|err| format!("cannot read {}: {err}", path.display()))?;
    text.lines()
        .find_map(|l| {
            let rest = l.trim().strip_prefix("#define RTC_VERSION_STRING")?;
            Some(rest.trim().trim_matches('"').to_string())
        })
        .ok_or_else(|| format!("{} defines no RTC_VERSION_STRING", path.display()))
}

fn fail(reason: &str) -> ! {
    eprintln!(
        "\nerror: embree-sys could not find a usable Intel Embree (3.x or 4.x).\n\
         reason: {reason}\n\
         On Debian or Ubuntu install it with:\n    \
             apt-get install libembree-dev libclang-dev\n\
         or point EMBREE_DIR at a directory holding include/embree4 (or include/embree3) and lib/.\n"
    );
    std::process::exit(1);
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=shim.c");
    println!("cargo:rerun-if-changed=shim.h");

    let embree = match env_var("EMBREE_DIR") {
        Some(dir) => from_embree_dir(Path::new(&dir)).unwrap_or_else(|e| fail(&e)),
        None => from_pkg_config().or_else(from_system).unwrap_or_else(|| {
            fail("no embree4 or embree3 headers on pkg-config or the system paths")
        }),
    };
    let version = header_version(&embree).unwrap_or_else(|e| fail(&e));
    println!(
        "embree-sys: using Embree {version} from {} (include {}, lib {})",
        embree.source,
        embree.include.display(),
        embree
            .lib
            .as_deref()
            .map_or("the linker's default path".into(), |p| p
                .display()
                .to_string())
    );

    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let major = embree.major;
    // Written only when it changes: bindgen marks it rerun-if-changed, so a fresh mtime on every
    // run would rebuild this crate (and everything above it) on every cargo invocation.
    let include_h = out.join("embree_include.h");
    let include_text = format!("#include <embree{major}/rtcore.h>\n");
    if fs::read_to_string(&include_h).ok().as_deref() != Some(include_text.as_str()) {
        fs::write(&include_h, include_text)
            .unwrap_or_else(|e| fail(&format!("cannot write to OUT_DIR: {e}")));
    }

    // The shim: Embree's inline helpers, compiled against the headers just found.
    cc::Build::new()
        .file("shim.c")
        .include(&out)
        .include(&embree.include)
        .warnings(true)
        .compile("lumiere_embree_shim");

    let bindings = bindgen::Builder::default()
        .header("shim.h")
        .clang_arg(format!("-I{}", out.display()))
        .clang_arg(format!("-I{}", embree.include.display()))
        .allowlist_function("rtc.*")
        .allowlist_function("lumiere_rtc.*")
        .allowlist_type("RTC.*")
        .allowlist_var("RTC_.*")
        .allowlist_var("LUMIERE_.*")
        .default_enum_style(bindgen::EnumVariation::NewType {
            is_bitfield: false,
            is_global: false,
        })
        .bitfield_enum("RTCSceneFlags")
        .bitfield_enum("RTCBuildFlags")
        .bitfield_enum("RTCIntersectContextFlags")
        .bitfield_enum("RTCRayQueryFlags")
        .bitfield_enum("RTCFeatureFlags")
        .derive_default(true)
        .derive_debug(true)
        .layout_tests(true)
        .generate_comments(false)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        .generate()
        .unwrap_or_else(|e| {
            fail(&format!(
                "bindgen failed on the Embree {version} headers: {e}"
            ))
        });
    bindings
        .write_to_file(out.join("bindings.rs"))
        .unwrap_or_else(|e| fail(&format!("cannot write bindings: {e}")));

    if let Some(lib) = &embree.lib {
        println!("cargo:rustc-link-search=native={}", lib.display());
        println!("cargo:lib={}", lib.display());
    }
    println!("cargo:rustc-link-lib=dylib=embree{major}");
    // For this crate's own targets (its examples use the Embree 4 call forms under this cfg); the
    // lumiere crate sets its own `embree4` cfg from `DEP_EMBREE_VERSION`.
    println!("cargo::rustc-check-cfg=cfg(embree4)");
    if major >= 4 {
        println!("cargo:rustc-cfg=embree4");
    }
    println!("cargo:rustc-env=EMBREE_SYS_VERSION={version}");
    println!("cargo:version={version}");
    println!("cargo:major={major}");
    println!("cargo:include={}", embree.include.display());
}
