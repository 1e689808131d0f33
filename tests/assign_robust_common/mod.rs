//! Shared corpus helpers of the automatic-assignment tests
//! (`tests/assign_robust*.rs`): layouts the simulator's own random
//! placements never draw, and the judge that compares an automatic
//! assignment with the simulator's per-beam truth labels.
#![allow(dead_code)]

use dual_lidar_calib::assign::{auto_assign, AssignParams, AutoAssignment, Role};
use dual_lidar_calib::geometry::LineFit;
use dual_lidar_calib::geometry::Pose;
use dual_lidar_calib::pipeline::SensorView;
use dual_lidar_calib::scan::ScanPoint;
use dual_lidar_calib::segment::{Segment, SegmentParams};
use dual_lidar_calib::sim::{
    label_target, role_counts, scan_line_distance_m, simulate, target_corners_in_target,
    SensorModel, SimCapture, SimConfig, TargetPlacement, ROOM_X_M, ROOM_Y_M,
};
use nalgebra::Isometry3;
use rand::{RngExt, SeedableRng};

/// Fewest valid beams every role must get for the target to count as "in
/// full view" (the automatic assignment must then succeed).
pub const IN_VIEW_BEAMS: usize = 20;

/// Share of a window's points that must carry its role's label.
pub const MIN_PURITY: f64 = 0.9;
/// Share of a role's labelled points its window must hold.
pub const MIN_COVERAGE: f64 = 0.5;

/// What became of one capture.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Every window holds its own face (purity and coverage met).
    Right,
    /// An assignment was returned and every window mostly holds its own
    /// face, but some window falls short of the purity or coverage bar.
    Imprecise(String),
    /// An assignment was returned and some window mostly holds another
    /// face or clutter (or nothing).
    Wrong(String),
    /// The automatic assignment refused, with this message.
    Refused(String),
}

/// Counts over a corpus.
#[derive(Debug, Default, Clone)]
pub struct Tally {
    /// Captures with the target in full view.
    pub in_view: usize,
    /// In full view and assigned right.
    pub right: usize,
    /// In full view and refused.
    pub refused: usize,
    /// In full view and assigned imprecisely.
    pub imprecise: usize,
    /// Wrong assignments returned (in view or not).
    pub wrong: usize,
    /// Captures not in full view (refused or right, never wrong).
    pub out_of_view: usize,
    /// One line per refusal or wrong assignment of an in-view capture.
    pub notes: Vec<String>,
}

impl Tally {
    pub fn add(&mut self, what: &str, in_view: bool, verdict: &Verdict) {
        if let Verdict::Wrong(w) = verdict {
            self.wrong += 1;
            self.notes.push(format!("WRONG {what}: {w}"));
        }
        if !in_view {
            self.out_of_view += 1;
            return;
        }
        self.in_view += 1;
        match verdict {
            Verdict::Right => self.right += 1,
            Verdict::Imprecise(w) => {
                self.imprecise += 1;
                self.notes.push(format!("imprecise {what}: {w}"));
            }
            Verdict::Refused(e) => {
                self.refused += 1;
                self.notes.push(format!("refused {what}: {e}"));
            }
            Verdict::Wrong(_) => {}
        }
    }

    pub fn merge(&mut self, other: &Tally) {
        self.in_view += other.in_view;
        self.right += other.right;
        self.refused += other.refused;
        self.imprecise += other.imprecise;
        self.wrong += other.wrong;
        self.out_of_view += other.out_of_view;
        self.notes.extend(other.notes.iter().cloned());
    }

    /// Right over in view.
    pub fn rate(&self) -> f64 {
        self.right as f64 / self.in_view.max(1) as f64
    }

    pub fn line(&self, name: &str) -> String {
        format!(
            "{name}: {}/{} in view assigned right ({:.1} %), {} imprecise, {} refused, {} wrong, {} not in view",
            self.right,
            self.in_view,
            100.0 * self.rate(),
            self.imprecise,
            self.refused,
            self.wrong,
            self.out_of_view
        )
    }
}

/// Whether every role has at least `IN_VIEW_BEAMS` labelled valid beams.
pub fn in_full_view(cap: &SimCapture, p: &SensorView, a: &SensorView) -> bool {
    Role::ALL.into_iter().all(|role| {
        let (points, labels) = match role {
            Role::HA | Role::HB => (&p.points, &cap.positioning_faces),
            _ => (&a.points, &cap.acquisition_faces),
        };
        labelled(points, labels, role) >= IN_VIEW_BEAMS
    })
}

