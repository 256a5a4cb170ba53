use super::*;

/// Whether the 2D points put exactly 2^t points in every elementary interval of volume
/// 2^(t−m) (a (t, m, 2)-net in base 2, for 2^m points).
fn is_net(points: &[Vec2], t: u32) -> bool {
    let m = points.len().trailing_zeros();
    assert_eq!(points.len(), 1 << m);
    (0..=(m - t)).all(|p| {
        let q = m - t - p;
        let mut counts = vec![0u32; 1 << (m - t)];
        for u in points {
            let cx = (u.x * (1u32 << p) as f32) as usize;
            let cy = (u.y * (1u32 << q) as f32) as usize;
            counts[(cx << q) | cy] += 1;
        }
        counts.iter().all(|&c| c == 1 << t)
    })
}

fn sampler(kind: SamplerKind, spp: u32, batches: u32) -> Sampler {
    Sampler::new(kind, 3, (64, 48), spp, batches).unwrap()
}

#[test]
fn streams_depend_only_on_pixel_and_sample() {
    for kind in ALL_SAMPLERS {
        let s = sampler(kind, 16, 1);
        let draw = |x, y, i| {
            let mut st = s.stream(x, y, i);
            [st.get_2d().x, st.get_1d(), st.get_2d().y, st.get_1d()]
        };
        assert_eq!(draw(5, 7, 3), draw(5, 7, 3), "{kind}");
        assert_ne!(draw(5, 7, 3), draw(5, 7, 4), "{kind}");
        assert_ne!(draw(5, 7, 3), draw(6, 7, 3), "{kind}");
        for v in draw(63, 47, 15) {
            assert!((0.0..1.0).contains(&v));
        }
    }
}

#[test]
fn independent_streams_are_the_pcg32_streams() {
    let s = sampler(SamplerKind::Independent, 16, 1);
    let mut st = s.stream(5, 7, 3);
    let mut rng = Rng::new(3, 7 * 64 + 5, 3);
    assert_eq!(st.get_2d(), rng.next_2d());
    assert_eq!(st.get_1d(), rng.next_f32());
}

#[test]
fn a_pixels_samples_are_stratified_in_every_request() {
    // 2^m samples of one pixel: every 2D request after the jitter is a (0, m, 2)-net, in the
    // first set and in later ones; the jitter (dims 2-3 of set 0) a (t, m, 2)-net with t <= 2;
    // every 1D request a (0, m, 1)-net.
    for kind in [SamplerKind::Sobol, SamplerKind::ZSobol] {
        for m in [2u32, 4, 6] {
            let s = sampler(kind, 1 << m, 1);
            for (x, y) in [(0, 0), (13, 29)] {
                let (mut jitter, mut pairs, mut ones) = (vec![], [vec![], vec![], vec![]], vec![]);
                for i in 0..1u32 << m {
                    let mut st = s.stream(x, y, i);
                    jitter.push(st.get_pixel_2d());
                    pairs[0].push(st.get_2d());
                    pairs[1].push(st.get_2d());
                    ones.push(Vec2::new(st.get_1d(), 0.5));
                    st.get_2d();
                    st.get_2d();
                    st.get_1d();
                    pairs[2].push(st.get_2d());
                }
                let what = format!("{kind} m {m} pixel ({x},{y})");
                assert!((0..=2).any(|t| is_net(&jitter, t)), "{what}: jitter");
                for (k, p) in pairs.iter().enumerate() {
                    assert!(is_net(p, 0), "{what}: request {k}");
                }
                let mut cells: Vec<usize> = ones
                    .iter()
                    .map(|u| (u.x * (1u32 << m) as f32) as usize)
                    .collect();
                cells.sort();
                cells.dedup();
                assert_eq!(cells.len(), 1 << m, "{what}: 1D request");
            }
        }
    }
}

#[test]
fn batches_of_n_points_form_one_sequence_over_samples() {
    // 8 samples x 4 points of a batch at one vertex: 32 points, a (0, 5, 2)-net.
    for kind in [SamplerKind::Sobol, SamplerKind::ZSobol] {
        let s = sampler(kind, 8, 1);
        let mut pts = vec![];
        for i in 0..8 {
            let mut st = s.stream(9, 4, i);
            st.get_pixel_2d();
            st.get_2d();
            let b = st.batch(4);
            pts.extend((0..4).map(|k| st.batch_2d(b, k)));
        }
        assert!(is_net(&pts, 0), "{kind}");
    }
}

