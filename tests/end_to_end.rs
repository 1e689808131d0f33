//! End-to-end: simulated captures with known truth through the whole
//! pipeline (averaging, segmentation, auto-assignment, closed form).

use dual_lidar_calib::evaluate::{monte_carlo, solve_with_true_labels};
use dual_lidar_calib::geometry::pose_error;
use dual_lidar_calib::pipeline::{solve_capture, PipelineSettings};
use dual_lidar_calib::sim::{simulate, SimConfig};
use dual_lidar_calib::solve::ZPolicy;
use proptest::prelude::*;

fn settings_with_true_z(truth_z: f64) -> PipelineSettings {
    let mut s = PipelineSettings::default();
    s.solve.z = ZPolicy::Measured(truth_z);
    s
}

fn noise_free(seed: u64, paper: bool) -> SimConfig {
    SimConfig {
        seed,
        frames: 1,
        placements: 1,
        noise: false,
        paper,
        ..SimConfig::paper()
    }
}

fn assert_exact(err: [f64; 6], what: &str) {
    for (i, e) in err.iter().enumerate() {
        assert!(
            e.abs() < 1e-6,
            "{what}: axis {i} off by {e:e} (all: {err:?})"
        );
    }
}

#[test]
fn noise_free_paper_rig_is_recovered_exactly() {
    let sim = simulate(&noise_free(7, true)).unwrap();
    let truth = sim.positioning_from_acquisition;
    let settings = settings_with_true_z(truth.translation.vector.z);
    for capture in &sim.captures {
        let (_, solution) = solve_capture(&capture.capture, None, &sim.rough, &settings).unwrap();
        assert_exact(
            pose_error(&solution.positioning_from_acquisition, &truth),
            "auto",
        );
        assert!(
            solution.f_cop_after.all < 1e-6,
            "{:?}",
            solution.f_cop_after
        );
        assert!(
            solution.f_cop_before.all > 1e-3,
            "{:?}",
            solution.f_cop_before
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    /// Random rigs, random rough errors, random placements, no noise: the
    /// pose comes back to 1e-6 m / 1e-6 rad, with true labels and with the
    /// automatic segmentation and assignment.
    #[test]
    fn noise_free_random_rigs_are_recovered_exactly(seed in 0u64..1_000_000) {
        let sim = simulate(&noise_free(seed, false)).unwrap();
        let truth = sim.positioning_from_acquisition;
        let settings = settings_with_true_z(truth.translation.vector.z);
        let capture = &sim.captures[0];
        let labelled = solve_with_true_labels(capture, &sim.rough, &settings).unwrap();
        let err = pose_error(&labelled.positioning_from_acquisition, &truth);
        for e in err { prop_assert!(e.abs() < 1e-6, "true labels: {:?}", err); }
        let (_, auto) = solve_capture(&capture.capture, None, &sim.rough, &settings).unwrap();
        let err = pose_error(&auto.positioning_from_acquisition, &truth);
        for e in err { prop_assert!(e.abs() < 1e-6, "auto: {:?}", err); }
    }
}

/// The acceptance numbers at 1 cm-class noise, 20 frames, clutter:
/// auto-assignment succeeds on >= 98 % of 50 captures, and its RMSE per
/// axis is within 1.3x of the same solver fed the true labels.
fn assert_auto_close_to_true_labels(paper: bool, first_seed: u64) {
    let base = SimConfig {
        paper,
        ..SimConfig::paper()
    };
    let report = monte_carlo(&base, 50, first_seed, &PipelineSettings::default()).unwrap();
    assert!(
        report.success_rate() >= 0.98,
        "auto success {}/{}: {:?}",
        report.auto_successes,
        report.runs,
        report.failures
    );
    assert!(
        report.auto_correct * 100 >= report.runs * 98,
        "correct {}",
        report.auto_correct
    );
    let auto = report.auto_rmse();
    let truth = report.truth_rmse();
    // x, y, roll, pitch, yaw (z is given as measured here).
    for i in [0usize, 1, 3, 4, 5] {
        assert!(
            auto[i] <= 1.3 * truth[i],
            "axis {i}: auto RMSE {:e} vs true-label RMSE {:e}",
            auto[i],
            truth[i]
        );
    }
}

#[test]
fn auto_assignment_loses_almost_nothing_on_random_rigs() {
    assert_auto_close_to_true_labels(false, 1000);
}

#[test]
fn auto_assignment_loses_almost_nothing_on_the_paper_rig() {
    assert_auto_close_to_true_labels(true, 5000);
}

/// The joint refinement keeps an exact answer exact (it is seeded by the
/// closed form and must not drift), and reports a near-zero uncertainty.
#[test]
fn noise_free_refinement_stays_exact() {
    use dual_lidar_calib::pipeline::{analyse_capture, PlacementAnalysis};
    use dual_lidar_calib::refine::{refine, RefineSettings};
    use dual_lidar_calib::solve::{combine_placements, solve_placement, PlacementSolution};
    let sim = simulate(&SimConfig {
        placements: 3,
        ..noise_free(11, true)
    })
    .unwrap();
    let truth = sim.positioning_from_acquisition;
    let settings = settings_with_true_z(truth.translation.vector.z);
    let analyses: Vec<PlacementAnalysis> = sim
        .captures
        .iter()
        .map(|c| analyse_capture(&c.capture, None, &sim.rough, &settings).unwrap())
        .collect();
    let solutions: Vec<PlacementSolution> = analyses
        .iter()
        .map(|a| solve_placement(&a.face_points, &sim.rough, &settings.solve).unwrap())
        .collect();
    let seed = combine_placements(
        &solutions
            .iter()
            .map(|s| s.positioning_from_acquisition)
            .collect::<Vec<_>>(),
    )
    .unwrap()
    .positioning_from_acquisition;
    let r = refine(
        &analyses.iter().collect::<Vec<_>>(),
        &solutions.iter().collect::<Vec<_>>(),
        &seed,
        &sim.rough,
        &RefineSettings {
            z: settings.solve.z,
            ..RefineSettings::default()
        },
    )
    .unwrap();
    assert_exact(
        pose_error(&r.positioning_from_acquisition, &truth),
        "refined",
    );
    assert_eq!(r.estimated, [true, true, false, true, true, true]);
    assert!(r.sigma[2].is_none());
    assert!(r.report.converged);
}
