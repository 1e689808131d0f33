//! The matcher on ray-cast drives: a furnished room (accurate), a bare
//! corridor (flagged; across it still accurate, along it the prior), the
//! refusals, and the SE(2) solver's exactness without noise.

use proptest::prelude::*;

use super::grid::Grid;
use super::map::MapPoint;
use super::se2::{wrap_angle, Se2};
use super::test_sim::{corridor, corridor_weave, drive, room, room_loop};
use super::*;
use crate::Error;

/// Each estimated pose put into the truth's world (the estimate's world is
/// the first true pose), and the true poses.
fn in_truth_world(truth: &[Se2], result: &IcpTrajectory) -> Vec<(Se2, Se2)> {
    let first = truth[0];
    result
        .trajectory
        .poses()
        .iter()
        .zip(&result.per_scan)
        .map(|(iso, report)| {
            let k = truth_index(report.stamp_s);
            (first.compose(&Se2::from_isometry3(iso)), truth[k])
        })
        .collect()
}

fn truth_index(stamp_s: f64) -> usize {
    (stamp_s * RATE_HZ).round() as usize
}

const RATE_HZ: f64 = 25.0;

fn run(frames: &[ScanFrame]) -> IcpTrajectory {
    trajectory_from_scans(frames, &IcpSettings::default(), &mut |_, _| true).unwrap()
}

use crate::scan::ScanFrame;

#[test]
fn a_drive_round_a_furnished_room_is_tracked_to_centimetres() {
    let (truth, frames) = drive(&room(), room_loop, 30.0, RATE_HZ, 11);
    let result = run(&frames);
    assert_eq!(result.trajectory.len(), frames.len());
    let pairs = in_truth_world(&truth, &result);
    let position_error = |(e, t): &(Se2, Se2)| (e.translation() - t.translation()).norm();
    let rms =
        (pairs.iter().map(|p| position_error(p).powi(2)).sum::<f64>() / pairs.len() as f64).sqrt();
    let last = pairs.last().unwrap();
    let (final_m, final_rad) = (
        position_error(last),
        wrap_angle(last.0.theta - last.1.theta).abs(),
    );
    let degenerate = result.per_scan.iter().filter(|r| r.degenerate).count();
    eprintln!(
        "room: final {:.1} mm {:.3}°, path RMS {:.1} mm, {degenerate} degenerate, warnings {:?}",
        final_m * 1e3,
        final_rad.to_degrees(),
        rms * 1e3,
        result.warnings
    );
    assert!(final_m < 0.05 && final_rad < 0.5f64.to_radians());
    assert!(rms < 0.02);
    assert_eq!(degenerate, 0, "a furnished room constrains every direction");
    assert!(result.warnings.is_empty(), "{:?}", result.warnings);
    let worst_rms = result
        .per_scan
        .iter()
        .skip(1)
        .map(|r| r.rms_m)
        .fold(0.0, f64::max);
    assert!(
        worst_rms < 0.02,
        "residual RMS {worst_rms} m: about the 12 mm noise"
    );
}

