use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::*;
use crate::scan::ScanFrame;

fn frame(ranges: Vec<f64>) -> ScanFrame {
    frame_at(-0.1, 0.1, ranges)
}

fn frame_at(angle_min_rad: f64, step_rad: f64, ranges: Vec<f64>) -> ScanFrame {
    ScanFrame {
        stamp_s: None,
        angle_min_rad,
        angle_increment_rad: step_rad,
        range_min_m: 0.1,
        range_max_m: 30.0,
        ranges_m: ranges,
        intensities: None,
        time_increment_s: None,
    }
}

fn scan(frames: Vec<ScanFrame>) -> Scan {
    Scan {
        sensor: None,
        model: None,
        frames,
    }
}

/// `frames` frames of the exact ranges plus Gaussian noise rounded to 1 mm.
fn noisy(
    exact: &[f64],
    angle_min_rad: f64,
    step_rad: f64,
    sigma_m: f64,
    frames: usize,
    seed: u64,
) -> Scan {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = Normal::new(0.0, sigma_m).unwrap();
    scan(
        (0..frames)
            .map(|_| {
                let ranges = exact
                    .iter()
                    .map(|r| ((r + normal.sample(&mut rng)) * 1000.0).round() / 1000.0)
                    .collect();
                frame_at(angle_min_rad, step_rad, ranges)
            })
            .collect(),
    )
}

#[test]
fn averages_each_beam_ignoring_no_returns() {
    let scan = scan(vec![
        frame(vec![1.0, f64::NAN, 3.0]),
        frame(vec![1.2, 0.0, 3.2]),
        frame(vec![1.1, 2.0, f64::NAN]),
    ]);
    let avg = AveragedScan::from_scan(&scan);
    assert!((avg.mean_ranges_m[0] - 1.1).abs() < 1e-12);
    // beam 1 returned in 1 of 3 frames: fewer than half, unused
    assert!(avg.mean_ranges_m[1].is_nan());
    assert_eq!(avg.status[1], BeamStatus::NoReturn);
    assert!((avg.mean_ranges_m[2] - 3.1).abs() < 1e-12);
    let pts = avg.points();
    assert_eq!(pts.len(), 2);
    assert_eq!(pts[1].beam, 2);
    assert!((pts[1].bearing_rad - 0.1).abs() < 1e-12);
}

#[test]
fn a_second_surface_is_left_out_of_the_mean() {
    let mut frames: Vec<_> = (0..9).map(|_| frame(vec![2.0])).collect();
    frames.push(frame(vec![6.0]));
    let avg = AveragedScan::from_scan(&scan(frames));
    assert!((avg.mean_ranges_m[0] - 2.0).abs() < 1e-12);
    assert_eq!(avg.samples[0], 9);
    assert_eq!(avg.status[0], BeamStatus::BimodalMajority);
}

/// Three beams on one surface; the middle one's frames are `middle`.
fn flipping(middle: &[f64]) -> AveragedScan {
    let frames = middle.iter().map(|&r| frame(vec![2.4, r, 2.4])).collect();
    AveragedScan::from_scan(&scan(frames))
}

#[test]
fn a_beam_flipping_half_and_half_between_two_surfaces_is_dropped() {
    let middle: Vec<f64> = (0..20)
        .map(|k| if k % 2 == 0 { 2.4 } else { 2.8 })
        .collect();
    let avg = flipping(&middle);
    assert_eq!(avg.status[1], BeamStatus::BimodalDropped);
    assert!(avg.mean_ranges_m[1].is_nan(), "no phantom at 2.6 m");
    assert_eq!(avg.samples[1], 0);
    assert!(avg.points().iter().all(|p| p.beam != 1));
    assert_eq!(avg.counts.bimodal_dropped, 1);
    assert_eq!(avg.counts.ok, 2);
    assert_eq!(
        avg.counts.summary().as_deref(),
        Some("1 beam dropped (1 bimodal)")
    );
    // 14 of 20 (70 %) is no clear majority either.
    let middle: Vec<f64> = (0..20).map(|k| if k < 14 { 2.4 } else { 2.8 }).collect();
    assert_eq!(flipping(&middle).status[1], BeamStatus::BimodalDropped);
}

