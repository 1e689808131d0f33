//! Writing a simulation as capture directories with `rough.json` and
//! `truth.json`, and reading `truth.json` back.

use std::path::Path;

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use super::placement::TargetPlacement;
use super::realism::{MixedPixel, Realism};
use super::{SimCapture, Simulation};
use crate::assign::{Assignment, BearingWindow, Role};
use crate::geometry::{isometry_from_matrix, matrix_from_isometry, Pose};
use crate::io::capture_dir::ASSIGNMENT_FILE;
use crate::io::{write_assignment, write_atomic, write_rough_pose};
use crate::scan::json::write_scan_json;
use crate::scan::SensorRole;
use crate::{Error, Result};

#[derive(Serialize, Deserialize)]
struct TruthFile {
    positioning_from_acquisition: [[f64; 4]; 4],
    xyz: [f64; 3],
    rpy: [f64; 3],
    seed: u64,
    placements: Vec<PlacementFile>,
    /// Absent in truth files written before the realism effects: all off.
    #[serde(default)]
    realism: RealismFile,
    /// Absent before the realism effects: the identity.
    #[serde(default)]
    world_from_positioning: Option<[[f64; 4]; 4]>,
}

/// The realism in force, with the sensors' footprint parameters.
#[derive(Serialize, Deserialize, Default)]
#[serde(default)]
struct RealismFile {
    range_offset_m: [f64; 2],
    range_scale: [f64; 2],
    footprint: bool,
    incidence_noise: bool,
    positioning_tilt_rad: [f64; 2],
    face_angle_error_rad: [f64; 3],
    /// `[positioning, acquisition]` full beam divergence (rad).
    beam_divergence_rad: [f64; 2],
    /// `[positioning, acquisition]`.
    mixed_pixel: [MixedPixel; 2],
}

#[derive(Serialize, Deserialize)]
struct PlacementFile {
    capture: String,
    distance_m: f64,
    bearing_rad: f64,
    yaw_offset_rad: f64,
    #[serde(default)]
    tilt_roll_rad: f64,
    #[serde(default)]
    tilt_pitch_rad: f64,
    #[serde(default)]
    height_m: f64,
    world_from_target: [[f64; 4]; 4],
    /// Absent before the realism effects: `world_from_target`.
    #[serde(default)]
    positioning_from_target: Option<[[f64; 4]; 4]>,
    positioning_faces: Vec<Option<Role>>,
    acquisition_faces: Vec<Option<Role>>,
}

/// The content of `truth.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// The true `positioning_from_acquisition`.
    pub positioning_from_acquisition: Isometry3<f64>,
    /// Its translation (m), as written.
    pub xyz: [f64; 3],
    /// Its roll, pitch, yaw (rad, REP-103), as written.
    pub rpy: [f64; 3],
    /// The simulator's seed.
    pub seed: u64,
    /// One entry per capture directory.
    pub placements: Vec<TruthPlacement>,
    /// The real-rig effects in force (all off for files written before them).
    pub realism: Realism,
    /// Full beam divergence `[positioning, acquisition]` (rad) of the
    /// sensor models (used only with `realism.footprint`; zero in old files).
    pub beam_divergence_rad: [f64; 2],
    /// Mixed-pixel behaviour `[positioning, acquisition]` of the sensor models.
    pub mixed_pixel: [MixedPixel; 2],
    /// `P`'s pose in the room (identity unless `realism` tilts it).
    pub world_from_positioning: Isometry3<f64>,
}

/// The truth of one capture.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthPlacement {
    /// Capture directory name (`placement_1`, ...).
    pub capture: String,
    /// Where the target stood.
    pub placement: TargetPlacement,
    /// The target frame in the world (the room; = the positioning frame
    /// unless `P` is tilted).
    pub world_from_target: Isometry3<f64>,
    /// The target frame in the positioning lidar's frame (what a solve estimates).
    pub positioning_from_target: Isometry3<f64>,
    /// Per positioning beam, the face hit (`None`: clutter or no return).
    pub positioning_faces: Vec<Option<Role>>,
    /// Per acquisition beam, likewise.
    pub acquisition_faces: Vec<Option<Role>>,
}

