pub fn version() -> &'static str { env!("LUMIERE_EMBREE_VERSION") }