#[test]
fn zsobol_neighbourhoods_share_one_net() {
    // The 2x2 pixels of an aligned quad, 4 samples each: 16 points, together a (0, 4, 2)-net in
    // the pixel-jitter dimensions (what spreads the error as blue noise); the per-pixel sobol
    // sampler gives no such guarantee.
    let s = sampler(SamplerKind::ZSobol, 4, 1);
    for (qx, qy) in [(0u32, 0u32), (10, 22)] {
        let pts: Vec<Vec2> = (0..4)
            .flat_map(|p| (0..4).map(move |i| (qx + p % 2, qy + p / 2, i)))
            .map(|(x, y, i)| s.stream(x, y, i).get_2d())
            .collect();
        assert!(is_net(&pts, 0), "quad ({qx},{qy})");
    }
}

#[test]
fn error_batches_are_each_a_net_and_differently_scrambled() {
    for kind in [SamplerKind::Sobol, SamplerKind::ZSobol] {
        let s = sampler(kind, 64, 4);
        let mut firsts = vec![];
        for b in 0..4 {
            let pts: Vec<Vec2> = (0..16)
                .map(|j| s.stream(3, 3, j * 4 + b).get_2d())
                .collect();
            assert!(is_net(&pts, 0), "{kind} batch {b}");
            firsts.push(pts[0]);
        }
        firsts.dedup();
        assert_eq!(
            firsts.len(),
            4,
            "{kind}: batches must not repeat one another"
        );
    }
}

#[test]
fn samples_past_the_declared_count_do_not_repeat_a_neighbours() {
    let s = sampler(SamplerKind::ZSobol, 4, 1);
    let a: Vec<Vec2> = (4..8).map(|i| s.stream(0, 0, i).get_2d()).collect();
    let b: Vec<Vec2> = (0..4).map(|i| s.stream(1, 0, i).get_2d()).collect();
    assert!(a.iter().all(|u| !b.contains(u)));
    assert!(is_net(&a, 0));
}

#[test]
fn every_point_is_uniform_over_pixels() {
    // One sample, many pixels: each dimension's values binned must be flat (Owen scrambling
    // makes every point uniform), for dims in the first and in later sets.
    use crate::sampling::chi2::{chi2_test, SIGNIFICANCE};
    for kind in ALL_SAMPLERS {
        let s = Sampler::new(kind, 11, (256, 256), 4, 1).unwrap();
        for skip in [0u32, 5] {
            let mut counts = vec![0u64; 32 * 32];
            for y in 0..256 {
                for x in 0..256 {
                    let mut st = s.stream(x, y, 1);
                    for _ in 0..skip {
                        st.get_1d();
                    }
                    let u = st.get_2d();
                    counts[(u.x * 32.0) as usize * 32 + (u.y * 32.0) as usize] += 1;
                }
            }
            let expected = vec![65536.0 / 1024.0; 1024];
            let r = chi2_test(&counts, &expected);
            assert!(r.p_value > SIGNIFICANCE, "{kind} skip {skip}: {r:?}");
        }
    }
}

#[test]
fn bad_settings_are_errors() {
    assert_eq!(
        Sampler::new(SamplerKind::Sobol, 0, (8, 8), 4, 0),
        Err(SamplerError::NoBatches)
    );
    assert!(Sampler::new(SamplerKind::ZSobol, 0, (70_000, 8), 4, 1).is_err());
    assert!(Sampler::new(SamplerKind::Sobol, 0, (70_000, 8), 4, 1).is_ok());
    assert!("halton".parse::<SamplerKind>().is_err());
    for k in ALL_SAMPLERS {
        assert_eq!(k.name().parse::<SamplerKind>(), Ok(k));
    }
}

