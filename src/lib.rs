//! lumiere: a physically based renderer that traces rays with Intel Embree and measures how the
//! choice of integration method trades run time against error.

pub mod embree;
