//! Closed-form RMSE on the simulated paper rig (random placements, 1 x 20
//! frames and 3 x 100 frames averaged over placements), for the README's
//! comparison table. `cargo run --release --example closed_form_paper`

use dual_lidar_calib::evaluate::{monte_carlo, rmse};
use dual_lidar_calib::geometry::pose_error;
use dual_lidar_calib::pipeline::{solve_capture, PipelineSettings};
use dual_lidar_calib::sim::{simulate, SimConfig};
use dual_lidar_calib::solve::{combine_placements, ZPolicy};

fn main() -> anyhow::Result<()> {
    let report = monte_carlo(
        &SimConfig::paper(),
        300,
        20_000,
        &PipelineSettings::default(),
    )?;
    let r = report.auto_rmse();
    println!("closed form, paper rig, 1x20, {} runs: x {:.2} mm, y {:.2} mm, roll {:.2} mrad, pitch {:.2} mrad, yaw {:.2} mrad",
        report.runs, r[0] * 1e3, r[1] * 1e3, r[3] * 1e3, r[4] * 1e3, r[5] * 1e3);
    let mut errors = Vec::new();
    for k in 0..100u64 {
        let sim = simulate(&SimConfig {
            seed: 30_000 + k,
            frames: 100,
            placements: 3,
            ..SimConfig::paper()
        })?;
        let truth = sim.positioning_from_acquisition;
        let mut settings = PipelineSettings::default();
        settings.solve.z = ZPolicy::Measured(truth.translation.vector.z);
        let poses: Vec<_> = sim
            .captures
            .iter()
            .filter_map(|c| solve_capture(&c.capture, None, &sim.rough, &settings).ok())
            .map(|(_, s)| s.positioning_from_acquisition)
            .collect();
        if let Some(c) = combine_placements(&poses) {
            errors.push(pose_error(&c.positioning_from_acquisition, &truth));
        }
    }
    let r = rmse(&errors);
    println!("closed form mean, paper rig, 3x100, {} runs: x {:.2} mm, y {:.2} mm, roll {:.2} mrad, pitch {:.2} mrad, yaw {:.2} mrad",
        errors.len(), r[0] * 1e3, r[1] * 1e3, r[3] * 1e3, r[4] * 1e3, r[5] * 1e3);
    Ok(())
}