/// `truth.json` text for a simulation (pretty-printed header, one line per label list).
pub fn truth_to_json(sim: &Simulation) -> String {
    let pose = Pose::from_isometry(&sim.positioning_from_acquisition);
    let file = TruthFile {
        positioning_from_acquisition: matrix_from_isometry(&sim.positioning_from_acquisition),
        xyz: pose.xyz_m,
        rpy: pose.rpy_rad,
        seed: sim.seed,
        placements: sim
            .captures
            .iter()
            .map(|c| PlacementFile {
                capture: c.name.clone(),
                distance_m: c.placement.distance_m,
                bearing_rad: c.placement.bearing_rad,
                yaw_offset_rad: c.placement.yaw_offset_rad,
                tilt_roll_rad: c.placement.tilt_roll_rad,
                tilt_pitch_rad: c.placement.tilt_pitch_rad,
                height_m: c.placement.height_m,
                world_from_target: matrix_from_isometry(&c.world_from_target),
                positioning_from_target: Some(matrix_from_isometry(&c.positioning_from_target)),
                positioning_faces: c.positioning_faces.clone(),
                acquisition_faces: c.acquisition_faces.clone(),
            })
            .collect(),
        realism: RealismFile {
            range_offset_m: sim.realism.range_offset_m,
            range_scale: sim.realism.range_scale,
            footprint: sim.realism.footprint,
            incidence_noise: sim.realism.incidence_noise,
            positioning_tilt_rad: sim.realism.positioning_tilt_rad,
            face_angle_error_rad: sim.realism.face_angle_error_rad,
            beam_divergence_rad: [
                sim.positioning.beam_divergence_rad,
                sim.acquisition.beam_divergence_rad,
            ],
            mixed_pixel: [sim.positioning.mixed_pixel, sim.acquisition.mixed_pixel],
        },
        world_from_positioning: Some(matrix_from_isometry(&sim.world_from_positioning)),
    };
    // Plain numbers, strings and nulls: serialising cannot fail.
    serde_json::to_string(&file).unwrap_or_default()
}

/// Options of `write_simulation_with`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WriteOptions {
    /// Also write each capture's `assignment.json` from the truth labels
    /// (`truth_assignment`), e.g. to compare the automatic assignment
    /// (which handles tilted targets with `AssignParams::tilted`) with the truth.
    pub assignments: bool,
}

/// Fraction of a beam step added on each side of a role's first and last
/// beam bearing (just under a half, so neighbouring windows do not touch).
const WINDOW_MARGIN_STEPS: f64 = 0.45;

/// The assignment of a capture from its truth labels: per role, the
/// bearings of its first and last labelled beam widened by just under half
/// a beam step. An error when a role has no labelled beam.
pub fn truth_assignment(capture: &SimCapture) -> Result<Assignment> {
    let window = |role: Role| -> Result<BearingWindow> {
        let (scan, labels) = match role.sensor() {
            SensorRole::Positioning => (&capture.capture.positioning, &capture.positioning_faces),
            SensorRole::Acquisition => (&capture.capture.acquisition, &capture.acquisition_faces),
        };
        let frame = scan.frames.first().ok_or_else(|| {
            Error::InvalidInput(format!("{}: the scan has no frame", capture.name))
        })?;
        let beams: Vec<usize> = labels
            .iter()
            .enumerate()
            .filter_map(|(i, l)| (*l == Some(role)).then_some(i))
            .collect();
        let (Some(first), Some(last)) = (beams.first(), beams.last()) else {
            return Err(Error::InvalidInput(format!(
                "{}: no beam hits {role}, no assignment",
                capture.name
            )));
        };
        let margin = WINDOW_MARGIN_STEPS * frame.angle_increment_rad;
        BearingWindow::new(
            frame.bearing_rad(*first) - margin,
            frame.bearing_rad(*last) + margin,
        )
        .map_err(|e| Error::InvalidInput(format!("{}: {role}: {e}", capture.name)))
    };
    let assignment = Assignment {
        h_a: window(Role::HA)?,
        h_b: window(Role::HB)?,
        l_a: window(Role::LA)?,
        l_b: window(Role::LB)?,
        l_c: window(Role::LC)?,
    };
    assignment
        .validate()
        .map_err(|e| Error::InvalidInput(format!("{}: truth assignment: {e}", capture.name)))?;
    Ok(assignment)
}

/// Writes `dir/rough.json`, `dir/truth.json` and `dir/placement_N/{positioning,
/// acquisition}.json`, creating directories as needed; every file atomically.
pub fn write_simulation(dir: &Path, sim: &Simulation) -> Result<()> {
    write_simulation_with(dir, sim, &WriteOptions::default())
}

/// `write_simulation`, and with `options.assignments` each capture's
/// `assignment.json` from the truth labels.
pub fn write_simulation_with(dir: &Path, sim: &Simulation, options: &WriteOptions) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    for capture in &sim.captures {
        let cap_dir = dir.join(&capture.name);
        std::fs::create_dir_all(&cap_dir).map_err(|e| Error::io(&cap_dir, e))?;
        write_scan_json(
            &cap_dir.join("positioning.json"),
            &capture.capture.positioning,
        )?;
        write_scan_json(
            &cap_dir.join("acquisition.json"),
            &capture.capture.acquisition,
        )?;
        if options.assignments {
            write_assignment(&cap_dir.join(ASSIGNMENT_FILE), &truth_assignment(capture)?)?;
        }
    }
    write_rough_pose(&dir.join("rough.json"), &sim.rough)?;
    write_atomic(&dir.join("truth.json"), truth_to_json(sim).as_bytes())
}

