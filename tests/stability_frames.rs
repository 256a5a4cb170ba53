//! Frames under stress, the example's sweep at 10^5 normals per set with the
//! bounds of docs/stability.md: Duff and naive stay at a few ulps everywhere, Frisvad's error
//! reaches order 1 near −z, and the structured estimators' frame is the same on every triangle
//! of a flat face.

use glam::Vec3;
use lumiere::integrator::direct::directions::structured_frame;
use lumiere::sampling::{Frame, OnbKind};
use lumiere::scene::{load_obj, SceneFile};
use lumiere::stability::frames::{measure, NormalSet};
use std::path::Path;

/// A few f32 ulps (measured worst: 4.8e−7, the handedness of the naive and Duff frames).
const STABLE_MAX_ERROR: f64 = 1e-6;

#[test]
fn duff_and_naive_are_orthonormal_on_every_set() {
    for set in NormalSet::ALL {
        let ns = set.normals(100_000, 6);
        for kind in [OnbKind::Duff, OnbKind::Naive] {
            let r = measure(kind, &ns);
            assert_eq!(r.non_finite, 0, "{kind} on {}", set.name());
            assert!(
                r.max_error() < STABLE_MAX_ERROR,
                "{kind} on {}: {r:?}",
                set.name()
            );
        }
    }
}

#[test]
fn frisvad_fails_near_minus_z_only() {
    let near = measure(OnbKind::Frisvad, &NormalSet::NearMinusZ.normals(100_000, 6));
    assert!(near.max_error() > 0.1, "{near:?}");
    let plus = measure(OnbKind::Frisvad, &NormalSet::NearPlusZ.normals(100_000, 6));
    assert!(plus.max_error() < STABLE_MAX_ERROR, "{plus:?}");
}

#[test]
fn structured_frame_is_continuous_across_signed_zeros() {
    for kind in OnbKind::ALL {
        for n in [
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(0.6, -0.8, 0.0),
        ] {
            let a = structured_frame(kind, n);
            let b = structured_frame(kind, Vec3::new(n.x, n.y, -0.0));
            assert_eq!((a.t, a.b), (b.t, b.b), "{kind}, n = {n}");
        }
    }
    // Without it, Duff's frame turns half a turn about an x-facing normal (not about ±y, where
    // t and b do not depend on the sign of n.z): the test above can fail.
    let a = Frame::new(OnbKind::Duff, Vec3::new(1.0, 0.0, 0.0));
    let b = Frame::new(OnbKind::Duff, Vec3::new(1.0, 0.0, -0.0));
    assert!((a.t + b.t).length() < 1e-6, "{a:?} {b:?}");
}

/// A regression check on the scene we ship (it holds with or without the +0 rule there: the
/// Cornell faces whose triangles disagree on the sign of n.z face ±y, see docs/stability.md).
#[test]
fn every_flat_face_of_the_cornell_box_gets_one_structured_frame() {
    let file = SceneFile::load(Path::new("scenes/cornell-box.toml")).unwrap();
    let scene = load_obj(&file.obj_path(), &file.load_options()).unwrap();
    let n = scene.triangle_count() as u32;
    let mut pairs = 0;
    for a in 0..n {
        for b in a + 1..n {
            let (na, nb) = (scene.geometric_normal(a), scene.geometric_normal(b));
            let pa = scene.mesh.triangle(a)[0];
            let pb = scene.mesh.triangle(b)[0];
            // Same plane, same side (to f32 rounding of the normals).
            if (na - nb).abs().max_element() > 1e-6 || (na.dot(pa) - na.dot(pb)).abs() > 1e-3 {
                continue;
            }
            pairs += 1;
            for kind in OnbKind::ALL {
                let (fa, fb) = (structured_frame(kind, na), structured_frame(kind, nb));
                assert!(
                    (fa.t - fb.t).length() < 1e-3 && (fa.b - fb.b).length() < 1e-3,
                    "{kind}: triangles {a} and {b} of one face: {fa:?} vs {fb:?}"
                );
            }
        }
    }
    assert!(pairs >= 8, "only {pairs} coplanar pairs found");
}
