//! Reads the Embree version that `embree-sys` found (`DEP_EMBREE_VERSION`, from its `links`
//! metadata) and sets the declared cfg `embree4` when the bindings are for Embree 4, so the wrapper
//! in `src/embree/` picks the matching call forms.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(embree4)");
    println!("cargo:rerun-if-env-changed=DEP_EMBREE_VERSION");
    let version = std::env::var("DEP_EMBREE_VERSION").unwrap_or_default();
    let major: u32 = version
        .split('.')
        .next()
        .and_then(|m| m.parse().ok())
        .unwrap_or(3);
    if major >= 4 {
        println!("cargo:rustc-cfg=embree4");
    }
    println!("cargo:rustc-env=LUMIERE_EMBREE_VERSION={version}");
}