#[test]
fn a_bare_corridor_is_flagged_and_only_its_length_follows_the_prior() {
    let (truth, frames) = drive(&corridor(), corridor_weave, 18.0, RATE_HZ, 12);
    let result = run(&frames);
    let pairs = in_truth_world(&truth, &result);
    let flagged = result.per_scan.iter().filter(|r| r.degenerate).count();
    // Directions in the estimate's world, turned into the corridor's.
    let (s, c) = truth[0].theta.sin_cos();
    let along_flagged = result
        .per_scan
        .iter()
        .filter_map(|r| r.weak_translation_world)
        .filter(|d| (c * d[0] - s * d[1]).abs() > 0.99)
        .count();
    let bearing = (-truth[0].theta.to_degrees()).rem_euclid(180.0).round();
    let lateral = pairs
        .iter()
        .map(|(e, t)| (e.y - t.y).abs())
        .fold(0.0, f64::max);
    let heading = pairs
        .iter()
        .map(|(e, t)| wrap_angle(e.theta - t.theta).abs())
        .fold(0.0, f64::max);
    let along: Vec<f64> = pairs.iter().map(|(e, t)| e.x - t.x).collect();
    // Along the corridor the estimate keeps the speed it had when it left
    // the closed end behind: its along-corridor velocity is constant.
    let start = pairs.len() / 4;
    let speeds: Vec<f64> = pairs[start..]
        .windows(2)
        .map(|w| (w[1].0.x - w[0].0.x) * RATE_HZ)
        .collect();
    let speed_spread = speeds.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - speeds.iter().copied().fold(f64::INFINITY, f64::min);
    eprintln!(
        "corridor: {flagged} of {} flagged ({along_flagged} along x), lateral max {:.2} mm, heading max {:.3}°, along error final {:.0} mm, speed spread {:.4} m/s; {:?}",
        pairs.len(),
        lateral * 1e3,
        heading.to_degrees(),
        along.last().unwrap() * 1e3,
        speed_spread,
        result.warnings
    );
    assert!(flagged > pairs.len() * 3 / 4 && along_flagged + 5 >= flagged);
    assert!(
        result
            .warnings
            .iter()
            .any(|w| w.contains("corridor") && w.contains(&format!("bearing {bearing}°"))),
        "{:?}",
        result.warnings
    );
    assert!(lateral < 0.01, "lateral {lateral} m");
    assert!(heading < 0.2f64.to_radians(), "heading {heading} rad");
    assert!(
        speed_spread < 0.01,
        "the along-corridor motion is the prior's constant velocity"
    );
}

#[test]
fn cancelling_stops_with_cancelled() {
    let (_, frames) = drive(&room(), room_loop, 4.0, RATE_HZ, 1);
    let mut calls = 0;
    let outcome = trajectory_from_scans(&frames, &IcpSettings::default(), &mut |done, total| {
        calls += 1;
        assert!(done <= total && total == frames.len());
        done == 0
    });
    assert!(matches!(outcome, Err(Error::Cancelled)), "{outcome:?}");
    assert_eq!(
        calls, 2,
        "asked at the start, then once more before giving up"
    );
}

#[test]
fn frames_without_stamps_are_refused_naming_the_frame() {
    let (_, mut frames) = drive(&room(), room_loop, 0.4, RATE_HZ, 2);
    frames[3].stamp_s = None;
    let e = trajectory_from_scans(&frames, &IcpSettings::default(), &mut |_, _| true).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("frame 3") && text.contains("no stamp"),
        "{text}"
    );
    let e = trajectory_from_scans(&[], &IcpSettings::default(), &mut |_, _| true).unwrap_err();
    assert!(e.to_string().contains("at least one scan"), "{e}");
    let bad = IcpSettings {
        robust_kernel_m: 0.0,
        ..IcpSettings::default()
    };
    let e = trajectory_from_scans(&frames, &bad, &mut |_, _| true).unwrap_err();
    assert!(e.to_string().contains("robust_kernel_m"), "{e}");
}

#[test]
fn repeated_stamps_are_skipped_and_empty_scans_follow_the_prior() {
    let (truth, mut frames) = drive(&room(), room_loop, 2.0, RATE_HZ, 3);
    frames[10].stamp_s = frames[9].stamp_s; // a repeated stamp
    frames[20].stamp_s = Some(0.1); // one going back
    for r in frames[30].ranges_m.iter_mut().skip(10) {
        *r = f64::NAN; // ten returns only
    }
    let result = run(&frames);
    assert_eq!(result.trajectory.len(), frames.len() - 2);
    assert!(result
        .warnings
        .iter()
        .any(|w| w.contains("frame 10") && w.contains("skipped")));
    assert!(result
        .warnings
        .iter()
        .any(|w| w.contains("frame 20") && w.contains("skipped")));
    assert!(result
        .warnings
        .iter()
        .any(|w| w.starts_with("1 of") && w.contains("prediction alone")));
    let thin = result.per_scan.iter().position(|r| r.prior_only).unwrap();
    assert!((result.per_scan[thin].stamp_s - 30.0 / RATE_HZ).abs() < 1e-12);
    assert!(result.per_scan[thin].degenerate);
    let pairs = in_truth_world(&truth, &result);
    let worst = pairs
        .iter()
        .map(|(e, t)| (e.translation() - t.translation()).norm())
        .fold(0.0, f64::max);
    assert!(worst < 0.01, "the prior bridges one empty scan: {worst} m");
}

