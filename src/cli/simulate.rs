//! The paper's "simulation platform": ray-cast lidars in a room with the target.
//! `dual-lidar-calib simulate`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;

use dual_lidar_calib::geometry::Pose;
use dual_lidar_calib::sim::{simulate, write_simulation_with, SimConfig, WriteOptions};

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Output directory (created if needed).
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of every random choice; the same seed gives the same files.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Static frames per sensor and placement.
    #[arg(long, default_value_t = 20)]
    pub frames: usize,
    /// Number of target placements (captures).
    #[arg(long, default_value_t = 3)]
    pub placements: usize,
    /// The paper's rig (x −0.33, z 0.95 m, pitch 30°) and its fixed rough-pose
    /// error; without it, a random rig and a random rough error.
    #[arg(long)]
    pub paper: bool,
    /// Exact ranges: no noise, no rounding.
    #[arg(long)]
    pub noise_free: bool,
    /// Only the target: no room, floor or platform.
    #[arg(long)]
    pub no_clutter: bool,
    /// Tilted target placements (no face horizontal or vertical), for the
    /// full 6-DoF solve; also writes each capture's assignment.json from the
    /// truth labels (the automatic assignment assumes a level target).
    #[arg(long)]
    pub tilted: bool,
    /// Write each capture's assignment.json from the truth labels (implied by --tilted).
    #[arg(long)]
    pub assignments: bool,
}

/// Runs the simulator, writes the directory and prints a summary.
pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let config = SimConfig {
        seed: args.seed,
        frames: args.frames,
        placements: args.placements,
        paper: args.paper,
        noise: !args.noise_free,
        clutter: !args.no_clutter,
        tilted: args.tilted,
        ..SimConfig::paper()
    };
    let options = WriteOptions {
        assignments: args.assignments || args.tilted,
    };
    let started = Instant::now();
    let sim = simulate(&config).context("simulation failed")?;
    let elapsed = started.elapsed();
    write_simulation_with(&args.out, &sim, &options)
        .with_context(|| format!("writing the simulation to {}", args.out.display()))?;

    let show = |label: &str, pose: &Pose| {
        let [x, y, z] = pose.xyz_m;
        let [r, p, w] = pose.rpy_rad.map(f64::to_degrees);
        println!(
            "{label:<11} xyz [{x:+.4}, {y:+.4}, {z:+.4}] m   rpy [{r:+.3}, {p:+.3}, {w:+.3}] deg"
        );
    };
    println!(
        "simulated {} {}placement(s) x {} frame(s), seed {}, {}{}, in {:.1} ms",
        sim.captures.len(),
        if config.tilted { "tilted " } else { "" },
        config.frames,
        sim.seed,
        if config.noise { "noisy" } else { "noise-free" },
        if config.clutter {
            ", with clutter"
        } else {
            ", target only"
        },
        elapsed.as_secs_f64() * 1e3
    );
    show(
        "true pose",
        &Pose::from_isometry(&sim.positioning_from_acquisition),
    );
    show("rough pose", &Pose::from_isometry(&sim.rough));
    for capture in &sim.captures {
        let p = capture.placement;
        let counts = capture
            .role_counts()
            .iter()
            .map(|(role, n)| format!("{role} {n}"))
            .collect::<Vec<_>>()
            .join(", ");
        let tilt = if p.is_tilted() {
            format!(
                ", tilted roll {:+.1} pitch {:+.1} deg, propped {:.3} m",
                p.tilt_roll_rad.to_degrees(),
                p.tilt_pitch_rad.to_degrees(),
                p.height_m
            )
        } else {
            String::new()
        };
        println!(
            "{}: vertex {:.3} m at {:+.2} deg, corner turned {:+.2} deg{tilt}; beams per face: {counts}",
            capture.name,
            p.distance_m,
            p.bearing_rad.to_degrees(),
            p.yaw_offset_rad.to_degrees()
        );
    }
    if options.assignments {
        println!("wrote each capture's assignment.json from the truth labels");
    }
    println!("wrote {}", args.out.display());
    Ok(())
}
