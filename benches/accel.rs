//! Criterion bench of every backend on a displaced sphere of 10^5 triangles: build time and
//! the three ray sets of `lumiere::accel_bench` (coherent camera, incoherent bounce, shadow),
//! timed separately. The full comparison (every ray kind, sizes, parity, medians of passes) is
//! `lumiere bench-accel` (see docs/accel.md).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use lumiere::accel::gen::displaced_sphere;
use lumiere::accel::{self, Backend, EmbreeOptions};
use lumiere::accel_bench::{camera_rays, random_rays, shadow_rays, SEED};
use std::sync::Arc;

/// Mesh size of the bench: large enough to leave the caches, quick to build.
const TRIANGLES: usize = 100_000;
/// Rays per traced set.
const RAYS: usize = 1 << 16;

fn backends(c: &mut Criterion) {
    let mesh = Arc::new(displaced_sphere(TRIANGLES));
    let camera = camera_rays(&mesh, 256, 256);
    let random = random_rays(&mesh, RAYS, SEED);
    let shadow = shadow_rays(&mesh, RAYS, SEED);
    let options = EmbreeOptions::default();

    let mut build = c.benchmark_group("accel/build");
    build.sample_size(10);
    for backend in Backend::ALL {
        build.bench_function(BenchmarkId::from_parameter(backend), |b| {
            b.iter(|| accel::build(backend, Arc::clone(&mesh), &options).unwrap())
        });
    }
    build.finish();

    let mut trace = c.benchmark_group("accel/trace");
    trace.sample_size(10);
    for backend in Backend::ALL {
        let tracer = accel::build(backend, Arc::clone(&mesh), &options).unwrap();
        for (set, rays) in [("camera", &camera), ("random", &random)] {
            trace.throughput(Throughput::Elements(rays.len() as u64));
            trace.bench_function(BenchmarkId::new(set, backend), |b| {
                b.iter(|| {
                    rays.iter()
                        .filter(|r| tracer.intersect(r).is_some())
                        .count()
                })
            });
        }
        trace.throughput(Throughput::Elements(shadow.len() as u64));
        trace.bench_function(BenchmarkId::new("shadow", backend), |b| {
            b.iter(|| shadow.iter().filter(|r| tracer.occluded(r)).count())
        });
    }
    trace.finish();
}

criterion_group!(benches, backends);
criterion_main!(benches);
