//! Issue 7 §5: 6-DoF with the range offsets estimated, on rigs that behave
//! like real ones (offsets up to ±20 mm, the positioning lidar up to 0.5°
//! off level, beam footprints with mixed pixels, incidence-dependent noise),
//! through the one entry point, with automatic assignment. Every pose axis
//! and both offsets within 2× the Cramér–Rao bound of that model (offsets
//! as unknowns), and the reported sigma honest: RMS(error / sigma) in
//! 0.6–1.6 per axis. `cargo test --test real_rig -- --nocapture` prints the table.

use dual_lidar_calib::calibrate::{calibrate, CalibrationInput, CalibrationSettings};
use dual_lidar_calib::geometry::Pose;
use dual_lidar_calib::refine::RefineMode;
use dual_lidar_calib::sim::{
    cramer_rao_bound_with, simulate, BoundOptions, Realism, RealismLimits, SimConfig,
};

const RIGS: u64 = 16;
const NAMES: [&str; 8] = [
    "x", "y", "z", "roll", "pitch", "yaw", "offset P", "offset A",
];

struct Run {
    error: [f64; 8],
    sigma: [f64; 8],
    bound: [f64; 8],
}

fn run(seed: u64) -> Run {
    let limits = RealismLimits {
        range_offset_m: 0.020,
        positioning_tilt_rad: 0.5f64.to_radians(),
        face_angle_error_rad: 0.0,
        ..RealismLimits::default()
    };
    let mut config = SimConfig {
        seed,
        frames: 60,
        placements: 6,
        tilted: true,
        paper: false,
        ..SimConfig::paper()
    };
    config.realism = Realism::for_seed(seed, &limits);
    let sim = simulate(&config).expect("simulation");
    let captures: Vec<_> = sim.captures.iter().map(|c| c.capture.clone()).collect();
    // No assignment files: the automatic assignment for tilted targets.
    let inputs: Vec<CalibrationInput> = captures
        .iter()
        .map(|c| CalibrationInput::new(None, c, None))
        .collect();
    let settings = CalibrationSettings {
        mode: RefineMode::Full6Dof,
        estimate_range_offsets: true,
        checks_and_advice: false,
        ..CalibrationSettings::default()
    };
    let c = calibrate(&inputs, &sim.rough, None, &settings).expect("6-DoF calibration");
    let r = c.refinement.expect("refined");
    let est = Pose::from_isometry(&r.positioning_from_acquisition);
    let tru = Pose::from_isometry(&sim.positioning_from_acquisition);
    let total = r.budget.total_sigma();
    let offsets = config.realism.range_offset_m;
    let mut error = [0.0; 8];
    let mut sigma = [0.0; 8];
    for i in 0..3 {
        error[i] = est.xyz_m[i] - tru.xyz_m[i];
        error[i + 3] = est.rpy_rad[i] - tru.rpy_rad[i];
    }
    sigma[..6].copy_from_slice(&total);
    for k in 0..2 {
        let (v, s) = r.range_offsets_m[k].expect("offset estimated");
        error[6 + k] = v - offsets[k];
        sigma[6 + k] = s;
    }
    let b = cramer_rao_bound_with(
        &sim,
        &BoundOptions {
            frames: 60,
            mode: RefineMode::Full6Dof,
            shape: false,
            range_offsets: true,
            per_beam_sigma: true,
        },
    )
    .expect("bound");
    let mut bound = [0.0; 8];
    for (i, s) in b.extrinsic.sigma.iter().enumerate() {
        bound[i] = s.expect("all six estimated");
    }
    let ob = b.range_offset_sigma_m.expect("offset bound");
    bound[6] = ob[0];
    bound[7] = ob[1];
    Run {
        error,
        sigma,
        bound,
    }
}

#[test]
fn six_dof_with_offsets_reaches_twice_the_bound_and_reports_honest_sigma() {
    let runs: Vec<Run> = (1..=RIGS).map(run).collect();
    let n = runs.len() as f64;
    let mut failures = Vec::new();
    eprintln!("| axis | RMSE | bound (RMS) | RMSE / bound | RMS(error / σ) |");
    eprintln!("|---|---:|---:|---:|---:|");
    for (i, name) in NAMES.iter().enumerate() {
        let rmse = (runs.iter().map(|r| r.error[i].powi(2)).sum::<f64>() / n).sqrt();
        let bound = (runs.iter().map(|r| r.bound[i].powi(2)).sum::<f64>() / n).sqrt();
        let z = (runs
            .iter()
            .map(|r| (r.error[i] / r.sigma[i]).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        let (k, unit) = if (3..6).contains(&i) {
            (1e3, "mrad")
        } else {
            (1e3, "mm")
        };
        eprintln!(
            "| {} | {:.2} {unit} | {:.2} {unit} | {:.2} | {:.2} |",
            name,
            rmse * k,
            bound * k,
            rmse / bound,
            z
        );
        if rmse > 2.0 * bound {
            failures.push(format!("{name}: RMSE {:.2}× the bound", rmse / bound));
        }
        if !(0.6..=1.6).contains(&z) {
            failures.push(format!("{name}: RMS(error/σ) {z:.2}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("; "));
}

/// The tester, level mode: 8 random rigs, 3 level placements × 100
/// frames, z given, offsets within ±10 mm, P 0.1° off level, faces 0.1° off
/// square, footprints and incidence noise. The statistical sigma alone was
/// beaten 14× before; every error must now lie within 3 total sigma, and
/// the statistical sigma must be seen to be too small on some axis.
#[test]
fn level_mode_on_real_rigs_stays_within_its_total_sigma() {
    let mut beaten_statistical = 0;
    for seed in 1..=8u64 {
        let mut config = SimConfig {
            seed,
            frames: 100,
            placements: 3,
            paper: false,
            ..SimConfig::paper()
        };
        config.realism = Realism::for_seed(seed, &RealismLimits::default());
        let sim = simulate(&config).expect("simulation");
        let captures: Vec<_> = sim.captures.iter().map(|c| c.capture.clone()).collect();
        let inputs: Vec<CalibrationInput> = captures
            .iter()
            .map(|c| CalibrationInput::new(None, c, None))
            .collect();
        let mut settings = CalibrationSettings {
            checks_and_advice: false,
            ..CalibrationSettings::default()
        };
        settings.pipeline.solve.z = dual_lidar_calib::solve::ZPolicy::Measured(
            sim.positioning_from_acquisition.translation.vector.z,
        );
        let c = calibrate(&inputs, &sim.rough, None, &settings).expect("level calibration");
        let r = c.refinement.expect("refined");
        let est = Pose::from_isometry(&r.positioning_from_acquisition);
        let tru = Pose::from_isometry(&sim.positioning_from_acquisition);
        let total = r.budget.total_sigma();
        for i in [0, 1, 3, 4, 5] {
            let e = if i < 3 {
                est.xyz_m[i] - tru.xyz_m[i]
            } else {
                est.rpy_rad[i - 3] - tru.rpy_rad[i - 3]
            };
            assert!(
                e.abs() < 3.0 * total[i],
                "rig {seed}, axis {i}: error {e:.5} vs total sigma {:.5}",
                total[i]
            );
            if e.abs() > 3.0 * r.sigma[i].unwrap_or(f64::INFINITY) {
                beaten_statistical += 1;
            }
        }
    }
    assert!(
        beaten_statistical > 0,
        "these rigs should show the statistical sigma alone is not enough"
    );
}
