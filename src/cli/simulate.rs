//! The paper's "simulation platform": ray-cast lidars in a room with the target.
//! `dual-lidar-calib simulate`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;

use dual_lidar_calib::geometry::Pose;
use dual_lidar_calib::sim::{
    simulate, write_simulation_with, Realism, RealismLimits, SimConfig, WriteOptions,
};

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Simulate a drive instead of static placements: the rig looping round a
    /// 1 m cube in a room, or along a 2.2 m corridor; writes the scans, the
    /// trajectory (TUM), rough.json and drive_truth.json into --out.
    #[arg(long, value_enum)]
    pub drive: Option<DriveKind>,
    /// With --drive: the acquisition clock's offset against the trajectory (ms).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub clock_offset_ms: f64,
    /// With --drive: write the trajectory with a good 2D SLAM's error
    /// (2 mm/√s drift, 3 mm jitter) instead of the truth.
    #[arg(long)]
    pub slam_noise: bool,
    /// With --drive: its length (s; default the world's whole drive).
    #[arg(long)]
    pub duration: Option<f64>,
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
    /// truth labels unless --no-assignments (the automatic assignment
    /// handles tilted targets too).
    #[arg(long)]
    pub tilted: bool,
    /// Write each capture's assignment.json from the truth labels (implied by --tilted).
    #[arg(long)]
    pub assignments: bool,
    /// Write no assignment.json even with --tilted (for testing the
    /// automatic assignment on tilted captures).
    #[arg(long, conflicts_with = "assignments")]
    pub no_assignments: bool,
    /// Draw the effects of a real rig from the seed, as a skeptical tester
    /// would: each lidar's range offset uniform within
    /// ±--realistic-offset-max, the positioning lidar --realistic-tilt-deg
    /// off level about a random axis, each target face angle
    /// --realistic-face-error-deg off square, beam footprint with mixed
    /// pixels and incidence-dependent noise on. The explicit flags below
    /// override single effects.
    #[arg(long)]
    pub realistic: bool,
    /// Also write the placements as a ROS bag of a rig that stops at each
    /// (50 Hz positioning, 10 Hz acquisition, moving in between), by the
    /// file's extension: .mcap (zstd), .db3 (SQLite3) or .bag (ROS 1, lz4).
    #[arg(long)]
    pub bag: Option<PathBuf>,
    /// Bound of the drawn range offsets with --realistic (m).
    #[arg(long, value_name = "M", default_value_t = 0.010)]
    pub realistic_offset_max: f64,
    /// Tilt of the positioning lidar drawn with --realistic (degrees).
    #[arg(long, value_name = "DEG", default_value_t = 0.1)]
    pub realistic_tilt_deg: f64,
    /// Face-angle error drawn with --realistic (degrees, each face, random sign).
    #[arg(long, value_name = "DEG", default_value_t = 0.1)]
    pub realistic_face_error_deg: f64,
    /// Constant range offset of the positioning lidar (m; reported = true + offset).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub range_offset_positioning: Option<f64>,
    /// Constant range offset of the acquisition lidar (m).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub range_offset_acquisition: Option<f64>,
    /// Range scale error of the positioning lidar (e.g. 0.003: +3 mm per m).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub range_scale_positioning: Option<f64>,
    /// Range scale error of the acquisition lidar.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub range_scale_acquisition: Option<f64>,
    /// Tilt of the positioning lidar against the vertical: roll,pitch (degrees).
    #[arg(
        long,
        value_name = "R,P",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub positioning_tilt_deg: Option<Vec<f64>>,
    /// The target's face-angle errors ab,ac,bc (degrees; refine::TargetShape's
    /// convention: ab tilts n_A toward n_B, ac n_A toward n_C, bc n_C toward n_B).
    #[arg(
        long,
        value_name = "AB,AC,BC",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub face_angle_error_deg: Option<Vec<f64>>,
    /// Beams as cones of the sensors' divergence, with mixed pixels
    /// (LMS111: flip between surfaces, URG-04LX: average).
    #[arg(long)]
    pub footprint: bool,
    /// Range noise growing with the incidence angle (sigma / cos, at most 4x).
    #[arg(long)]
    pub incidence_noise: bool,
}

impl SimulateArgs {
    /// The realism these arguments ask for: drawn from the seed with
    /// `--realistic`, then each explicit flag applied over it.
    pub fn realism(&self) -> anyhow::Result<Realism> {
        let mut realism = if self.realistic {
            let limits = RealismLimits {
                range_offset_m: self.realistic_offset_max,
                positioning_tilt_rad: self.realistic_tilt_deg.to_radians(),
                face_angle_error_rad: self.realistic_face_error_deg.to_radians(),
                ..RealismLimits::default()
            };
            for (name, v) in [
                ("--realistic-offset-max", limits.range_offset_m),
                ("--realistic-tilt-deg", limits.positioning_tilt_rad),
                ("--realistic-face-error-deg", limits.face_angle_error_rad),
            ] {
                anyhow::ensure!(
                    v.is_finite() && v >= 0.0,
                    "{name} must be a finite number >= 0"
                );
            }
            Realism::for_seed(self.seed, &limits)
        } else {
            Realism::default()
        };
        if let Some(v) = self.range_offset_positioning {
            realism.range_offset_m[0] = v;
        }
        if let Some(v) = self.range_offset_acquisition {
            realism.range_offset_m[1] = v;
        }
        if let Some(v) = self.range_scale_positioning {
            realism.range_scale[0] = v;
        }
        if let Some(v) = self.range_scale_acquisition {
            realism.range_scale[1] = v;
        }
        if let Some(v) = &self.positioning_tilt_deg {
            anyhow::ensure!(v.len() == 2, "--positioning-tilt-deg takes R,P");
            realism.positioning_tilt_rad = [v[0].to_radians(), v[1].to_radians()];
        }
        if let Some(v) = &self.face_angle_error_deg {
            anyhow::ensure!(v.len() == 3, "--face-angle-error-deg takes AB,AC,BC");
            realism.face_angle_error_rad =
                [v[0].to_radians(), v[1].to_radians(), v[2].to_radians()];
        }
        realism.footprint |= self.footprint;
        realism.incidence_noise |= self.incidence_noise;
        realism.validate()?;
        Ok(realism)
    }
}