#[test]
fn a_first_scan_without_returns_only_delays_the_map() {
    let (truth, mut frames) = drive(&room(), room_loop, 2.0, RATE_HZ, 4);
    frames[0].ranges_m.fill(f64::NAN);
    let result = run(&frames);
    assert!(result.per_scan[1].prior_only && !result.per_scan[2].prior_only);
    // The world is the first (empty) scan's pose; the map starts at the
    // second, placed where the prior (standing still) puts it, so later
    // poses are off by the motion between the first two scans.
    let step = truth[0].inverse().compose(&truth[1]);
    let pairs = in_truth_world(&truth, &result);
    let (e, t) = pairs.last().unwrap();
    let relative = Se2::new(e.x, e.y, e.theta).compose(&step);
    assert!(
        (relative.translation() - t.translation()).norm() < 0.01,
        "{relative:?} vs {t:?}"
    );
}

#[test]
fn se2_exp_log_compose_and_inverse_agree() {
    let a = Se2::new(1.0, -2.0, 0.7);
    let b = Se2::new(-0.3, 0.4, -2.9);
    let ab = a.compose(&b);
    let back = a.inverse().compose(&ab);
    assert!((back.x - b.x).abs() < 1e-12 && (back.y - b.y).abs() < 1e-12);
    assert!(wrap_angle(back.theta - b.theta).abs() < 1e-12);
    for m in [a, b, Se2::new(0.1, 0.0, 1e-12)] {
        let r = Se2::exp(m.log());
        assert!(
            (r.x - m.x).abs() < 1e-12 && (r.y - m.y).abs() < 1e-12,
            "{m:?} {r:?}"
        );
    }
    let iso = a.to_isometry3();
    assert_eq!(iso.translation.z, 0.0);
    let again = Se2::from_isometry3(&iso);
    assert!((again.theta - a.theta).abs() < 1e-12);
}

#[test]
fn the_grid_finds_every_point_inside_the_radius() {
    let points: Vec<[f64; 2]> = (0..200)
        .map(|k| {
            let a = k as f64 * 0.731;
            [3.0 * a.sin() + 0.01 * k as f64, 2.0 * (1.3 * a).cos()]
        })
        .collect();
    let grid = Grid::build(&points, 0.3);
    for q in [[0.0, 0.0], [2.9, -1.9], [-5.0, 5.0], [1.0, 0.5]] {
        let mut found = Vec::new();
        grid.for_each_near(&q, 0.45, |i| found.push(i));
        for (i, p) in points.iter().enumerate() {
            if (p[0] - q[0]).hypot(p[1] - q[1]) <= 0.45 {
                assert!(found.contains(&i), "point {i} near {q:?} missed");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Without noise and with known partners, the Gauss–Newton solve lands
    /// on the transform exactly.
    #[test]
    fn the_se2_solver_recovers_a_small_transform_exactly(
        seed_points in proptest::collection::vec((-8.0..8.0f64, -8.0..8.0f64, 0.0..std::f64::consts::TAU), 12..80),
        x in -0.3..0.3f64, y in -0.3..0.3f64, theta in -0.2..0.2f64,
    ) {
        let truth = Se2::new(x, y, theta);
        let reference: Vec<MapPoint> = seed_points
            .iter()
            .map(|&(px, py, a)| MapPoint { point: [px, py], normal: [a.cos(), a.sin()] })
            .collect();
        // The scan sees each reference point from the true pose.
        let inverse = truth.inverse();
        let scan: Vec<[f64; 2]> = reference.iter().map(|m| inverse.apply(m.point)).collect();
        let params = MatchParams {
            max_iterations: 50,
            max_correspondence_m: 1.0,
            robust_kernel_m: 10.0,
            range_sigma_m: 0.01,
            prior_sigma_m: f64::INFINITY,
            prior_sigma_rad: f64::INFINITY,
            degeneracy_ratio: 0.0,
        };
        let outcome = match_scan(&scan, &Se2::IDENTITY, &Se2::IDENTITY, &params, |i, _| Some(reference[i]));
        prop_assert!((outcome.pose.x - x).abs() < 1e-9, "{:?} vs {:?}", outcome.pose, truth);
        prop_assert!((outcome.pose.y - y).abs() < 1e-9);
        prop_assert!(wrap_angle(outcome.pose.theta - theta).abs() < 1e-10);
        prop_assert!(outcome.rms_m < 1e-9);
    }
}
