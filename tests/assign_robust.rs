//! Automatic assignment on layouts the simulator's own random placements
//! never draw (issue 7, section 9): the target near the room's side walls
//! (a face parallel to a wall a few decimetres behind it), turned up to ±40°
//! from facing the rig at bearings up to ±35°, near and far from the
//! acquisition scan line (short cuts of C or of A and B), the paper rig and
//! random rigs, few and many frames, both segmenters. Every capture whose
//! target is in full view (every role at least `IN_VIEW_BEAMS` labelled
//! beams) must be assigned right on at least 99 % of them, and no capture
//! may ever be assigned wrong: a wrong assignment must be refused.

mod assign_robust_common;

use assign_robust_common::{
    judge_capture, level_placement, random_level_placement, run_rig, run_rig_split, shallow_truth,
    wall_clearance_m, Tally, Verdict,
};
use dual_lidar_calib::assign::AssignParams;
use dual_lidar_calib::geometry::pose_error;
use dual_lidar_calib::geometry::Pose;
use dual_lidar_calib::pipeline::{combine, solve_capture, PipelineSettings, PlacementOutcome};
use dual_lidar_calib::segment::{SegmentMethod, SegmentParams};
use dual_lidar_calib::sim::{
    paper_placements, paper_rough_error, paper_truth_pose, perturbed, random_rough_error,
    random_truth, simulate, SimConfig, TargetPlacement,
};
use dual_lidar_calib::solve::ZPolicy;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn config(seed: u64, frames: usize, placements: Vec<TargetPlacement>) -> SimConfig {
    SimConfig {
        seed,
        frames,
        paper: false,
        target_placements: Some(placements),
        ..SimConfig::paper()
    }
}

/// The paper rig on a grid of bearings, turns and distances past the scan line.
fn paper_grid(segment: &SegmentParams, params: &AssignParams) -> Tally {
    let truth = paper_truth_pose().to_isometry();
    let rough = perturbed(&truth, &paper_rough_error());
    let mut placements = Vec::new();
    for bearing in [-35.0, -20.0, 0.0, 20.0, 35.0] {
        for yaw in [-40.0, -25.0, 0.0, 25.0, 40.0] {
            for beyond in [0.05, 0.3, 0.8] {
                placements.extend(level_placement(&truth, bearing * DEG, yaw * DEG, beyond));
            }
        }
    }
    let mut c = config(11, 20, placements);
    c.truth = Some(truth);
    c.rough = Some(rough);
    run_rig("paper grid", c, segment, params)
}

/// Random rigs and rough errors, random wide placements.
fn random_wide(
    rigs: u64,
    per_rig: usize,
    first_seed: u64,
    frame_counts: &[usize],
    segment: &SegmentParams,
    params: &AssignParams,
) -> Tally {
    let mut tally = Tally::default();
    for seed in first_seed..first_seed + rigs {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let truth = random_truth(&mut rng);
        let rough = perturbed(&truth, &random_rough_error(&mut rng));
        let mut placements = Vec::new();
        for _ in 0..400 {
            if placements.len() == per_rig {
                break;
            }
            placements.extend(random_level_placement(
                &mut rng,
                &truth,
                35.0 * DEG,
                40.0 * DEG,
                (0.05, 0.8),
            ));
        }
        let frames = frame_counts[seed as usize % frame_counts.len()];
        let mut c = config(seed, frames, placements);
        c.truth = Some(truth);
        c.rough = Some(rough);
        tally.merge(&run_rig(
            &format!("random rig {seed} ({frames} frames)"),
            c,
            segment,
            params,
        ));
    }
    tally
}