/// Runs the simulator, writes the directory and prints a summary.
/// The drives `simulate --drive` knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DriveKind {
    CubeRoom,
    Corridor,
}

fn run_drive(args: &SimulateArgs, kind: DriveKind) -> anyhow::Result<()> {
    use dual_lidar_calib::sim::drive::{
        simulate_drive, write_drive_dir, DriveConfig, TrajectoryNoise,
    };
    let mut config = match kind {
        DriveKind::CubeRoom => DriveConfig::cube_room(),
        DriveKind::Corridor => DriveConfig::corridor(),
    };
    config.seed = args.seed;
    config.noise = !args.noise_free;
    config.acquisition_clock_offset_s = args.clock_offset_ms * 1e-3;
    config.trajectory_noise = args.slam_noise.then(TrajectoryNoise::typical);
    config.duration_s = args.duration;
    let started = Instant::now();
    let drive = simulate_drive(&config).context("drive simulation failed")?;
    let elapsed = started.elapsed();
    write_drive_dir(&args.out, &drive)
        .with_context(|| format!("writing the drive to {}", args.out.display()))?;
    let (t0, t1) = drive.trajectory_truth.span_s();
    println!(
        "simulated a {:?} drive: {:.1} s, {} positioning + {} acquisition scans, in {:.0} ms",
        kind,
        t1 - t0,
        drive.positioning.frames.len(),
        drive.acquisition.frames.len(),
        elapsed.as_secs_f64() * 1e3
    );
    println!(
        "wrote {} (positioning.json, acquisition.json, trajectory.tum, rough.json, drive_truth.json)",
        args.out.display()
    );
    Ok(())
}

pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    if let Some(kind) = args.drive {
        return run_drive(&args, kind);
    }
    let realism = args.realism()?;
    let config = SimConfig {
        seed: args.seed,
        frames: args.frames,
        placements: args.placements,
        paper: args.paper,
        noise: !args.noise_free,
        clutter: !args.no_clutter,
        tilted: args.tilted,
        realism,
        ..SimConfig::paper()
    };
    let options = WriteOptions {
        assignments: (args.assignments || args.tilted) && !args.no_assignments,
    };
    let started = Instant::now();
    let sim = simulate(&config).context("simulation failed")?;
    let elapsed = started.elapsed();
    write_simulation_with(&args.out, &sim, &options)
        .with_context(|| format!("writing the simulation to {}", args.out.display()))?;
    if let Some(bag) = &args.bag {
        write_bag(bag, &sim)?;
    }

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
    let effects = sim.realism.describe();
    if effects.is_empty() {
        println!("real-rig effects: none (the ideal simulator)");
    } else {
        println!("real-rig effects:");
        for line in effects {
            println!("  {line}");
        }
        if sim.realism.footprint {
            println!(
                "  beam divergence: positioning {:.1} mrad ({:?}), acquisition {:.1} mrad ({:?})",
                sim.positioning.beam_divergence_rad * 1e3,
                sim.positioning.mixed_pixel,
                sim.acquisition.beam_divergence_rad * 1e3,
                sim.acquisition.mixed_pixel
            );
        }
    }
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

/// The simulated placements as the bag a real rig would have recorded.
fn write_bag(
    path: &std::path::Path,
    sim: &dual_lidar_calib::sim::Simulation,
) -> anyhow::Result<()> {
    use dual_lidar_calib::bag::ros1::Ros1Compression;
    use dual_lidar_calib::bag::write::{write_drive, BagKind, DriveSpec, McapCompression};
    let kind = match path.extension().and_then(|e| e.to_str()) {
        Some("mcap") => BagKind::Mcap(McapCompression::Zstd),
        Some("db3") => BagKind::Sqlite,
        Some("bag") => BagKind::Ros1(Ros1Compression::Lz4),
        _ => anyhow::bail!(
            "{}: --bag wants a .mcap, .db3 or .bag file name",
            path.display()
        ),
    };
    let captures: Vec<_> = sim.captures.iter().map(|c| c.capture.clone()).collect();
    let spec = DriveSpec::default();
    let stills = write_drive(path, kind, &captures, &spec)
        .with_context(|| format!("writing the bag {}", path.display()))?;
    println!(
        "bag {}: {} still windows of {:.0} s on {} and {}",
        path.display(),
        stills.len(),
        spec.still_s,
        spec.positioning_topic,
        spec.acquisition_topic
    );
    Ok(())
}
