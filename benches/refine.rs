//! The joint refinement: its run time for 3 placements x 100 frames (one
//! core), and a Monte-Carlo table of RMSE against the Cramér–Rao bound per
//! axis for the cases of `sim::monte_carlo::report_cases`.
//! `cargo bench --bench refine` (`REFINE_RUNS=<n>` caps the runs per case).

use std::hint::black_box;

use criterion::{criterion_group, Criterion};
use dual_lidar_calib::sim::monte_carlo::{
    markdown_table, monte_carlo_case, prepare_run, report_cases, RefineCase,
};

fn bench_refine(c: &mut Criterion) {
    let mut group = c.benchmark_group("refine");
    let level = RefineCase {
        estimate_shape: Some(false),
        ..RefineCase::level(3, 100)
    };
    let tilted = RefineCase {
        estimate_shape: Some(false),
        ..RefineCase::tilted(3, 100)
    };
    for (name, case) in [("level_3x100", level), ("full_6dof_tilted_3x100", tilted)] {
        let prepared = match prepare_run(&case, 1) {
            Ok(p) => p,
            Err(e) => panic!("{name}: {e}"),
        };
        group.bench_function(name, |b| b.iter(|| black_box(prepared.refine().is_ok())));
    }
    group.finish();
}

fn print_monte_carlo() {
    let cap: Option<usize> = std::env::var("REFINE_RUNS")
        .ok()
        .and_then(|v| v.parse().ok());
    let threads = std::thread::available_parallelism().map_or(1, usize::from);
    let mut summaries = Vec::new();
    for (case, runs) in report_cases() {
        let runs = cap.map_or(runs, |c| c.min(runs));
        let (summary, _) = monte_carlo_case(&case, runs, 1, threads);
        for f in &summary.failures {
            println!("{}: {f}", case.name);
        }
        println!(
            "{}: {} runs, refine {:.1} ms mean, {:.1} ms max ({threads} threads)",
            case.name,
            summary.runs,
            summary.mean_refine_time.as_secs_f64() * 1e3,
            summary.max_refine_time.as_secs_f64() * 1e3
        );
        summaries.push(summary);
    }
    println!("\n{}", markdown_table(&summaries));
}

criterion_group!(benches, bench_refine);

fn main() {
    // `cargo bench` passes `--bench`; a plain run of the binary (e.g. under
    // `cargo test --benches`) only checks that it starts.
    if std::env::args().any(|a| a == "--bench") {
        print_monte_carlo();
        benches();
        Criterion::default().configure_from_args().final_summary();
    }
}