fn labelled(points: &[ScanPoint], labels: &[Option<Role>], role: Role) -> usize {
    points
        .iter()
        .filter(|q| labels.get(q.beam).copied().flatten() == Some(role))
        .count()
}

/// Compares an automatic assignment with the truth labels.
pub fn judge_auto(
    cap: &SimCapture,
    p: &SensorView,
    a: &SensorView,
    auto: &AutoAssignment,
) -> Verdict {
    let mut problems = Vec::new();
    let mut wrong = false;
    for role in Role::ALL {
        let (points, labels) = match role {
            Role::HA | Role::HB => (&p.points, &cap.positioning_faces),
            _ => (&a.points, &cap.acquisition_faces),
        };
        let selected = auto.assignment.window(role).select(points);
        let right = selected
            .iter()
            .filter(|q| labels.get(q.beam).copied().flatten() == Some(role))
            .count();
        let purity = right as f64 / selected.len().max(1) as f64;
        let coverage = right as f64 / labelled(points, labels, role).max(1) as f64;
        if 2 * right <= selected.len() || selected.is_empty() {
            wrong = true;
        }
        if purity < MIN_PURITY || coverage < MIN_COVERAGE {
            let held: Vec<String> = Role::ALL
                .into_iter()
                .filter_map(|other| {
                    let n = selected
                        .iter()
                        .filter(|q| labels.get(q.beam).copied().flatten() == Some(other))
                        .count();
                    (n > 0).then(|| format!("{n} {other}"))
                })
                .collect();
            problems.push(format!(
                "{role}: {} points ({}), purity {purity:.2}, coverage {coverage:.2}",
                selected.len(),
                held.join(", ")
            ));
        }
    }
    if problems.is_empty() {
        Verdict::Right
    } else if wrong {
        Verdict::Wrong(problems.join("; "))
    } else {
        Verdict::Imprecise(problems.join("; "))
    }
}

/// Segments both scans, auto-assigns and judges; also says whether the
/// target was in full view.
pub fn judge_capture(
    cap: &SimCapture,
    rough: &Isometry3<f64>,
    segment: &SegmentParams,
    params: &AssignParams,
) -> (bool, Verdict) {
    let p = SensorView::new(&cap.capture.positioning, segment);
    let a = SensorView::new(&cap.capture.acquisition, segment);
    let in_view = in_full_view(cap, &p, &a);
    let verdict = match auto_assign(
        &p.points,
        &p.segments,
        &a.points,
        &a.segments,
        rough,
        params,
    ) {
        Ok(auto) => judge_auto(cap, &p, &a, &auto),
        Err(e) => Verdict::Refused(e.to_string()),
    };
    (in_view, verdict)
}

