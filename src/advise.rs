//! Which further placement of the target would shrink the largest
//! uncertainty most: candidate placements derived from the current ones
//! (turned, moved sideways, nearer or farther, and in 6-DoF mode tilted
//! another way), each scored by the Cramér–Rao bound of the extrinsic with
//! it added.
//!
//! Works for simulated and for real captures alike: the scene is the rig
//! estimate (`positioning_from_acquisition`) and each placement's target
//! pose (`positioning_from_target`: the simulator's `world_from_target`, or
//! a refinement's `Refinement::placements[j].positioning_from_target`).
//! Which beams hit which face is ray-cast with the simulator's target (1.2 m
//! boards, `sim::target_rects_in_target`) and sensor models; the current
//! placements are ray-cast the same way, so they are compared like for like.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::refine::{pose_vector, RefineMode, AXES};
use crate::sim::{
    bound_from_beams, effective_sigma_m, fewest_ordered_beams, label_target,
    target_corners_in_target, target_inside_room_walls, BeamSet, CramerRao, SensorModel,
    Simulation, MIN_BEAMS_PER_ROLE, POSITIONING_HEIGHT_M, PROP_CLEARANCE_M,
};
use crate::{Error, Result};

/// What the advice assumes about the rig and the capture to come.
#[derive(Debug, Clone, PartialEq)]
pub struct AdviceSetup {
    /// The positioning lidar (beam layout and limits).
    pub positioning: SensorModel,
    /// The acquisition lidar.
    pub acquisition: SensorModel,
    /// Per-frame range noise `[positioning, acquisition]` (m).
    pub sigma_m: [f64; 2],
    /// Static frames per capture.
    pub frames: usize,
    /// Whether the target's face angles are estimated.
    pub shape: bool,
    /// Cast against the simulator's room and platform too (simulations only;
    /// a real room is unknown, so leave it off for real captures).
    pub clutter: bool,
    /// The floor's z in the positioning frame (m): tilted candidates are
    /// propped clear of it, and none may go through it. `None`: no floor.
    pub floor_z_m: Option<f64>,
    /// Fewest beams a candidate must give every role (one unbroken run each).
    pub min_beams_per_role: usize,
    /// Turn of the turned candidates about the vertical (rad).
    pub turn_rad: f64,
    /// Sideways move of the moved candidates (m).
    pub sideways_m: f64,
    /// Move of the nearer / farther candidates along the line of sight (m).
    pub distance_step_m: f64,
    /// Tilt magnitude used for a level placement's tilted candidates (rad).
    pub tilt_rad: f64,
}

impl AdviceSetup {
    /// The paper's lidars (LMS111, URG-04LX-UG01) with their noise, 20
    /// frames, shape held, no room, the floor 0.35 m below `P`.
    pub fn paper() -> Self {
        let positioning = SensorModel::lms111();
        let acquisition = SensorModel::urg04lx_ug01();
        AdviceSetup {
            sigma_m: [
                effective_sigma_m(&positioning),
                effective_sigma_m(&acquisition),
            ],
            positioning,
            acquisition,
            frames: 20,
            shape: false,
            clutter: false,
            floor_z_m: Some(-POSITIONING_HEIGHT_M),
            min_beams_per_role: MIN_BEAMS_PER_ROLE,
            turn_rad: 30f64.to_radians(),
            sideways_m: 0.5,
            distance_step_m: 0.4,
            tilt_rad: 12f64.to_radians(),
        }
    }

    /// A simulation's lidars, noise and scene, `frames` frames per capture.
    pub fn for_simulation(sim: &Simulation, frames: usize, shape: bool) -> Self {
        AdviceSetup {
            sigma_m: [
                effective_sigma_m(&sim.positioning),
                effective_sigma_m(&sim.acquisition),
            ],
            positioning: sim.positioning.clone(),
            acquisition: sim.acquisition.clone(),
            frames,
            shape,
            clutter: sim.clutter,
            ..AdviceSetup::paper()
        }
    }
}