#[test]
fn lane_jitter_is_each_streams_pixel_jitter() {
    use crate::simd::Isa;
    for isa in [Isa::avx2(), Isa::avx512()].into_iter().flatten() {
        for (size, spp, batches) in [((37, 21), 16, 1), ((64, 64), 64, 8), ((300, 7), 5, 2)] {
            let sampler = Sampler::new(SamplerKind::ZSobol, 11, size, spp, batches).unwrap();
            let (xs, ys): (Vec<u32>, Vec<u32>) = (0..size.1)
                .flat_map(|y| (0..size.0).map(move |x| (x, y)))
                .filter(|(x, y)| (x * 7 + y * 3) % 5 != 0)
                .unzip();
            let n = xs.len();
            // The kernel's lanes for one sample per pixel, with its outputs: the jitter, each
            // lane's sequence index and its first pair.
            let lanes = |samples: &[u32]| {
                let (mut jx, mut jy, mut index) = (vec![0.0; n], vec![0.0; n], vec![0; n]);
                let (mut ux, mut uy) = (vec![0.0; n], vec![0.0; n]);
                let first = (&mut index[..], &mut ux[..], &mut uy[..]);
                let tile =
                    sampler.pixel_jitters(isa, samples, (&xs, &ys), (&mut jx, &mut jy), first);
                tile.map(|tile| (tile, jx, jy, index, ux, uy))
            };
            // Every lane is its own sample's stream: the same jitter, then the same numbers
            // after it, the first pair from the kernel.
            let check = |samples: &[u32]| {
                let (tile, jx, jy, index, ux, uy) = lanes(samples).expect("lanes");
                for i in 0..n {
                    let s = samples[i];
                    let mut stream = sampler.stream(xs[i], ys[i], s);
                    let j = stream.get_pixel_2d();
                    assert_eq!((jx[i], jy[i]), (j.x, j.y), "{isa} pixel {i} sample {s}");
                    let mut lane = tile.stream(s, index[i], Vec2::new(ux[i], uy[i]));
                    for _ in 0..3 {
                        assert_eq!(lane.get_2d(), stream.get_2d());
                        assert_eq!(lane.get_1d(), stream.get_1d());
                    }
                }
            };
            for s in [0, 1, spp / 2, spp - 1] {
                check(&vec![s; n]);
            }
            // Beyond the declared spp the streams change scramble: no lanes.
            let beyond = spp.next_power_of_two() * batches;
            assert!(lanes(&vec![beyond; n]).is_none());
            // Lanes of different samples, one pixel's or several pixels', in one error batch.
            let samples: Vec<u32> = (0..n as u32)
                .map(|i| (i % (spp / batches).max(1)) * batches + batches - 1)
                .collect();
            check(&samples);
            // Lanes of consecutive samples, so of every error batch in turn (a packet of one
            // pixel's samples), each with its batch's scramble.
            check(&(0..n as u32).map(|i| i % spp).collect::<Vec<_>>());
        }
        let independent = Sampler::new(SamplerKind::Independent, 1, (4, 4), 4, 1).unwrap();
        let (mut a, mut b, mut i) = ([0.0f32; 1], [0.0f32; 1], [0u32; 1]);
        let (mut c, mut d) = ([0.0f32; 1], [0.0f32; 1]);
        let px: (&[u32], &[u32]) = (&[0], &[0]);
        assert!(independent
            .pixel_jitters(isa, &[0], px, (&mut a, &mut b), (&mut i, &mut c, &mut d))
            .is_none());
    }
    let z = Sampler::new(SamplerKind::ZSobol, 1, (4, 4), 4, 1).unwrap();
    let (mut a, mut b, mut i) = ([0.0f32; 1], [0.0f32; 1], [0u32; 1]);
    let (mut c, mut d) = ([0.0f32; 1], [0.0f32; 1]);
    let px: (&[u32], &[u32]) = (&[0], &[0]);
    assert!(z
        .pixel_jitters(
            Isa::Scalar,
            &[0],
            px,
            (&mut a, &mut b),
            (&mut i, &mut c, &mut d)
        )
        .is_none());
}