#[test]
fn a_clear_majority_keeps_its_surface() {
    let middle: Vec<f64> = (0..20)
        .map(|k| {
            if k % 10 == 3 {
                2.8
            } else {
                2.4 + 0.001 * (k % 3) as f64
            }
        })
        .collect();
    let avg = flipping(&middle);
    assert_eq!(avg.status[1], BeamStatus::BimodalMajority);
    assert_eq!(avg.samples[1], 18);
    assert!((avg.mean_ranges_m[1] - 2.401).abs() < 1e-3);
    assert_eq!(avg.counts.bimodal_majority, 1);
    assert_eq!(
        avg.counts.summary().as_deref(),
        Some("1 bimodal beam kept its majority")
    );
    // The majority must still be half of all frames: 8 returns of 20 frames,
    // 7 on one surface, are too few.
    let mut frames: Vec<ScanFrame> = (0..12).map(|_| frame(vec![2.4, f64::NAN, 2.4])).collect();
    frames.extend((0..7).map(|_| frame(vec![2.4, 2.4, 2.4])));
    frames.push(frame(vec![2.4, 2.8, 2.4]));
    let avg = AveragedScan::from_scan(&scan(frames));
    assert_eq!(avg.status[1], BeamStatus::NoReturn);
}

#[test]
fn gaussian_noise_is_never_split_or_dropped() {
    // 12 mm over 100 frames, 400 beams on a surface at a constant range
    // (no edges), 10 seeds; also 20 and 2 frames.
    let exact = vec![2.5; 400];
    for (frames, seeds) in [(100usize, 10u64), (20, 10), (2, 10), (1, 3)] {
        for seed in 0..seeds {
            let avg = AveragedScan::from_scan(&noisy(&exact, -1.0, 0.005, 0.012, frames, seed));
            assert_eq!(
                avg.counts.ok, 400,
                "{frames} frames, seed {seed}: {:?}",
                avg.counts
            );
            assert_eq!(avg.points().len(), 400);
        }
    }
}

/// Beams at `step` from −0.3 rad: near surface (2.4 m) up to beam 29, a
/// consistent phantom (2.6 m) at beam 30, far surface (2.8 m) after it.
fn step_edge(step_rad: f64, seed: u64) -> AveragedScan {
    let exact: Vec<f64> = (0..60)
        .map(|b| match b {
            0..30 => 2.4,
            30 => 2.6,
            _ => 2.8,
        })
        .collect();
    AveragedScan::from_scan(&noisy(&exact, -0.3, step_rad, 0.012, 20, seed))
}

#[test]
fn a_mixed_pixel_and_the_far_side_footprint_of_an_edge_are_dropped() {
    for seed in 0..10 {
        // LMS111: 0.5° steps, a 0.75° footprint covers 2 beams.
        let avg = step_edge(0.5f64.to_radians(), seed);
        assert_eq!(avg.status[30], BeamStatus::MixedPixel, "seed {seed}");
        assert_eq!(avg.status[31], BeamStatus::EdgeFootprint);
        assert_eq!(avg.status[32], BeamStatus::EdgeFootprint);
        for b in (0..30).chain(33..60) {
            assert_eq!(avg.status[b], BeamStatus::Ok, "seed {seed}, beam {b}");
        }
        let beams: Vec<usize> = avg.points().iter().map(|p| p.beam).collect();
        assert_eq!(beams.len(), 57);
        assert!(!beams.contains(&30) && !beams.contains(&31) && !beams.contains(&32));
        assert_eq!(avg.counts.mixed_pixel, 1);
        assert_eq!(avg.counts.edge_footprint, 2);
        // URG-04LX: 0.352° steps, 3 beams.
        let avg = step_edge(0.3516f64.to_radians(), seed);
        assert_eq!(avg.status[30], BeamStatus::MixedPixel);
        let far: Vec<usize> = (31..60)
            .filter(|&b| avg.status[b] == BeamStatus::EdgeFootprint)
            .collect();
        assert_eq!(far, vec![31, 32, 33], "seed {seed}");
        assert!((0..30).all(|b| avg.status[b] == BeamStatus::Ok));
    }
}

#[test]
fn a_bimodal_beam_at_an_edge_still_drops_the_far_footprint() {
    let mut frames = Vec::new();
    for k in 0..20 {
        let mut ranges = vec![2.4; 10];
        ranges.extend(vec![2.8; 10]);
        ranges[10] = if k % 2 == 0 { 2.4 } else { 2.8 };
        frames.push(frame_at(0.0, 0.5f64.to_radians(), ranges));
    }
    let avg = AveragedScan::from_scan(&scan(frames));
    assert_eq!(avg.status[10], BeamStatus::BimodalDropped);
    assert_eq!(avg.status[11], BeamStatus::EdgeFootprint);
    assert_eq!(avg.status[12], BeamStatus::EdgeFootprint);
    assert_eq!(avg.status[9], BeamStatus::Ok);
    assert_eq!(avg.status[13], BeamStatus::Ok);
}

