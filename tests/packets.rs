//! Packet queries ([`Tracer::intersect_packet8`] and its kin, through [`PacketQuery`]) answer
//! exactly what the one-ray queries answer, lane by lane: for packets of 1, 8 and 16 rays, with
//! inactive lanes (which miss and are not occluded) and lanes Embree would reject (NaN and huge
//! components, which miss as `intersect` makes them miss), through Embree (one mesh, and a scene
//! of instances, where 16-wide packets run as two of 8) and the pure-Rust `obvhs` BVH.

use glam::{DAffine3, DVec3, Vec3};
use lumiere::accel::gen::displaced_sphere;
use lumiere::accel::{
    self, Backend, EmbreeOptions, HitLanes, PacketQuery, RayLanes, Tracer, Width,
};
use lumiere::accel_bench::{random_rays, shadow_rays};
use lumiere::geometry::{Instance, Instances, Ray, Transform, TriangleMesh};
use lumiere::sampling::Rng;
use std::sync::Arc;

const RAYS: usize = 1_600;

fn sphere() -> Arc<TriangleMesh> {
    Arc::new(displaced_sphere(2_000))
}

/// The sphere placed four times, moved and scaled.
fn instances(mesh: Arc<TriangleMesh>) -> Instances {
    let place = |x: f64, s: f64| Instance {
        mesh: 0,
        transform: Transform::new(
            DAffine3::from_translation(DVec3::new(x, 0.3 * x, 0.0))
                * DAffine3::from_scale(DVec3::splat(s)),
        )
        .unwrap(),
    };
    let list = vec![
        place(0.0, 1.0),
        place(1.5, 0.5),
        place(-1.5, 0.7),
        place(0.5, 0.3),
    ];
    Instances::new(vec![mesh], list).unwrap()
}

/// Random rays and segments, with some lanes made invalid for Embree: a NaN direction, a NaN
/// tfar, a huge origin.
fn rays(mesh: &TriangleMesh) -> Vec<Ray> {
    let mut all = random_rays(mesh, RAYS / 2, 3);
    all.extend(shadow_rays(mesh, RAYS / 2, 4));
    let mut rng = Rng::new(5, 0, 0);
    for r in all.iter_mut() {
        match (rng.next_f32() * 40.0) as u32 {
            0 => r.d.x = f32::NAN,
            1 => r.tfar = f32::NAN,
            2 => r.o.y = 1e30,
            _ => {}
        }
    }
    all
}

/// Every ray through packets of W (a random third of the lanes inactive) against the one-ray
/// answers.
fn check<const W: usize>(tracer: &dyn Tracer, rays: &[Ray], coherent: bool)
where
    Width<W>: PacketQuery<W>,
{
    let mut rng = Rng::new(11, W as u64, 0);
    let (mut hits_seen, mut occluded_seen) = (0, 0);
    for chunk in rays.chunks(W) {
        let mut lanes = RayLanes::<W>::default();
        let mut active = [false; W];
        for (l, r) in chunk.iter().enumerate() {
            lanes.set(l, r);
            active[l] = rng.next_f32() > 1.0 / 3.0;
        }
        // Stale values in the outputs must be overwritten.
        let mut hits = HitLanes::<W> {
            hit: [true; W],
            ..HitLanes::default()
        };
        Width::<W>::intersect(tracer, &lanes, &active, &mut hits, coherent);
        let mut occluded = [true; W];
        Width::<W>::occluded(tracer, &lanes, &active, &mut occluded, coherent);
        for l in 0..W {
            let (want_hit, want_occluded) = if l < chunk.len() && active[l] {
                (tracer.intersect(&chunk[l]), tracer.occluded(&chunk[l]))
            } else {
                (None, false)
            };
            assert_eq!(
                hits.get(l),
                want_hit,
                "W = {W}, lane {l}: {:?}",
                chunk.get(l)
            );
            assert_eq!(occluded[l], want_occluded, "W = {W}, lane {l}");
            hits_seen += usize::from(want_hit.is_some());
            occluded_seen += usize::from(want_occluded);
        }
    }
    // The rays must exercise both answers.
    assert!(hits_seen > rays.len() / 10, "{hits_seen} hits");
    assert!(occluded_seen > rays.len() / 10, "{occluded_seen} occluded");
}

fn check_all(tracer: &dyn Tracer, rays: &[Ray]) {
    for coherent in [false, true] {
        check::<1>(tracer, rays, coherent);
        check::<8>(tracer, rays, coherent);
        check::<16>(tracer, rays, coherent);
    }
}

#[test]
fn embree_packets_answer_as_single_rays() {
    let mesh = sphere();
    let rays = rays(&mesh);
    for width in [None, Some(8)] {
        let options = EmbreeOptions {
            packet_width: width,
            ..EmbreeOptions::default()
        };
        let tracer = accel::build(Backend::Embree, Arc::clone(&mesh), &options).unwrap();
        check_all(tracer.as_ref(), &rays);
    }
}

#[test]
fn embree_packets_of_instances_answer_as_single_rays() {
    let mesh = sphere();
    let rays = rays(&mesh);
    let geometry = instances(mesh);
    let tracer =
        accel::build_instances(Backend::Embree, &geometry, &EmbreeOptions::default()).unwrap();
    check_all(tracer.as_ref(), &rays);
}

#[test]
fn obvhs_packets_answer_as_single_rays() {
    let mesh = sphere();
    let rays = rays(&mesh);
    let tracer =
        accel::build(Backend::Obvhs, Arc::clone(&mesh), &EmbreeOptions::default()).unwrap();
    check_all(tracer.as_ref(), &rays);
    let geometry = instances(mesh);
    let tracer =
        accel::build_instances(Backend::Obvhs, &geometry, &EmbreeOptions::default()).unwrap();
    check_all(tracer.as_ref(), &rays);
}

#[test]
fn lanes_round_trip() {
    let r = Ray::segment(
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::new(-1.0, 0.5, 0.25),
        0.1,
        7.0,
    );
    let mut lanes = RayLanes::<8>::default();
    lanes.set(5, &r);
    assert_eq!(lanes.get(5), r);
}
