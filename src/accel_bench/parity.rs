//! Parity of a backend with Embree on the same rays: for closest-hit rays, whether it returns
//! the same primitive (or both miss); for occlusion rays, the same answer. Disagreements are
//! sorted, not hidden:
//!
//! - **tie**: both hit, other primitives, the same `t` (within [`T_REL`] of the ray's scale): a
//!   ray through a shared edge or vertex, or overlapping triangles, where either is right;
//! - **grazing**: the ray meets a hit triangle within [`GRAZING_COS`] of its plane, or within
//!   [`EDGE_BARY`] of an edge, where the two triangle tests (Embree's and ours) round
//!   differently;
//! - **other**: anything else (none was seen on the committed measurements; one would be a bug).
//!
//! The first few of each are kept for the report.

#![forbid(unsafe_code)]

use crate::accel::Tracer;
use crate::geometry::{Hit, Ray};

/// Relative tolerance on `t` for a tie, of `max(t, |o| / |d|)` (as in `tests/accel_parity.rs`).
pub const T_REL: f32 = 1e-5;
/// `|cos|` between the ray and a hit triangle's normal below which the hit is grazing.
pub const GRAZING_COS: f32 = 1e-3;
/// Barycentric distance to an edge below which a hit is on the edge.
pub const EDGE_BARY: f32 = 1e-4;
/// Disagreements kept per class for the report.
pub const KEPT: usize = 8;

/// What [`parity`] found.
#[derive(Clone, Debug, Default)]
pub struct Parity {
    pub rays: usize,
    /// Same primitive (or both miss; the same answer for occlusion rays).
    pub same: usize,
    pub ties: usize,
    pub grazing: usize,
    pub other: usize,
    /// The first [`KEPT`] disagreements of each class, described.
    pub examples: Vec<String>,
}

impl Parity {
    /// The fraction of rays with the same answer as the reference.
    pub fn fraction(&self) -> f64 {
        self.same as f64 / self.rays.max(1) as f64
    }
}

fn close(ray: &Ray, a: f32, b: f32) -> bool {
    let scale = a.abs().max(b.abs()).max(ray.o.length() / ray.d.length());
    (a - b).abs() <= T_REL * scale
}

/// Whether a hit is grazing or on an edge of its triangle.
fn grazing(ray: &Ray, h: &Hit) -> bool {
    let cos = ray
        .d
        .normalize_or_zero()
        .dot(h.ng.normalize_or_zero())
        .abs();
    let w = 1.0 - h.u - h.v;
    cos < GRAZING_COS || h.u.min(h.v).min(w) < EDGE_BARY
}

/// Compares `tracer` with `reference` on `rays`: closest hits when `closest`, else occlusion.
/// `kind` names the set in the examples.
pub fn parity(
    kind: &str,
    rays: &[Ray],
    closest: bool,
    reference: &dyn Tracer,
    tracer: &dyn Tracer,
) -> Parity {
    let mut p = Parity {
        rays: rays.len(),
        ..Parity::default()
    };
    let mut kept = [0usize; 3];
    let mut note = |p: &mut Parity, class: usize, text: String| {
        match class {
            0 => p.ties += 1,
            1 => p.grazing += 1,
            _ => p.other += 1,
        }
        if kept[class] < KEPT {
            kept[class] += 1;
            let name = ["tie", "grazing", "other"][class];
            p.examples.push(format!("{kind} {name}: {text}"));
        }
    };
    for (i, ray) in rays.iter().enumerate() {
        let want = reference.intersect(ray);
        if closest {
            let got = tracer.intersect(ray);
            match (&want, &got) {
                (None, None) => p.same += 1,
                (Some(w), Some(g)) if w.prim_id == g.prim_id && w.inst_id == g.inst_id => {
                    p.same += 1
                }
                (Some(w), Some(g)) if close(ray, w.t, g.t) => note(
                    &mut p,
                    0,
                    format!(
                        "ray {i} {ray:?}: prim {} at t {} vs prim {} at t {}",
                        w.prim_id, w.t, g.prim_id, g.t
                    ),
                ),
                _ => {
                    let graze = want.iter().chain(got.iter()).any(|h| grazing(ray, h));
                    let text = format!(
                        "ray {i} {ray:?}: {:?} vs {:?}",
                        want.map(|h| (h.prim_id, h.t, h.u, h.v)),
                        got.map(|h| (h.prim_id, h.t, h.u, h.v))
                    );
                    note(&mut p, if graze { 1 } else { 2 }, text);
                }
            }
        } else {
            let (w, g) = (reference.occluded(ray), tracer.occluded(ray));
            if w == g {
                p.same += 1;
            } else {
                // The blocker the closest-hit query finds tells whether the difference grazes.
                let blocker = want.or_else(|| tracer.intersect(ray));
                let graze = blocker.is_some_and(|h| grazing(ray, &h));
                let text = format!(
                    "ray {i} {ray:?}: occluded {w} vs {g} (blocker {:?})",
                    blocker.map(|h| (h.prim_id, h.t, h.u, h.v))
                );
                note(&mut p, if graze { 1 } else { 2 }, text);
            }
        }
    }
    p
}