#[test]
fn an_oblique_plane_at_70_degrees_incidence_loses_nothing() {
    // The plane x cos φn + y sin φn = d with φn = −70°: the beam at
    // bearing β meets it at incidence |β − φn|, here 62–72°, about 3 m away.
    let phi_n = (-70f64).to_radians();
    for (step_deg, frames) in [(0.5, 20), (0.3516, 20), (0.5, 1), (0.25, 100)] {
        let step = f64::to_radians(step_deg);
        let n = (0.14 / step) as usize;
        let beta0 = -0.08;
        let d = 3.0 * 70f64.to_radians().cos();
        let exact: Vec<f64> = (0..n)
            .map(|b| d / (beta0 + b as f64 * step - phi_n).cos())
            .collect();
        for seed in 0..5 {
            let avg = AveragedScan::from_scan(&noisy(&exact, beta0, step, 0.012, frames, seed));
            assert_eq!(
                avg.counts.ok, n,
                "step {step_deg}°, {frames} frames, seed {seed}: {:?}",
                avg.counts
            );
        }
    }
}

#[test]
fn the_edge_filter_and_footprint_are_parameters() {
    let scan = noisy(
        &(0..40)
            .map(|b| if b < 20 { 2.0 } else { 3.0 })
            .collect::<Vec<_>>(),
        0.0,
        0.5f64.to_radians(),
        0.005,
        10,
        1,
    );
    let wide = AverageParams {
        beam_divergence_rad: 2f64.to_radians(),
        ..AverageParams::default()
    };
    assert_eq!(wide.footprint_beams(0.5f64.to_radians()), 4);
    assert_eq!(
        AveragedScan::from_scan_with(&scan, &wide)
            .counts
            .edge_footprint,
        4
    );
    assert_eq!(AveragedScan::from_scan(&scan).counts.edge_footprint, 2);
    let off = AverageParams {
        edge_filter: false,
        ..AverageParams::default()
    };
    assert_eq!(AveragedScan::from_scan_with(&scan, &off).counts.ok, 40);
}

#[test]
fn beam_sigma_is_its_own_spread_shrunk_toward_the_scan_model() {
    // 300 beams at 12 mm; beam 0 returned in 11 of 20 frames only.
    let mut s = noisy(&vec![2.0; 300], -1.0, 0.005, 0.012, 20, 7);
    for f in s.frames.iter_mut().take(9) {
        f.ranges_m[0] = f64::NAN;
    }
    let avg = AveragedScan::from_scan(&s);
    let model = avg.noise.unwrap();
    assert!(
        (model.sigma_at(2.0) / 0.012 - 1.0).abs() < 0.05,
        "{model:?}"
    );
    let own = avg.variances_m2[0];
    let n = f64::from(avg.samples[0]);
    assert_eq!(n, 11.0);
    let m2 = model.sigma_at(avg.mean_ranges_m[0]).powi(2);
    let expected = ((8.0 * m2 + (n - 1.0) * own) / (8.0 + n - 1.0)).sqrt();
    let got = avg.beam_sigma_m(0, 0.001).unwrap();
    assert!((got - expected).abs() < 1e-12);
    assert!((avg.mean_sigma_m(0, 0.001).unwrap() - got / n.sqrt()).abs() < 1e-15);
    // Every beam lands near the truth, the floor holds, unused beams have none.
    for b in 0..300 {
        let sigma = avg.beam_sigma_m(b, 0.001).unwrap();
        assert!(sigma > 0.007 && sigma < 0.018, "beam {b}: {sigma}");
    }
    assert_eq!(avg.beam_sigma_m(5, 0.05), Some(0.05));
    assert_eq!(avg.beam_sigma_m(300, 0.001), None);
    let one = AveragedScan::from_scan(&noisy(&[2.0, 2.0], 0.0, 0.01, 0.012, 1, 1));
    assert!(one.noise.is_none());
    assert_eq!(one.beam_sigma_m(0, 0.001), None);
}