#[test]
fn batch_points_are_the_batch_2d_points() {
    // Small and large sequences: the last needs more than 32 index bits with the batch's, the
    // path that takes one point at a time.
    for kind in [
        SamplerKind::Independent,
        SamplerKind::Sobol,
        SamplerKind::ZSobol,
    ] {
        for spp in [4, 64, 1 << 20] {
            let s = sampler(kind, spp, 1);
            for n in [2, 5, 16, 64] {
                for sample in [0, 3, spp - 1] {
                    let mut one = s.stream(17, 5, sample);
                    one.get_pixel_2d();
                    let mut all = one.clone();
                    let (b1, b2) = (one.batch(n), all.batch(n));
                    let expected: Vec<Vec2> = (0..n).map(|k| one.batch_2d(b1, k)).collect();
                    let (mut xs, mut ys) = (vec![0.0; n as usize], vec![0.0; n as usize]);
                    let half = (n / 2) as usize;
                    let (x0, x1) = xs.split_at_mut(half);
                    let (y0, y1) = ys.split_at_mut(half);
                    all.batch_points(b2, 0, (x0, y0));
                    all.batch_points(b2, half as u32, (x1, y1));
                    for k in 0..n as usize {
                        assert_eq!(
                            (xs[k], ys[k]),
                            (expected[k].x, expected[k].y),
                            "{kind} spp {spp} n {n} sample {sample} point {k}"
                        );
                    }
                }
            }
        }
    }
}

/// `get_2d_lanes` and `get_1d_lanes` against `get_2d` and `get_1d` of clones of the same
/// streams, W lanes at a time, each lane on or off by a fixed pseudo-random pattern, through a
/// mix of 2D and 1D requests that puts 1D requests at dimensions 2, 3 and 0 of a set. Small and
/// large sequences (the last needs more than 32 index bits, which the lanes compute one at a
/// time), and streams whose first pair the jitter kernel gave.
fn requests_in_lanes_are_the_scalar_requests<const W: usize>() {
    use crate::simd::lanes::Mask;
    let mut bits = 0x2545_F491u32;
    let mut coin = move || {
        bits ^= bits << 13;
        bits ^= bits >> 17;
        bits ^= bits << 5;
        bits & 3 != 0
    };
    for kind in ALL_SAMPLERS {
        for spp in [4, 64, 1 << 22] {
            let s = sampler(kind, spp, 1);
            let pixels = [(0, 0), (17, 5), (63, 47), (30, 2), (5, 40)];
            let mut k = 0;
            let mut lanes: [SampleStream; W] = std::array::from_fn(|_| {
                let (x, y) = pixels[k % pixels.len()];
                let sample = [0, 3, spp - 1][k % 3];
                k += 1;
                let mut stream = s.stream(x, y, sample);
                if k % 2 == 0 {
                    stream.first_pair = Some(Vec2::new(0.25, 0.75));
                } else {
                    stream.get_pixel_2d();
                }
                stream
            });
            let mut scalar = lanes.clone();
            for request in [2, 2, 1, 1, 2, 1, 2, 1, 1, 1, 2, 2] {
                let on = Mask(std::array::from_fn(|_| -i32::from(coin())));
                if request == 2 {
                    let (x, y) = get_2d_lanes(&mut lanes, on);
                    for k in (0..W).filter(|&k| on.get(k)) {
                        let u = scalar[k].get_2d();
                        assert_eq!((x.0[k], y.0[k]), (u.x, u.y), "{kind} spp {spp}");
                    }
                } else {
                    let x = get_1d_lanes(&mut lanes, on);
                    for k in (0..W).filter(|&k| on.get(k)) {
                        assert_eq!(x.0[k], scalar[k].get_1d(), "{kind} spp {spp}");
                    }
                }
            }
            // Every stream is left where its scalar twin is.
            for (a, b) in lanes.iter_mut().zip(&mut scalar) {
                assert_eq!(a.get_2d(), b.get_2d(), "{kind} spp {spp}");
            }
        }
    }
}

#[test]
fn requests_in_lanes_are_the_scalar_requests_at_1_8_and_16_lanes() {
    requests_in_lanes_are_the_scalar_requests::<1>();
    requests_in_lanes_are_the_scalar_requests::<8>();
    requests_in_lanes_are_the_scalar_requests::<16>();
}
