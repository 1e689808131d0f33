//! `dual-lidar-calib solve`: solve each capture, report each, combine,
//! write the result file atomically.

use std::path::PathBuf;

use anyhow::Context;
use dual_lidar_calib::advise::{next_placement, AdviceSetup};
use dual_lidar_calib::geometry::Pose;
use dual_lidar_calib::io::result_file::{
    result_file, result_file_full, with_refinement, write_result, ResultFile,
};
use dual_lidar_calib::io::{load_capture_dir, read_rough_pose};
use dual_lidar_calib::pipeline::{
    analyse_capture, combine, solve_capture, Calibration, PipelineSettings, PlacementAnalysis,
    PlacementOutcome,
};
use dual_lidar_calib::refine::{refine, sensor_sigma_m, RefineMode, RefineSettings, Refinement};
use dual_lidar_calib::scan::SensorRole;
use dual_lidar_calib::segment::SegmentMethod;
use dual_lidar_calib::solve::PlacementSolution;
use dual_lidar_calib::solve::{Coplanarity, ZPolicy};
use nalgebra::Isometry3;

/// Arguments of `solve`.
#[derive(Debug, clap::Args)]
pub struct SolveArgs {
    /// Capture directories, one per target placement (positioning.json +
    /// acquisition.json [+ assignment.json]).
    #[arg(required = true)]
    pub captures: Vec<PathBuf>,
    /// Rough pose file ({"xyz": [..], "rpy": [..]} or {"matrix": [[..]]}).
    #[arg(long)]
    pub rough: PathBuf,
    /// Result file to write (written atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// Measured relative height z (m); without it the rough z is kept.
    #[arg(long, allow_negative_numbers = true)]
    pub z: Option<f64>,
    /// Segmentation distance threshold h0 (m).
    #[arg(long)]
    pub h0: Option<f64>,
    /// Segmentation rule: the robust one (default) or the paper's breakpoint rule.
    #[arg(long, value_enum, default_value_t = Segmenter::Robust)]
    pub segmenter: Segmenter,
    /// Fewest points accepted on a face.
    #[arg(long, default_value_t = 10)]
    pub min_points: usize,
    /// Leave out placements that fail (reported) instead of stopping.
    #[arg(long)]
    pub skip_failed: bool,
    /// Only the paper's closed form (mean over placements), no joint refinement.
    #[arg(long)]
    pub no_refine: bool,
    /// `level`: the paper's setup (z held); `6dof`: tilted target placements,
    /// all six axes estimated (needs assignment.json per capture or a clear view).
    #[arg(long, value_enum, default_value_t = Mode::Level)]
    pub mode: Mode,
    /// Leave placement N (1-based, in the order given) out of the solve; repeatable.
    #[arg(long, value_name = "N")]
    pub exclude: Vec<usize>,
    /// Estimate the target's three face angles in the refinement (needs
    /// several placements turned well apart).
    #[arg(long)]
    pub estimate_target_angles: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    Level,
    #[value(name = "6dof")]
    SixDof,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Segmenter {
    Robust,
    Paper,
}

fn settings(args: &SolveArgs) -> anyhow::Result<PipelineSettings> {
    let mut settings = PipelineSettings::default();
    if let Some(h0) = args.h0 {
        anyhow::ensure!(
            h0.is_finite() && h0 > 0.0,
            "--h0 must be a positive number of metres, got {h0}"
        );
        settings.segment.h0_m = h0;
    }
    settings.segment.method = match args.segmenter {
        Segmenter::Robust => SegmentMethod::Robust,
        Segmenter::Paper => SegmentMethod::Paper,
    };
    if let Some(z) = args.z {
        anyhow::ensure!(
            z.is_finite() && z.abs() < 100.0,
            "--z must be a height in metres, got {z}"
        );
        settings.solve.z = ZPolicy::Measured(z);
    }
    anyhow::ensure!(args.min_points >= 2, "--min-points must be at least 2");
    settings.solve.min_points_per_face = args.min_points;
    Ok(settings)
}

fn refine_settings(args: &SolveArgs, settings: &PipelineSettings) -> RefineSettings {
    RefineSettings {
        mode: match args.mode {
            Mode::Level => RefineMode::Level,
            Mode::SixDof => RefineMode::Full6Dof,
        },
        z: settings.solve.z,
        estimate_shape: Some(args.estimate_target_angles),
        ..RefineSettings::default()
    }
}

/// The captures to solve, with the 1-based numbers left out.
fn selected(args: &SolveArgs) -> anyhow::Result<(Vec<&PathBuf>, Vec<usize>)> {
    for &n in &args.exclude {
        anyhow::ensure!(
            n >= 1 && n <= args.captures.len(),
            "--exclude {n}: there are placements 1 to {}",
            args.captures.len()
        );
    }
    let used: Vec<&PathBuf> = args
        .captures
        .iter()
        .enumerate()
        .filter(|(i, _)| !args.exclude.contains(&(i + 1)))
        .map(|(_, p)| p)
        .collect();
    anyhow::ensure!(
        !used.is_empty(),
        "every placement is excluded; nothing to solve"
    );
    let mut excluded = args.exclude.clone();
    excluded.sort_unstable();
    excluded.dedup();
    Ok((used, excluded))
}

/// Prefixes the capture directory unless the error already names a file in it.
fn in_capture(err: anyhow::Error, dir: &std::path::Path) -> anyhow::Error {
    if err.to_string().starts_with(&dir.display().to_string()) {
        err
    } else {
        err.context(dir.display().to_string())
    }
}

pub fn run(args: SolveArgs) -> anyhow::Result<()> {
    let settings = settings(&args)?;
    let rough = read_rough_pose(&args.rough)?;
    if args.mode == Mode::SixDof {
        return run_full(&args, &settings, &rough);
    }
    let (captures, excluded) = selected(&args)?;
    let mut outcomes: Vec<PlacementOutcome> = Vec::new();
    let mut failures = 0usize;
    for dir in captures {
        let solved = load_capture_dir(dir)
            .map_err(anyhow::Error::from)
            .and_then(|loaded| {
                solve_capture(
                    &loaded.capture,
                    loaded.assignment.as_ref(),
                    &rough,
                    &settings,
                )
                .map_err(anyhow::Error::from)
                .map(|(analysis, solution)| PlacementOutcome {
                    source: Some(loaded.dir.clone()),
                    analysis,
                    solution,
                })
            });
        match solved {
            Ok(outcome) => outcomes.push(outcome),
            Err(err) if args.skip_failed => {
                failures += 1;
                println!("{}: skipped: {err}", dir.display());
            }
            // Loader errors already name the file; solver errors do not.
            Err(err) => return Err(in_capture(err, dir)),
        }
    }
    anyhow::ensure!(
        !outcomes.is_empty(),
        "no placement could be solved ({failures} failed); nothing written"
    );
    let calibration = combine(outcomes)?;
    let mut result = result_file(&calibration, &rough, Some(&args.rough), &settings);
    if !args.no_refine {
        let analyses: Vec<_> = calibration.placements.iter().map(|p| &p.analysis).collect();
        let solutions: Vec<_> = calibration.placements.iter().map(|p| &p.solution).collect();
        let refine_settings = refine_settings(&args, &settings);
        let mut refinement = refine(
            &analyses,
            &solutions,
            &calibration.combined.positioning_from_acquisition,
            &rough,
            &refine_settings,
        )
        .context("joint refinement")?;
        if !args.estimate_target_angles && analyses.len() >= 3 {
            refinement.notes.extend(target_check(
                &analyses,
                &solutions,
                &calibration,
                &rough,
                &refine_settings,
            ));
        }
        refinement
            .notes
            .extend(advice_note(&analyses, &refinement, &refine_settings));
        let used: Vec<usize> = (0..calibration.placements.len()).collect();
        result = with_refinement(result, &calibration, &refinement, &used, &excluded);
    }
    print_summary(&result, &Pose::from_isometry(&rough));
    write_result(&args.out, &result).with_context(|| "writing the result".to_string())?;
    println!("wrote {}", args.out.display());
    Ok(())
}

/// With 3+ placements, a second solve with the face angles free: warns when
/// the target looks out of square by more than the tolerance and 3 sigma.
fn target_check(
    analyses: &[&PlacementAnalysis],
    solutions: &[&PlacementSolution],
    calibration: &Calibration,
    rough: &Isometry3<f64>,
    settings: &RefineSettings,
) -> Vec<String> {
    let free = RefineSettings {
        estimate_shape: Some(true),
        ..*settings
    };
    let Ok(r) = refine(
        analyses,
        solutions,
        &calibration.combined.positioning_from_acquisition,
        rough,
        &free,
    ) else {
        return Vec::new();
    };
    let Some(shape) = r.shape else {
        return Vec::new();
    };
    ["A|B", "A|C", "B|C"]
        .iter()
        .zip(shape.dihedral_rad.iter().zip(shape.sigma_rad))
        .filter(|(_, (angle, sigma))| {
            let off = (**angle - std::f64::consts::FRAC_PI_2).abs();
            off > settings.face_angle_tolerance_rad && off > 3.0 * sigma
        })
        .map(|(name, (angle, sigma))| {
            format!(
                "target faces {name} seem to meet at {:.2}° ± {:.2}°, not 90°: check the target or solve with --estimate-target-angles",
                angle.to_degrees(),
                sigma.to_degrees()
            )
        })
        .collect()
}

/// Which further placement would shrink the largest bound, in words: the
/// paper's lidar models with this capture's frames and noise, the floor
/// just below the lowest estimated face C.
fn advice_note(
    analyses: &[&PlacementAnalysis],
    refinement: &Refinement,
    settings: &RefineSettings,
) -> Option<String> {
    let first = analyses.first()?;
    let mut setup = AdviceSetup::paper();
    setup.frames = first.positioning.averaged.n_frames.max(1);
    setup.sigma_m = [
        sensor_sigma_m(first, SensorRole::Positioning),
        sensor_sigma_m(first, SensorRole::Acquisition),
    ];
    setup.shape = refinement.shape.is_some();
    let targets: Vec<Isometry3<f64>> = refinement
        .placements
        .iter()
        .map(|d| d.positioning_from_target)
        .collect();
    let lowest = targets
        .iter()
        .map(|t| t.translation.vector.z)
        .fold(f64::INFINITY, f64::min);
    setup.floor_z_m = lowest.is_finite().then_some(lowest - 0.02);
    match next_placement(
        &setup,
        &refinement.positioning_from_acquisition,
        &targets,
        settings.mode,
    ) {
        Ok(advice) => advice
            .first()
            .map(|a| format!("next placement: {}", a.words)),
        Err(_) => None,
    }
}

/// `--mode 6dof`: tilted placements, all six axes, seeded by the rough pose.
fn run_full(
    args: &SolveArgs,
    settings: &PipelineSettings,
    rough: &Isometry3<f64>,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        !args.no_refine,
        "--mode 6dof is a refinement; it cannot run with --no-refine"
    );
    let (captures, excluded) = selected(args)?;
    let mut relaxed = *settings;
    // Tilted faces: the positioning corner is not square, C not horizontal.
    relaxed.assign.corner_angle_tolerance_rad = 40f64.to_radians();
    relaxed.assign.horizontal_tolerance_rad = 45f64.to_radians();
    let mut loaded = Vec::new();
    for dir in captures {
        let capture = load_capture_dir(dir)?;
        let analysis = analyse_capture(
            &capture.capture,
            capture.assignment.as_ref(),
            rough,
            &relaxed,
        )
        .map_err(|e| in_capture(e.into(), dir))?;
        loaded.push((dir.clone(), analysis));
    }
    let analyses: Vec<&PlacementAnalysis> = loaded.iter().map(|(_, a)| a).collect();
    let refine_settings = refine_settings(args, settings);
    let mut refinement =
        refine(&analyses, &[], rough, rough, &refine_settings).context("joint 6-DoF refinement")?;
    refinement
        .notes
        .extend(advice_note(&analyses, &refinement, &refine_settings));
    let pairs: Vec<(&std::path::Path, &PlacementAnalysis)> =
        loaded.iter().map(|(d, a)| (d.as_path(), a)).collect();
    let result = result_file_full(
        &pairs,
        &refinement,
        rough,
        Some(&args.rough),
        settings,
        &excluded,
    );
    print_summary(&result, &Pose::from_isometry(rough));
    write_result(&args.out, &result).with_context(|| "writing the result".to_string())?;
    println!("wrote {}", args.out.display());
    Ok(())
}