/// Rigs whose scan line reaches far, targets within 0.4 m of a side wall;
/// half of them with face B parallel to the wall.
fn near_wall(rigs: u64, first_seed: u64, params: &AssignParams) -> Tally {
    let mut tally = Tally::default();
    for seed in first_seed..first_seed + rigs {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let truth = shallow_truth(&mut rng);
        let rough = perturbed(&truth, &random_rough_error(&mut rng));
        let mut placements = Vec::new();
        for k in 0..2000 {
            if placements.len() == 4 {
                break;
            }
            let bearing = rng.random_range(-40.0 * DEG..=-15.0 * DEG);
            let yaw = if k % 2 == 0 {
                // Face B parallel to the wall y = ROOM_Y_M.0.
                -45.0 * DEG - bearing + rng.random_range(-4.0 * DEG..=4.0 * DEG)
            } else {
                rng.random_range(-40.0 * DEG..=40.0 * DEG)
            };
            let beyond = rng.random_range(0.05..=0.8);
            if let Some(p) = level_placement(&truth, bearing, yaw, beyond) {
                if wall_clearance_m(&p) < 0.4 {
                    placements.push(p);
                }
            }
        }
        if placements.is_empty() {
            continue;
        }
        let frames = [5, 100][(seed % 2) as usize];
        let mut c = config(seed, frames, placements);
        c.truth = Some(truth);
        c.rough = Some(rough);
        tally.merge(&run_rig(
            &format!("near-wall rig {seed}"),
            c,
            &SegmentParams::default(),
            params,
        ));
    }
    tally
}

/// Random rigs and wide placements with a breakpoint inside every face
/// (every segment of both scans cut in two).
fn split_faces(rigs: u64, first_seed: u64, params: &AssignParams) -> Tally {
    let mut tally = Tally::default();
    for seed in first_seed..first_seed + rigs {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let truth = random_truth(&mut rng);
        let rough = perturbed(&truth, &random_rough_error(&mut rng));
        let mut placements = Vec::new();
        for _ in 0..400 {
            if placements.len() == 3 {
                break;
            }
            placements.extend(random_level_placement(
                &mut rng,
                &truth,
                35.0 * DEG,
                40.0 * DEG,
                (0.05, 0.8),
            ));
        }
        let frames = [1, 5, 100][(seed % 3) as usize];
        let mut c = config(seed, frames, placements);
        c.truth = Some(truth);
        c.rough = Some(rough);
        tally.merge(&run_rig_split(&format!("split rig {seed}"), c, params));
    }
    tally
}

/// The simulator's own random rigs and placements, 3 × 100 frames (the
/// setting of the failure).
fn simulator_own(rigs: u64, first_seed: u64, params: &AssignParams) -> Tally {
    let mut tally = Tally::default();
    for seed in first_seed..first_seed + rigs {
        let c = SimConfig {
            seed,
            frames: 100,
            placements: 3,
            paper: false,
            ..SimConfig::paper()
        };
        tally.merge(&run_rig(
            &format!("own rig {seed}"),
            c,
            &SegmentParams::default(),
            params,
        ));
    }
    tally
}

fn assert_tally(name: &str, t: &Tally, min_rate: f64) {
    println!("{}", t.line(name));
    for n in &t.notes {
        println!("  {n}");
    }
    assert_eq!(t.wrong, 0, "{name}: wrong assignments returned");
    assert!(
        t.rate() >= min_rate,
        "{name}: {:.1} % < {:.1} %",
        100.0 * t.rate(),
        100.0 * min_rate
    );
}

#[test]
fn level_corpus_is_assigned_right_and_never_wrong() {
    let params = AssignParams::default();
    let robust = SegmentParams::default();
    let mut all = Tally::default();
    for (name, t) in [
        ("paper rig grid", paper_grid(&robust, &params)),
        (
            "random rigs, wide",
            random_wide(60, 4, 1000, &[1, 5, 100], &robust, &params),
        ),
        ("near a side wall", near_wall(25, 3000, &params)),
        ("every face split in two", split_faces(30, 5000, &params)),
        ("simulator's own, 3 x 100", simulator_own(40, 4000, &params)),
    ] {
        println!("{}", t.line(name));
        all.merge(&t);
    }
    assert_tally("level corpus", &all, 0.99);
}

/// The paper's breakpoint segmenter leaves faces split, bent into their
/// neighbours or merged across corners; what it leaves of the faces must
/// still never be assigned wrong.
#[test]
fn paper_segmenter_scans_are_never_assigned_wrong() {
    let paper_seg = SegmentParams {
        method: SegmentMethod::Paper,
        ..SegmentParams::default()
    };
    let t = random_wide(
        30,
        3,
        2000,
        &[5, 20, 100],
        &paper_seg,
        &AssignParams::default(),
    );
    assert_tally("paper segmenter", &t, 0.8);
}

