//! Prints the accuracy tables of the README: Monte-Carlo auto vs true
//! labels, and the paper's Table 1 reproduced on the simulated paper rig.
//! `cargo run --release --example report [RUNS]`

use dual_lidar_calib::evaluate::{monte_carlo, paper_table1};
use dual_lidar_calib::pipeline::PipelineSettings;
use dual_lidar_calib::sim::SimConfig;

fn main() -> anyhow::Result<()> {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(50);
    let base = SimConfig {
        paper: false,
        ..SimConfig::paper()
    };
    let report = monte_carlo(&base, runs, 1000, &PipelineSettings::default())?;
    println!(
        "Monte Carlo: {} random rigs, 1 placement, 20 frames, LMS111 σ 12 mm + URG-04LX σ 10 mm, room clutter",
        report.runs
    );
    println!(
        "auto-assignment: solved {}/{} ({:.0} %), picked the true faces {}/{}",
        report.auto_successes,
        report.runs,
        100.0 * report.success_rate(),
        report.auto_correct,
        report.runs
    );
    for f in &report.failures {
        println!("  failed: {f}");
    }
    let a = report.auto_rmse();
    let t = report.truth_rmse();
    println!();
    println!("| axis | RMSE, automatic | RMSE, true labels | ratio |");
    println!("|---|---|---|---|");
    for (i, name) in ["x", "y", "z", "roll", "pitch", "yaw"].iter().enumerate() {
        if i == 2 {
            continue; // z is not observable; given as measured
        }
        let unit = if i < 3 { "mm" } else { "mrad" };
        println!(
            "| {name} | {:.2} {unit} | {:.2} {unit} | {:.3} |",
            a[i] * 1e3,
            t[i] * 1e3,
            a[i] / t[i]
        );
    }
    for frames in [1usize, 20] {
        println!();
        println!("Table 1 on the simulated paper rig, {frames} frame(s) per capture (z kept from the rough pose):");
        println!();
        println!("| run | setup | X / m | Y / m | Z / m | Roll / 1e-5 rad | Pitch / rad | Yaw / 1e-4 rad | f_cop / mm | x err / mm | y err / mm | pitch err / mrad |");
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
        for row in paper_table1(frames, 77)? {
            let p = &row.pose;
            println!(
                "| {} | {} | {:.4} | {:.4} | {:.4} | {:+.2} | {:.4} | {:+.2} | {:.4} | {:+.1} | {:+.1} | {:+.2} |",
                row.run,
                row.setup,
                p.xyz_m[0],
                p.xyz_m[1],
                p.xyz_m[2],
                p.rpy_rad[0] * 1e5,
                p.rpy_rad[1],
                p.rpy_rad[2] * 1e4,
                row.f_cop_m * 1e3,
                row.error[0] * 1e3,
                row.error[1] * 1e3,
                row.error[4] * 1e3
            );
        }
    }
    Ok(())
}