/// How a candidate differs from the placement it is derived from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// Turned about the vertical through the vertex (rad, counter-clockwise from above).
    Turn(f64),
    /// Moved sideways (m, positive to the left as seen from the rig).
    Sideways(f64),
    /// Moved along the line of sight (m, positive farther).
    Distance(f64),
    /// Tilted to this roll and pitch of the target (rad, about its own x and
    /// y axes, REP-103), lifted `lift_m` to clear the floor.
    Tilt {
        roll_rad: f64,
        pitch_rad: f64,
        lift_m: f64,
    },
}

/// One candidate next placement, scored.
#[derive(Debug, Clone, PartialEq)]
pub struct Advice {
    /// Index of the current placement the candidate is derived from.
    pub from_placement: usize,
    pub change: Change,
    /// Where the target would stand.
    pub positioning_from_target: Isometry3<f64>,
    /// The bound per axis with the current placements (`None` for held
    /// axes; all `None` when the current placements do not determine the pose).
    pub bound_before: [Option<f64>; 6],
    /// The bound per axis with the candidate added.
    pub bound_after: [Option<f64>; 6],
    /// The largest per-axis bound before (axis, value; mm and mrad compared
    /// 1:1), `None` when not determined yet.
    pub largest_before: Option<(usize, f64)>,
    /// The largest per-axis bound after.
    pub largest_after: (usize, f64),
    /// Fewest beams of any role the candidate gives.
    pub fewest_beams: usize,
    /// The advice in words, e.g. "turn placement 1's target by +30° about
    /// the vertical: largest bound (pitch) 1.9 to 1.2 mrad".
    pub words: String,
}

/// A bound value in the axis's display unit (mm or mrad) with the unit.
fn in_units(axis: usize, value: f64) -> (f64, &'static str) {
    (value * 1e3, if axis < 3 { "mm" } else { "mrad" })
}

fn change_words(change: &Change, from: usize) -> String {
    let which = format!("placement {}'s target", from + 1);
    match *change {
        Change::Turn(a) => format!("turn {which} by {:+.0}° about the vertical", a.to_degrees()),
        Change::Sideways(d) => format!(
            "move {which} {:.2} m to the {} (as seen from the rig)",
            d.abs(),
            if d > 0.0 { "left" } else { "right" }
        ),
        Change::Distance(d) => format!(
            "move {which} {:.2} m {}",
            d.abs(),
            if d > 0.0 { "farther" } else { "nearer" }
        ),
        Change::Tilt {
            roll_rad,
            pitch_rad,
            lift_m,
        } => {
            let lift = if lift_m > 0.0 {
                format!(", propped {:.2} m up", lift_m)
            } else {
                String::new()
            };
            format!(
                "tilt {which} to {:+.0}° about face A's bottom edge and {:+.0}° about face B's{lift}",
                roll_rad.to_degrees(),
                pitch_rad.to_degrees()
            )
        }
    }
}

fn bound_words(before: Option<(usize, f64)>, after: (usize, f64)) -> String {
    let (a_value, a_unit) = in_units(after.0, after.1);
    match before {
        None => format!(
            "determines every axis; largest bound {} {a_value:.2} {a_unit}",
            AXES[after.0]
        ),
        Some((axis, value)) if axis == after.0 => {
            let (b_value, unit) = in_units(axis, value);
            format!(
                "largest bound ({}) {b_value:.2} to {a_value:.2} {unit}",
                AXES[axis]
            )
        }
        Some((axis, value)) => {
            let (b_value, b_unit) = in_units(axis, value);
            format!(
                "largest bound {} {b_value:.2} {b_unit} to {} {a_value:.2} {a_unit}",
                AXES[axis], AXES[after.0]
            )
        }
    }
}

/// `pose` turned by `angle` about the vertical through its origin.
fn turned(pose: &Isometry3<f64>, angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        pose.translation,
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle) * pose.rotation,
    )
}

fn moved(pose: &Isometry3<f64>, by: Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(pose.translation.vector + by),
        pose.rotation,
    )
}