/// Smallest distance (m, in x or y) from any target corner to a room wall.
pub fn wall_clearance_m(placement: &TargetPlacement) -> f64 {
    let w = placement.world_from_target();
    target_corners_in_target()
        .iter()
        .map(|c| {
            let q = w * c;
            (q.x - ROOM_X_M.0)
                .min(ROOM_X_M.1 - q.x)
                .min(q.y - ROOM_Y_M.0)
                .min(ROOM_Y_M.1 - q.y)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A level placement with its vertex `beyond_m` past the acquisition scan
/// line at `bearing_rad`, turned by `yaw_offset_rad`; `None` when the scan
/// line does not reach that bearing, the target leaves the room or a role
/// gets fewer than `MIN_LABELLED_BEAMS` noise-free beams.
pub fn level_placement(
    truth: &Isometry3<f64>,
    bearing_rad: f64,
    yaw_offset_rad: f64,
    beyond_m: f64,
) -> Option<TargetPlacement> {
    let rho = scan_line_distance_m(truth, bearing_rad)?;
    let p = TargetPlacement::level(rho + beyond_m, bearing_rad, yaw_offset_rad);
    p.validate().ok()?;
    // Noise-free labels: every role must get a few beams (placements that
    // turn a face edge-on to a lidar are pointless to assign).
    let (ps, acq) = label_target(
        &p.world_from_target(),
        &SensorModel::lms111(),
        &SensorModel::urg04lx_ug01(),
        truth,
        true,
    );
    let fewest = role_counts(&ps.faces, &acq.faces)
        .iter()
        .map(|(_, n)| *n)
        .min()
        .unwrap_or(0);
    (fewest >= MIN_LABELLED_BEAMS).then_some(p)
}

/// Fewest noise-free labelled beams per role of a corpus placement.
pub const MIN_LABELLED_BEAMS: usize = 12;

/// A random level placement: bearing within ±`bearing_max`, yaw offset
/// within ±`yaw_max` (rad), vertex `beyond` (m) past the scan line.
pub fn random_level_placement<R: rand::Rng + ?Sized>(
    rng: &mut R,
    truth: &Isometry3<f64>,
    bearing_max: f64,
    yaw_max: f64,
    beyond: (f64, f64),
) -> Option<TargetPlacement> {
    let bearing = rng.random_range(-bearing_max..=bearing_max);
    let yaw = rng.random_range(-yaw_max..=yaw_max);
    let b = rng.random_range(beyond.0..=beyond.1);
    level_placement(truth, bearing, yaw, b)
}

/// A rig whose acquisition scan line meets the floor far ahead (pitch
/// 17–22°, mast high), so targets can stand near the room's side walls.
pub fn shallow_truth<R: rand::Rng + ?Sized>(rng: &mut R) -> Isometry3<f64> {
    let deg = std::f64::consts::PI / 180.0;
    Pose::new(
        [
            rng.random_range(-0.5..=-0.15),
            rng.random_range(-0.1..=0.1),
            rng.random_range(0.95..=1.1),
        ],
        [
            rng.random_range(-3.0 * deg..=3.0 * deg),
            rng.random_range(17.0 * deg..=22.0 * deg),
            rng.random_range(-3.0 * deg..=3.0 * deg),
        ],
    )
    .to_isometry()
}

/// Simulates one rig with the given placements and tallies every capture.
pub fn run_rig(
    what: &str,
    config: SimConfig,
    segment: &SegmentParams,
    params: &AssignParams,
) -> Tally {
    let mut tally = Tally::default();
    let sim = match simulate(&config) {
        Ok(s) => s,
        Err(e) => panic!("{what}: simulate failed: {e}"),
    };
    for cap in &sim.captures {
        let (in_view, verdict) = judge_capture(cap, &sim.rough, segment, params);
        tally.add(
            &format!("{what} {} {:?}", cap.name, cap.placement),
            in_view,
            &verdict,
        );
    }
    tally
}

/// `segments` with every segment of at least 24 points cut in two at a
/// random point of its middle 60 % (both halves refitted, ids renumbered):
/// a breakpoint inside every face.
pub fn split_every_segment<R: rand::Rng + ?Sized>(
    rng: &mut R,
    points: &[ScanPoint],
    segments: &[Segment],
) -> Vec<Segment> {
    let mut out = Vec::new();
    for s in segments {
        let n = s.n_points();
        if n < 24 {
            out.push(*s);
            continue;
        }
        let at = s.first + rng.random_range(n / 5..=n - n / 5 - 1);
        for (first, last) in [(s.first, at), (at + 1, s.last)] {
            let xy: Vec<_> = points[first..=last].iter().map(|p| p.xy).collect();
            let Some(fit) = LineFit::fit(&xy) else {
                continue;
            };
            let along = |k: usize| fit.line.along_m(&points[k].xy);
            let (b0, b1) = (points[first].bearing_rad, points[last].bearing_rad);
            out.push(Segment {
                id: 0,
                first,
                last,
                fit,
                bearing_min_rad: b0.min(b1),
                bearing_max_rad: b0.max(b1),
                length_m: (along(last) - along(first)).abs(),
            });
        }
    }
    for (k, s) in out.iter_mut().enumerate() {
        s.id = k;
    }
    out
}

/// Like `run_rig`, but with every segment of both scans split in two
/// (`split_every_segment`) before the automatic assignment.
pub fn run_rig_split(what: &str, config: SimConfig, params: &AssignParams) -> Tally {
    let mut tally = Tally::default();
    let sim = match simulate(&config) {
        Ok(s) => s,
        Err(e) => panic!("{what}: simulate failed: {e}"),
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(config.seed);
    let segment = SegmentParams::default();
    for cap in &sim.captures {
        let mut p = SensorView::new(&cap.capture.positioning, &segment);
        let mut a = SensorView::new(&cap.capture.acquisition, &segment);
        let in_view = in_full_view(cap, &p, &a);
        p.segments = split_every_segment(&mut rng, &p.points, &p.segments);
        a.segments = split_every_segment(&mut rng, &a.points, &a.segments);
        let verdict = match auto_assign(
            &p.points,
            &p.segments,
            &a.points,
            &a.segments,
            &sim.rough,
            params,
        ) {
            Ok(auto) => judge_auto(cap, &p, &a, &auto),
            Err(e) => Verdict::Refused(e.to_string()),
        };
        tally.add(
            &format!("{what} {} {:?}", cap.name, cap.placement),
            in_view,
            &verdict,
        );
    }
    tally
}
