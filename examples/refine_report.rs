//! Prints the refinement's accuracy table for the README: Monte-Carlo RMSE
//! against the Cramér–Rao bound per axis (mm, mrad) on the simulated paper
//! rig, through the pipeline as a user runs it.
//! `cargo run --release --example refine_report [RUNS]` (RUNS caps the runs per case).

use dual_lidar_calib::sim::monte_carlo::{markdown_table, monte_carlo_case, report_cases};

fn main() {
    let cap: Option<usize> = std::env::args().nth(1).and_then(|a| a.parse().ok());
    let threads = std::thread::available_parallelism().map_or(1, usize::from);
    let mut summaries = Vec::new();
    for (case, runs) in report_cases() {
        let runs = cap.map_or(runs, |c| c.min(runs));
        let (summary, _) = monte_carlo_case(&case, runs, 1, threads);
        for f in &summary.failures {
            eprintln!("{}: {f}", case.name);
        }
        summaries.push(summary);
    }
    println!(
        "Paper rig (LMS111 σ 12 mm, URG-04LX-UG01 σ 10 mm, 1 mm rounding, room clutter), random"
    );
    println!(
        "placements per run; level cases auto-assigned with z given as measured; 6-DoF cases with"
    );
    println!("the truth-derived assignment. Bound = Cramér–Rao bound of each run's geometry (RMS over runs);");
    println!("RMSE / bound = sqrt(mean (error / bound)²); paired = the same with the efficient estimator's");
    println!("error on the same noise as a control variate; σ calibration = 1 / sqrt(mean (error / reported σ)²).");
    println!();
    print!("{}", markdown_table(&summaries));
}