/// The lowest point of the target at `pose` (m).
fn lowest_z(pose: &Isometry3<f64>) -> f64 {
    target_corners_in_target()
        .iter()
        .map(|c| (pose * c).z)
        .fold(f64::INFINITY, f64::min)
}

/// The candidate changes of one placement.
fn candidates(
    setup: &AdviceSetup,
    pose: &Isometry3<f64>,
    mode: RefineMode,
) -> Vec<(Change, Isometry3<f64>)> {
    let v = pose.translation.vector;
    let horizontal = Vector3::new(v.x, v.y, 0.0);
    let sight = if horizontal.norm() > 1e-6 {
        horizontal.normalize()
    } else {
        Vector3::x()
    };
    let left = Vector3::z().cross(&sight);
    let mut out = Vec::new();
    for sign in [1.0, -1.0] {
        let a = sign * setup.turn_rad;
        out.push((Change::Turn(a), turned(pose, a)));
    }
    for sign in [1.0, -1.0] {
        let d = sign * setup.sideways_m;
        out.push((Change::Sideways(d), moved(pose, left * d)));
    }
    for sign in [-1.0, 1.0] {
        let d = sign * setup.distance_step_m;
        out.push((Change::Distance(d), moved(pose, sight * d)));
    }
    if mode == RefineMode::Full6Dof {
        let p = pose_vector(pose);
        let (roll, pitch, yaw) = (p[3], p[4], p[5]);
        let magnitude = |a: f64| {
            if a.abs() < 0.5 * setup.tilt_rad {
                setup.tilt_rad
            } else {
                a.abs()
            }
        };
        let (mr, mp) = (magnitude(roll), magnitude(pitch));
        // The level pose at the same vertex and yaw, on its floor height.
        for (sr, sp) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let (r, q) = (sr * mr, sp * mp);
            if (r - roll).abs() < 1e-6 && (q - pitch).abs() < 1e-6 {
                continue;
            }
            let rotation = UnitQuaternion::from_euler_angles(r, q, yaw);
            let mut tilted = Isometry3::from_parts(pose.translation, rotation);
            let mut lift = 0.0;
            if let Some(floor) = setup.floor_z_m {
                let low = lowest_z(&tilted);
                if low < floor + PROP_CLEARANCE_M {
                    lift = floor + PROP_CLEARANCE_M - low;
                    tilted = moved(&tilted, Vector3::new(0.0, 0.0, lift));
                }
            }
            out.push((
                Change::Tilt {
                    roll_rad: r,
                    pitch_rad: q,
                    lift_m: lift,
                },
                tilted,
            ));
        }
    }
    out
}

/// The beams of a placement at `pose`, if it is usable (every role one
/// unbroken run of at least `min_beams_per_role` beams, inside the room and
/// above the floor when those are known).
fn usable_beams(
    setup: &AdviceSetup,
    positioning_from_acquisition: &Isometry3<f64>,
    pose: &Isometry3<f64>,
) -> Option<(BeamSet, usize)> {
    if let Some(floor) = setup.floor_z_m {
        if lowest_z(pose) < floor - 1e-9 {
            return None;
        }
    }
    if setup.clutter && !target_inside_room_walls(pose) {
        return None;
    }
    let (set, p, a) = cast_set(setup, pose, positioning_from_acquisition);
    let fewest = fewest_ordered_beams(&p, &a)?;
    (fewest >= setup.min_beams_per_role).then_some((set, fewest))
}

/// The target at `pose` ray-cast by both lidars: its labelled beams and
/// the per-beam face labels of each lidar.
fn cast_set(
    setup: &AdviceSetup,
    pose: &Isometry3<f64>,
    positioning_from_acquisition: &Isometry3<f64>,
) -> (
    BeamSet,
    Vec<Option<crate::assign::Role>>,
    Vec<Option<crate::assign::Role>>,
) {
    let (p, a) = label_target(
        pose,
        &setup.positioning,
        &setup.acquisition,
        positioning_from_acquisition,
        setup.clutter,
    );
    let set = BeamSet::from_labels(
        *pose,
        &setup.positioning,
        &p.faces,
        &setup.acquisition,
        &a.faces,
    );
    (set, p.faces, a.faces)
}

