//! Acceptance of the joint refinement against the Cramér–Rao bound, on
//! Monte-Carlo runs of the paper's simulated rig through the pipeline as a
//! user runs it (`sim::monte_carlo`: simulate, average, segment,
//! auto-assign — or the truth-derived `assignment.json` for tilted targets —
//! closed form per placement, their mean as the seed, `refine::refine`).
//!
//! Statistics. Every run has its own random placements, hence its own bound,
//! so each run's error is divided by its own bound. The plain estimate
//! `sqrt(mean (e/b)²)` of RMSE / bound has a relative sampling noise of
//! about `1/√(2N)` (7 % at N = 100), too much to tell 1.05 from 1.1. The
//! assertions therefore use the paired estimate (`RefineSummary::paired_ratio`):
//! the same noise is also fed to the efficient estimator (one Gauss–Newton
//! step from the truth over the truth-labelled beams, `sim::efficient_error`),
//! whose error δ has `E (δ/b)² = 1` exactly; `sqrt(mean (e/b)² − mean (δ/b)² + 1)`
//! has the same expectation as the plain estimate and a fraction of its noise,
//! because e and δ largely share their noise. That the efficient estimator
//! itself comes out at 1 within its sampling noise is checked too (it checks
//! the bound). Seeds are fixed (deterministic). Run counts: 1000 for the
//! cheap single placements, 300 for 3 placements; the paired estimates then
//! vary by about ±0.02 between seed blocks (measured on 3–4 blocks of the
//! same size: level 3x100 1.01–1.05, level 1x20 1.02–1.04, 6-DoF tilted 3x20
//! 1.00–1.03), against limits of 1.1 and 1.2, where the plain estimate of the
//! same runs ranges over 0.97–1.12. `cargo test --test refinement` takes
//! about 50 s (debug profile, 2 cores).

use std::sync::OnceLock;

use dual_lidar_calib::advise::{next_placement, AdviceSetup};
use dual_lidar_calib::refine::{RefineMode, AXES};
use dual_lidar_calib::sim::monte_carlo::{
    markdown_table, monte_carlo_case, RefineCase, RefineRun, RefineSummary,
};
use dual_lidar_calib::sim::{
    cramer_rao_bound, paper_placements, simulate, SimConfig, TargetPlacement,
};

/// Threads per Monte-Carlo (the test harness runs tests in parallel too).
const THREADS: usize = 2;

fn run(case: &RefineCase, runs: usize, first_seed: u64) -> (RefineSummary, Vec<RefineRun>) {
    let (summary, runs) = monte_carlo_case(case, runs, first_seed, THREADS);
    println!("{}", markdown_table(std::slice::from_ref(&summary)));
    assert!(
        summary.failures.is_empty(),
        "{}: failed runs: {:?}",
        case.name,
        summary.failures
    );
    (summary, runs)
}

/// The efficient estimator's RMS over the bound is 1 within 4 standard errors.
fn assert_bound_is_consistent(s: &RefineSummary) {
    let tolerance = 4.0 / (2.0 * s.runs as f64).sqrt();
    for (i, r) in s.efficient_ratio.iter().enumerate() {
        if let Some(r) = r {
            assert!(
                (r - 1.0).abs() < tolerance,
                "{}: efficient estimator at {r:.3} of the bound on {}",
                s.name,
                AXES[i]
            );
        }
    }
}

fn assert_within(s: &RefineSummary, limit: f64, estimated: &[usize]) {
    for &i in estimated {
        let paired = s.paired_ratio[i].unwrap_or(f64::NAN);
        assert!(
            paired <= limit,
            "{}: {} RMSE is {paired:.3} of the Cramér–Rao bound (limit {limit}; plain estimate {:.3})",
            s.name,
            AXES[i],
            s.ratio[i].unwrap_or(f64::NAN)
        );
    }
}

const LEVEL_AXES: [usize; 5] = [0, 1, 3, 4, 5];

/// 3 random placements x 100 frames, level, shape held. 300 runs.
fn level_3x100() -> &'static (RefineSummary, Vec<RefineRun>) {
    static RUNS: OnceLock<(RefineSummary, Vec<RefineRun>)> = OnceLock::new();
    RUNS.get_or_init(|| {
        let case = RefineCase {
            // With ±15° placements the face angles are nearly degenerate with
            // roll and pitch (bound ~4 mm with them free): held here.
            estimate_shape: Some(false),
            ..RefineCase::level(3, 100)
        };
        run(&case, 300, 1)
    })
}

/// 1 random placement x 20 frames, level. 1000 runs.
fn level_1x20() -> &'static (RefineSummary, Vec<RefineRun>) {
    static RUNS: OnceLock<(RefineSummary, Vec<RefineRun>)> = OnceLock::new();
    RUNS.get_or_init(|| run(&RefineCase::level(1, 20), 1000, 1))
}

#[test]
fn three_placements_of_100_frames_reach_the_bound_and_1_mm() {
    let (s, _) = level_3x100();
    assert_bound_is_consistent(s);
    assert_within(s, 1.1, &LEVEL_AXES);
    for i in LEVEL_AXES {
        let rmse = s.rmse[i].unwrap_or(f64::NAN);
        assert!(
            rmse <= 1e-3,
            "{} RMSE {:.3} (mm or mrad) is above 1",
            AXES[i],
            rmse * 1e3
        );
    }
    assert!(s.rmse[2].is_none(), "z is held in level mode");
}