/// The acquisition lidar mounted upside down (issue 7, section 6): roll
/// 180° and pitch +30° in REP-103 terms (`R = Rz Ry Rx`, so the flip comes
/// first and the scanner still looks 30° down, its beams now sweeping
/// clockwise seen from above; "roll 180°, pitch −30°" taken literally
/// would point it 30° up at the ceiling). Simulated, auto-assigned in
/// scan order reversed, solved per placement and combined through the
/// pipeline: back to the truth within the level solve's noise.
#[test]
fn upside_down_acquisition_lidar_is_assigned_and_solved_end_to_end() {
    let truth =
        Pose::new([-0.33, 0.0, 0.95], [std::f64::consts::PI, 30.0 * DEG, 0.0]).to_isometry();
    let rough = perturbed(&truth, &paper_rough_error());
    let sim = simulate(&SimConfig {
        frames: 20,
        truth: Some(truth),
        rough: Some(rough),
        // The simulator's random placements expect A's faces in the
        // upright beam order; the paper's fixed placements do not.
        target_placements: Some(paper_placements()),
        ..SimConfig::paper()
    })
    .unwrap();
    let mut settings = PipelineSettings::default();
    settings.solve.z = ZPolicy::Measured(truth.translation.vector.z);
    let mut outcomes = Vec::new();
    for cap in &sim.captures {
        let (in_view, verdict) =
            judge_capture(cap, &sim.rough, &settings.segment, &settings.assign);
        assert!(in_view, "{}", cap.name);
        assert_eq!(verdict, Verdict::Right, "{}", cap.name);
        let (analysis, solution) = solve_capture(&cap.capture, None, &sim.rough, &settings)
            .unwrap_or_else(|e| panic!("{}: {e}", cap.name));
        let err = pose_error(&solution.positioning_from_acquisition, &truth);
        println!("{}: error {err:?}", cap.name);
        outcomes.push(PlacementOutcome {
            source: None,
            analysis,
            solution,
        });
    }
    let calibration = combine(outcomes).unwrap();
    let err = pose_error(&calibration.combined.positioning_from_acquisition, &truth);
    println!("combined: error {err:?}");
    for (i, e) in err.iter().enumerate() {
        assert!(e.abs() < 0.015, "axis {i} off by {e} (all {err:?})");
    }
}

/// The same corpus four to five times larger, in level and in tilted mode
/// (`cargo test --test assign_robust -- --ignored --nocapture`, about 40 s
/// in the debug profile): the figures quoted in the report. Level mode must
/// hold the bar and never assign wrong. Tilted mode (`AssignParams::tilted()`,
/// meant for tilted placements) is looser by design: on these level
/// captures it was measured at 99.7 % with 2 wrong of 1225 (single-frame
/// scans where `L_B` was left inside `L_C`'s segment and a floor line
/// parallel to `H_B` fitted a tilted face B); it is printed, and held to
/// at most 0.2 % wrong.
#[test]
#[ignore]
fn large_corpus_in_both_modes() {
    let robust = SegmentParams::default();
    for (mode, params) in [
        ("level mode", AssignParams::default()),
        ("tilted mode", AssignParams::tilted()),
    ] {
        let mut all = Tally::default();
        for (name, t) in [
            ("paper rig grid", paper_grid(&robust, &params)),
            (
                "random rigs, wide",
                random_wide(250, 4, 10_000, &[1, 5, 100], &robust, &params),
            ),
            ("near a side wall", near_wall(100, 13_000, &params)),
            ("every face split in two", split_faces(120, 15_000, &params)),
            (
                "simulator's own, 3 x 100",
                simulator_own(100, 14_000, &params),
            ),
        ] {
            println!("{mode}, {}", t.line(name));
            all.merge(&t);
        }
        if params.assume_level {
            assert_tally(&format!("large corpus, {mode}"), &all, 0.99);
        } else {
            println!("{}", all.line(&format!("large corpus, {mode}")));
            for n in &all.notes {
                println!("  {n}");
            }
            assert!(all.rate() >= 0.99, "{mode}: {:.1} %", 100.0 * all.rate());
            assert!(
                500 * all.wrong <= all.in_view + all.out_of_view,
                "{mode}: {} wrong",
                all.wrong
            );
        }
    }
}