/// The bound of the current placements (ray-cast as `next_placement` does);
/// an error when a current placement gives no usable beams, or the
/// placements do not determine the pose.
pub fn current_bound(
    setup: &AdviceSetup,
    positioning_from_acquisition: &Isometry3<f64>,
    placements: &[Isometry3<f64>],
    mode: RefineMode,
) -> Result<CramerRao> {
    let sets = current_sets(setup, positioning_from_acquisition, placements)?;
    bound_from_beams(
        positioning_from_acquisition,
        &sets,
        setup.sigma_m,
        setup.frames,
        mode,
        setup.shape,
    )
}

fn current_sets(
    setup: &AdviceSetup,
    positioning_from_acquisition: &Isometry3<f64>,
    placements: &[Isometry3<f64>],
) -> Result<Vec<BeamSet>> {
    placements
        .iter()
        .enumerate()
        .map(|(j, pose)| {
            let (set, _, _) = cast_set(setup, pose, positioning_from_acquisition);
            if set.positioning.is_empty() || set.acquisition.is_empty() {
                Err(Error::InvalidInput(format!(
                    "placement {}: neither lidar's beams reach the target at its estimated pose",
                    j + 1
                )))
            } else {
                Ok(set)
            }
        })
        .collect()
}

/// Candidate next placements ranked by the largest per-axis bound with the
/// candidate added (smallest first; metres and radians compared 1:1, i.e.
/// 1 mm ↔ 1 mrad). `positioning_from_acquisition` is the rig estimate,
/// `placements` the current target poses in the positioning frame, `mode`
/// the refinement mode the next solve will use. Candidates: each current
/// placement turned by ±`turn_rad` about the vertical, moved ±`sideways_m`
/// sideways, `distance_step_m` nearer and farther, and in 6-DoF mode tilted
/// the other ways; only those that give every role enough beams are scored.
/// Candidates that do not shrink the largest bound are left out, so an
/// empty list means no candidate helps.
pub fn next_placement(
    setup: &AdviceSetup,
    positioning_from_acquisition: &Isometry3<f64>,
    placements: &[Isometry3<f64>],
    mode: RefineMode,
) -> Result<Vec<Advice>> {
    if placements.is_empty() {
        return Err(Error::InvalidInput(
            "advice needs at least one current placement".into(),
        ));
    }
    let sets = current_sets(setup, positioning_from_acquisition, placements)?;
    let before = bound_from_beams(
        positioning_from_acquisition,
        &sets,
        setup.sigma_m,
        setup.frames,
        mode,
        setup.shape,
    )
    .ok();
    let largest_before = before.as_ref().and_then(CramerRao::largest);
    let bound_before = before.as_ref().map_or([None; 6], |b| b.sigma);
    let mut out = Vec::new();
    let mut all = sets.clone();
    for (j, pose) in placements.iter().enumerate() {
        for (change, candidate) in candidates(setup, pose, mode) {
            let Some((set, fewest)) = usable_beams(setup, positioning_from_acquisition, &candidate)
            else {
                continue;
            };
            all.push(set);
            let after = bound_from_beams(
                positioning_from_acquisition,
                &all,
                setup.sigma_m,
                setup.frames,
                mode,
                setup.shape,
            );
            all.pop();
            let Ok(after) = after else { continue };
            let Some(largest_after) = after.largest() else {
                continue;
            };
            if largest_before.is_some_and(|(_, b)| largest_after.1 >= b) {
                continue;
            }
            out.push(Advice {
                from_placement: j,
                change,
                positioning_from_target: candidate,
                bound_before,
                bound_after: after.sigma,
                largest_before,
                largest_after,
                fewest_beams: fewest,
                words: format!(
                    "{}: {}",
                    change_words(&change, j),
                    bound_words(largest_before, largest_after)
                ),
            });
        }
    }
    out.sort_by(|a, b| a.largest_after.1.total_cmp(&b.largest_after.1));
    Ok(out)
}

#[cfg(test)]
#[path = "advise_tests.rs"]
mod tests;