#[test]
fn one_placement_of_20_frames_reaches_the_bound() {
    let (s, _) = level_1x20();
    assert_bound_is_consistent(s);
    assert_within(s, 1.1, &LEVEL_AXES);
}

/// Three beams moved across each of the three face boundaries (H_B|H_A,
/// L_B|L_C, L_C|L_A): 9 of about 250 averaged beams (3.6 %) on the wrong
/// face, at segment ends.
#[test]
fn misassigned_segment_ends_stay_within_1_3_of_the_bound() {
    let case = RefineCase {
        name: "level 1x20, 3 beams moved at each boundary".into(),
        misassigned_beams: 3,
        ..RefineCase::level(1, 20)
    };
    let (s, _) = run(&case, 1000, 1);
    assert_bound_is_consistent(&s);
    assert_within(&s, 1.3, &LEVEL_AXES);
}

fn assert_sigma_agrees(s: &RefineSummary, axes: &[usize], by_calibration: bool) {
    for &i in axes {
        let r = if by_calibration {
            s.sigma_calibration[i]
        } else {
            s.sigma_ratio[i]
        };
        let r = r.unwrap_or(f64::NAN);
        assert!(
            (0.8..=1.25).contains(&r),
            "{}: reported sigma of {} is {r:.3} of the Monte-Carlo spread",
            s.name,
            AXES[i]
        );
    }
}

#[test]
fn reported_sigma_agrees_with_the_monte_carlo_spread() {
    // Fixed placements: every run has the same geometry, so the mean reported
    // sigma and the spread of the estimates describe the same distribution.
    let one = RefineCase {
        name: "paper placement 1, 1x20".into(),
        config: SimConfig {
            target_placements: Some(vec![paper_placements()[0]]),
            ..RefineCase::level(1, 20).config
        },
        ..RefineCase::level(1, 20)
    };
    let (s, _) = run(&one, 1000, 1);
    assert_sigma_agrees(&s, &LEVEL_AXES, false);
    let three = RefineCase {
        name: "paper placements, 3x20".into(),
        config: SimConfig {
            target_placements: Some(paper_placements()),
            ..RefineCase::level(3, 20).config
        },
        estimate_shape: Some(false),
        ..RefineCase::level(3, 20)
    };
    let (s, _) = run(&three, 300, 1);
    assert_sigma_agrees(&s, &LEVEL_AXES, false);
    // Random placements: each run's error against its own reported sigma.
    assert_sigma_agrees(&level_1x20().0, &LEVEL_AXES, true);
    assert_sigma_agrees(&level_3x100().0, &LEVEL_AXES, true);
}

fn tilted_case(placements: usize, frames: usize) -> RefineCase {
    RefineCase {
        estimate_shape: Some(false),
        ..RefineCase::tilted(placements, frames)
    }
}

#[test]
fn tilted_placements_give_all_six_axes_within_1_2_of_the_bound() {
    let (s, _) = run(&tilted_case(3, 20), 300, 1);
    assert!(
        s.rmse.iter().all(Option::is_some),
        "every axis, z too, is estimated"
    );
    assert_bound_is_consistent(&s);
    assert_within(&s, 1.2, &[0, 1, 2, 3, 4, 5]);
    assert_sigma_agrees(&s, &[0, 1, 2, 3, 4, 5], true);
}

#[test]
fn advice_names_a_placement_that_shrinks_the_largest_bound() {
    // Two tilted placements refined in 6-DoF mode; the advice is computed
    // from the estimate (as for a real capture), then checked on the truth.
    let case = tilted_case(2, 20);
    let (_, runs) = run(&case, 1, 7);
    let refinement = &runs[0].refinement;
    let sim = simulate(&SimConfig {
        seed: 7,
        ..case.config.clone()
    })
    .unwrap();
    let estimate = refinement.positioning_from_acquisition;
    let current: Vec<_> = refinement
        .placements
        .iter()
        .map(|p| p.positioning_from_target)
        .collect();
    let setup = AdviceSetup::for_simulation(&sim, 20, false);
    let advice = next_placement(&setup, &estimate, &current, RefineMode::Full6Dof).unwrap();
    let best = advice
        .first()
        .expect("some candidate shrinks the largest bound");
    println!("advice: {}", best.words);
    let (_, before) = best
        .largest_before
        .expect("two tilted placements determine the pose");
    assert!(best.largest_after.1 < before);
    assert!(
        best.words.contains("largest bound") && best.words.contains(AXES[best.largest_after.0]),
        "{}",
        best.words
    );
    // On the truth: the simulator with the advised placement added.
    let truth_bound = |placements: Vec<TargetPlacement>| {
        let sim = simulate(&SimConfig {
            target_placements: Some(placements),
            noise: false,
            ..case.config.clone()
        })
        .unwrap();
        cramer_rao_bound(&sim, 20, RefineMode::Full6Dof, false)
            .unwrap()
            .largest()
            .unwrap()
            .1
    };
    let mut placements: Vec<TargetPlacement> = sim.captures.iter().map(|c| c.placement).collect();
    let now = truth_bound(placements.clone());
    placements.push(TargetPlacement::from_world_from_target(
        &best.positioning_from_target,
    ));
    let then = truth_bound(placements);
    assert!(
        then < 0.9 * now,
        "largest bound {now:.4} -> {then:.4} on the truth"
    );
}