/// Reads `truth.json`; errors name the file.
pub fn read_truth(path: &Path) -> Result<Truth> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let file: TruthFile = serde_json::from_str(&text)
        .map_err(|e| Error::format(path, format!("invalid truth JSON: {e}")))?;
    let positioning_from_acquisition = isometry_from_matrix(&file.positioning_from_acquisition)
        .map_err(|m| Error::format(path, format!("positioning_from_acquisition: {m}")))?;
    let placements = file
        .placements
        .into_iter()
        .map(|p| {
            let world_from_target = isometry_from_matrix(&p.world_from_target).map_err(|m| {
                Error::format(path, format!("{}: world_from_target: {m}", p.capture))
            })?;
            let positioning_from_target = match &p.positioning_from_target {
                None => world_from_target,
                Some(m) => isometry_from_matrix(m).map_err(|m| {
                    Error::format(path, format!("{}: positioning_from_target: {m}", p.capture))
                })?,
            };
            Ok(TruthPlacement {
                capture: p.capture,
                placement: TargetPlacement {
                    distance_m: p.distance_m,
                    bearing_rad: p.bearing_rad,
                    yaw_offset_rad: p.yaw_offset_rad,
                    tilt_roll_rad: p.tilt_roll_rad,
                    tilt_pitch_rad: p.tilt_pitch_rad,
                    height_m: p.height_m,
                },
                world_from_target,
                positioning_from_target,
                positioning_faces: p.positioning_faces,
                acquisition_faces: p.acquisition_faces,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let world_from_positioning = match &file.world_from_positioning {
        None => Isometry3::identity(),
        Some(m) => isometry_from_matrix(m)
            .map_err(|m| Error::format(path, format!("world_from_positioning: {m}")))?,
    };
    let r = &file.realism;
    let realism = Realism {
        range_offset_m: r.range_offset_m,
        range_scale: r.range_scale,
        footprint: r.footprint,
        incidence_noise: r.incidence_noise,
        positioning_tilt_rad: r.positioning_tilt_rad,
        face_angle_error_rad: r.face_angle_error_rad,
    };
    realism
        .validate()
        .map_err(|e| Error::format(path, format!("realism: {e}")))?;
    Ok(Truth {
        positioning_from_acquisition,
        xyz: file.xyz,
        rpy: file.rpy,
        seed: file.seed,
        placements,
        realism,
        beam_divergence_rad: r.beam_divergence_rad,
        mixed_pixel: r.mixed_pixel,
        world_from_positioning,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::json::{read_scan_json, to_json_string};
    use crate::sim::{simulate, SimConfig};

    #[test]
    fn written_files_round_trip() {
        let sim = simulate(&SimConfig {
            seed: 9,
            frames: 2,
            placements: 2,
            paper: false,
            ..SimConfig::paper()
        })
        .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("new/sim");
        write_simulation(&out, &sim).unwrap();
        let truth = read_truth(&out.join("truth.json")).unwrap();
        assert_eq!(truth.seed, 9);
        let d = truth.positioning_from_acquisition.to_homogeneous()
            - sim.positioning_from_acquisition.to_homogeneous();
        assert!(d.norm() < 1e-12);
        let pose = Pose::from_isometry(&sim.positioning_from_acquisition);
        assert_eq!(truth.xyz, pose.xyz_m);
        assert_eq!(truth.rpy, pose.rpy_rad);
        assert_eq!(truth.placements.len(), 2);
        for (t, cap) in truth.placements.iter().zip(&sim.captures) {
            assert_eq!(t.capture, cap.name);
            let (a, b) = (t.placement, cap.placement);
            assert!((a.distance_m - b.distance_m).abs() < 1e-12);
            assert!((a.bearing_rad - b.bearing_rad).abs() < 1e-12);
            assert!((a.yaw_offset_rad - b.yaw_offset_rad).abs() < 1e-12);
            assert_eq!(t.positioning_faces, cap.positioning_faces);
            assert_eq!(t.acquisition_faces, cap.acquisition_faces);
            let d = t.world_from_target.to_homogeneous() - cap.world_from_target.to_homogeneous();
            assert!(d.norm() < 1e-12);
            for (file, scan) in [
                ("positioning.json", &cap.capture.positioning),
                ("acquisition.json", &cap.capture.acquisition),
            ] {
                let read = read_scan_json(&out.join(&cap.name).join(file)).unwrap();
                assert_eq!(to_json_string(&read), to_json_string(scan));
                assert_eq!(read.model.as_deref(), scan.model.as_deref());
                assert!(read.sensor.is_some());
            }
        }
        let rough = crate::io::read_rough_pose(&out.join("rough.json")).unwrap();
        assert!((rough.to_homogeneous() - sim.rough.to_homogeneous()).norm() < 1e-12);
    }

    #[test]
    fn truth_read_errors_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("truth.json");
        let missing = read_truth(&path).unwrap_err().to_string();
        assert!(missing.contains("truth.json"), "{missing}");
        std::fs::write(&path, r#"{"seed": 1}"#).unwrap();
        let bad = read_truth(&path).unwrap_err().to_string();
        assert!(bad.contains("truth.json"), "{bad}");
    }
}