fn pose_line(label: &str, xyz: &[f64; 3], rpy: &[f64; 3]) -> String {
    format!(
        "{label:<12} x {:>9.1} mm  y {:>8.1} mm  z {:>8.1} mm  roll {:>7.3}°  pitch {:>7.3}°  yaw {:>7.3}°",
        xyz[0] * 1e3,
        xyz[1] * 1e3,
        xyz[2] * 1e3,
        rpy[0].to_degrees(),
        rpy[1].to_degrees(),
        rpy[2].to_degrees()
    )
}

fn cop_line(label: &str, c: &Coplanarity) -> String {
    format!(
        "{label:<12} A {:>6.2} mm  B {:>6.2} mm  C {:>6.2} mm  all {:>6.2} mm",
        c.a * 1e3,
        c.b * 1e3,
        c.c * 1e3,
        c.all * 1e3
    )
}

fn print_summary(result: &ResultFile, rough: &Pose) {
    for (i, p) in result.placements.iter().enumerate() {
        let name = p
            .capture
            .clone()
            .unwrap_or_else(|| format!("placement {}", i + 1));
        let pose = &p.positioning_from_acquisition;
        println!("{name} (assignment: {})", p.assignment_source);
        println!("  {}", pose_line("pose", &pose.xyz, &pose.rpy));
        println!(
            "  f_cop before {:.2} mm, after {:.2} mm; root {} of {} chosen (agreement {})",
            p.f_cop_m.before.all * 1e3,
            p.f_cop_m.after.all * 1e3,
            p.chosen_root + 1,
            p.roots.len(),
            p.roots
                .iter()
                .map(|r| format!(
                    "{:.4}",
                    r.agreement.iter().copied().fold(f64::INFINITY, f64::min)
                ))
                .collect::<Vec<_>>()
                .join(" / ")
        );
        for w in &p.warnings {
            println!("  warning: {w}");
        }
    }
    println!();
    println!("{}", pose_line("rough", &rough.xyz_m, &rough.rpy_rad));
    println!("{}", pose_line("calibrated", &result.xyz, &result.rpy));
    let delta: Vec<f64> = (0..3).map(|i| result.xyz[i] - rough.xyz_m[i]).collect();
    let delta_rpy: Vec<f64> = (0..3).map(|i| result.rpy[i] - rough.rpy_rad[i]).collect();
    println!(
        "{}",
        pose_line(
            "change",
            &[delta[0], delta[1], delta[2]],
            &[delta_rpy[0], delta_rpy[1], delta_rpy[2]]
        )
    );
    if let Some(spread) = &result.spread {
        println!(
            "{}",
            pose_line("spread (1σ)", &spread.xyz_m, &spread.rpy_rad)
        );
    }
    if let Some(sigma) = &result.sigma {
        let f = |v: Option<f64>, k: f64, unit: &str| {
            v.map_or("held".to_string(), |v| format!("{:.2} {unit}", v * k))
        };
        println!(
            "1-sigma      x {}  y {}  z {}  roll {}  pitch {}  yaw {}",
            f(sigma.x, 1e3, "mm"),
            f(sigma.y, 1e3, "mm"),
            f(sigma.z, 1e3, "mm"),
            f(sigma.roll, 1e3, "mrad"),
            f(sigma.pitch, 1e3, "mrad"),
            f(sigma.yaw, 1e3, "mrad")
        );
    }
    println!("estimator: {}", result.estimator);
    let z_words = match result.z_source.as_str() {
        "rough" => "not observable from this target; kept from the rough pose",
        "measured" => "measured, given with --z",
        _ => "estimated from tilted placements",
    };
    println!("z: {} ({z_words})", result.z_source);
    if let Some(r) = &result.refinement {
        if let Some((a, b, rho)) = &r.strongest_correlation {
            println!(
                "strongest correlation: {a} with {b} ({rho:+.3}); weakest direction: {}",
                r.weakest_direction
            );
        }
        println!(
            "refinement: {} iterations, {}, residual scale {:.3}",
            r.iterations,
            if r.converged {
                "converged"
            } else {
                "NOT converged"
            },
            r.residual_scale
        );
        for (k, p) in r.placements.iter().enumerate() {
            println!(
                "  placement {}: {} beams, residual RMS P {:.2} mm / A {:.2} mm (normalised {:.2}), f_cop {:.2} mm{}",
                k + 1,
                p.observations,
                p.residual_rms_m[0] * 1e3,
                p.residual_rms_m[1] * 1e3,
                p.normalized_rms,
                p.f_cop_m[3] * 1e3,
                if p.outlier { "  OUTLIER" } else { "" }
            );
        }
        if let Some(angles) = &r.target_angles_rad {
            for (name, [a, s]) in ["A|B", "A|C", "B|C"].iter().zip(angles) {
                println!(
                    "  target faces {name}: {:.3}° ± {:.3}°",
                    a.to_degrees(),
                    s.to_degrees()
                );
            }
        }
        if !r.excluded.is_empty() {
            println!("excluded placements: {:?}", r.excluded);
        }
        for note in &r.notes {
            println!("note: {note}");
        }
    }
    println!("{}", cop_line("f_cop before", &result.f_cop_m.before));
    println!("{}", cop_line("f_cop after", &result.f_cop_m.after));
}
