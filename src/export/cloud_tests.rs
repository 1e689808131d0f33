//! The point clouds read back with small PLY and PCD readers written here:
//! every face point of the sample's captures, before (rough pose) and after
//! (the result), equal to the pose applied to the pipeline's own face
//! points to 1e-9; on the sample's result and on a tilted pose.

use std::path::{Path, PathBuf};

use super::*;
use crate::assign::Role;
use crate::calibrate::{calibrate, CalibrationInput, CalibrationSettings};
use crate::io::result_file::PoseRecord;
use crate::pipeline::{analyse_capture, PipelineSettings};

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sample_scans/paper")
        .join(name)
}

/// The sample's three placements calibrated with the core's entry point.
fn sample_result() -> ResultFile {
    let loaded: Vec<_> = (1..=3)
        .map(|k| crate::io::load_capture_dir(&sample(&format!("placement_{k}"))).unwrap())
        .collect();
    let inputs: Vec<CalibrationInput> = loaded
        .iter()
        .map(|c| CalibrationInput::new(Some(&c.dir), &c.capture, c.assignment))
        .collect();
    let rough_path = sample("rough.json");
    let rough = crate::io::read_rough_pose(&rough_path).unwrap();
    calibrate(
        &inputs,
        &rough,
        Some(&rough_path),
        &CalibrationSettings::default(),
    )
    .unwrap()
    .result
}

/// The sample's result, and the same with a pose whose roll, pitch and yaw all differ.
fn results() -> Vec<ResultFile> {
    let sample = sample_result();
    let mut tilted = sample.clone();
    let pose = Pose::new([-0.3187, 0.0234, 0.9512], [0.0412, 0.4876, -0.1234]);
    let record = PoseRecord::new(&pose.to_isometry());
    tilted.positioning_from_acquisition = record.matrix;
    tilted.xyz = record.xyz;
    tilted.rpy = record.rpy;
    vec![sample, tilted]
}

/// One parsed cloud point: x y z face placement state.
#[derive(Debug, Clone, Copy)]
struct Pt {
    xyz: [f64; 3],
    face: u8,
    placement: usize,
    state: u8,
}

fn parse_row(fields: &[&str], names: &[String], line: &str) -> Pt {
    let words: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(words.len(), names.len(), "{line}");
    let get = |n: &str| words[names.iter().position(|x| x == n).unwrap()];
    for f in fields {
        assert!(names.iter().any(|n| n == f), "field {f} missing");
    }
    Pt {
        xyz: [get("x"), get("y"), get("z")].map(|v| v.parse().unwrap()),
        face: get("face").parse().unwrap(),
        placement: get("placement").parse().unwrap(),
        state: get("state").parse().unwrap(),
    }
}

const FIELDS: [&str; 6] = ["x", "y", "z", "face", "placement", "state"];

/// An ASCII PLY reader: the vertex element's properties, then the rows.
fn read_ply(text: &str) -> Vec<Pt> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("ply"));
    assert_eq!(lines.next(), Some("format ascii 1.0"));
    let mut names = Vec::new();
    let mut count = 0usize;
    for line in lines.by_ref() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["comment", ..] => {}
            ["element", "vertex", n] => count = n.parse().unwrap(),
            ["property", ty, name] => {
                if ["x", "y", "z"].contains(name) {
                    assert_eq!(*ty, "double", "full precision");
                }
                names.push(name.to_string());
            }
            ["end_header"] => break,
            other => panic!("unexpected header line {other:?}"),
        }
    }
    let rows: Vec<Pt> = lines.map(|l| parse_row(&FIELDS, &names, l)).collect();
    assert_eq!(rows.len(), count);
    rows
}

/// An ASCII PCD v0.7 reader.
fn read_pcd(text: &str) -> Vec<Pt> {
    let mut lines = text.lines();
    let mut names = Vec::new();
    let mut points = 0usize;
    let mut width = 0usize;
    let mut seen = Vec::new();
    for line in lines.by_ref() {
        if line.starts_with('#') {
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        seen.push(words[0].to_string());
        match words[0] {
            "FIELDS" => names = words[1..].iter().map(|s| s.to_string()).collect(),
            "SIZE" => assert_eq!(&words[1..4], ["8", "8", "8"], "double x y z"),
            "TYPE" => assert_eq!(&words[1..4], ["F", "F", "F"]),
            "WIDTH" => width = words[1].parse().unwrap(),
            "HEIGHT" => assert_eq!(words[1], "1"),
            "POINTS" => points = words[1].parse().unwrap(),
            "DATA" => {
                assert_eq!(words[1], "ascii");
                break;
            }
            _ => {}
        }
    }
    assert_eq!(
        seen,
        [
            "VERSION",
            "FIELDS",
            "SIZE",
            "TYPE",
            "COUNT",
            "WIDTH",
            "HEIGHT",
            "VIEWPOINT",
            "POINTS",
            "DATA"
        ]
    );
    let rows: Vec<Pt> = lines.map(|l| parse_row(&FIELDS, &names, l)).collect();
    assert_eq!(rows.len(), points);
    assert_eq!(width, points);
    rows
}

/// Checks a parsed cloud against face points computed independently (the
/// pipeline's analysis of each capture with the recorded assignment).
fn check_cloud(rows: &[Pt], result: &ResultFile, what: &str) {
    let after = isometry_from_matrix(&result.positioning_from_acquisition).unwrap();
    let before = isometry_from_matrix(&result.rough.matrix).unwrap();
    let rough = before;
    let mut expected_total = 0;
    for (k, record) in result.placements.iter().enumerate() {
        let loaded =
            crate::io::load_capture_dir(Path::new(record.capture.as_deref().unwrap())).unwrap();
        let analysis = analyse_capture(
            &loaded.capture,
            Some(&record.assignment),
            &rough,
            &PipelineSettings::default(),
        )
        .unwrap();
        for (face_id, role) in Role::ALL.into_iter().enumerate() {
            let local = analysis.face_points.get(role);
            assert_eq!(
                record.points.get(role.name()).copied(),
                Some(local.len()),
                "{what}: {} points",
                role.name()
            );
            for (state, m) in [(0u8, before), (1u8, after)] {
                let got: Vec<&Pt> = rows
                    .iter()
                    .filter(|p| {
                        p.placement == k + 1 && p.face as usize == face_id && p.state == state
                    })
                    .collect();
                assert_eq!(
                    got.len(),
                    local.len(),
                    "{what}: placement {} {} state {state}",
                    k + 1,
                    role.name()
                );
                expected_total += local.len();
                for (p, q) in got.iter().zip(local) {
                    let v = nalgebra::Point3::new(q.x, q.y, 0.0);
                    let want = match role.sensor() {
                        crate::scan::SensorRole::Positioning => v,
                        crate::scan::SensorRole::Acquisition => m * v,
                    };
                    for i in 0..3 {
                        assert!(
                            (p.xyz[i] - want[i]).abs() < 1e-9,
                            "{what}: {:?} vs {want}",
                            p.xyz
                        );
                    }
                }
            }
        }
    }
    assert_eq!(
        rows.len(),
        expected_total,
        "{what}: nothing else in the cloud"
    );
}

#[test]
fn ply_and_pcd_hold_the_points_before_and_after() {
    for result in results() {
        let placements = ExportPlacements::load(&result, None);
        assert!(placements.missing.is_empty(), "{:?}", placements.missing);
        let frames = Frames::default();
        let ply = export_text(&result, ExportFormat::Ply, &frames, Some(&placements)).unwrap();
        assert!(ply.contains("comment state: 0 = before"));
        check_cloud(&read_ply(&ply), &result, "ply");
        let pcd = export_text(&result, ExportFormat::Pcd, &frames, Some(&placements)).unwrap();
        assert!(pcd.contains("# face: 0 = H_A"));
        check_cloud(&read_pcd(&pcd), &result, "pcd");
    }
}

#[test]
fn custom_frames_reach_every_format() {
    let result = sample_result();
    let frames = Frames::new("base/lidar_front", "sensor_kit.lidar-2").unwrap();
    let placements = ExportPlacements::load(&result, None);
    for format in ExportFormat::ALL {
        let text = export_text(&result, format, &frames, Some(&placements)).unwrap();
        assert!(
            text.contains("base/lidar_front -> sensor_kit.lidar-2"),
            "{format}"
        );
    }
    let yaml = export_text(&result, ExportFormat::AutowareYaml, &frames, None).unwrap();
    let docs = yaml_rust2::YamlLoader::load_from_str(&yaml).unwrap();
    assert!(docs[0]["base/lidar_front"]["sensor_kit.lidar-2"]["yaw"]
        .as_f64()
        .is_some());
    let xacro = export_text(&result, ExportFormat::Xacro, &frames, None).unwrap();
    assert!(xacro.contains("${base_lidar_front_to_sensor_kit_lidar_2_yaw}"));
}

#[test]
fn placements_from_analyses_match_the_loaded_ones() {
    let result = sample_result();
    let loaded = ExportPlacements::load(&result, None);
    let record = &result.placements[0];
    let capture =
        crate::io::load_capture_dir(Path::new(record.capture.as_deref().unwrap())).unwrap();
    let rough = crate::geometry::isometry_from_matrix(&result.rough.matrix).unwrap();
    let analysis = analyse_capture(
        &capture.capture,
        Some(&record.assignment),
        &rough,
        &PipelineSettings::default(),
    )
    .unwrap();
    let from_analysis =
        ExportPlacement::from_analysis(1, loaded.placements[0].name.clone(), &analysis);
    assert_eq!(from_analysis, loaded.placements[0]);
}

/// 6-DoF results record no per-placement assignment (no closed form): the
/// clouds name what is missing, the report still comes out, and the GUI's
/// analyses give the clouds.
#[test]
fn six_dof_results_report_and_name_missing_assignments() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_scans/realistic_tilted");
    let loaded: Vec<_> = (1..=6)
        .map(|k| crate::io::load_capture_dir(&dir.join(format!("placement_{k}"))).unwrap())
        .collect();
    let inputs: Vec<CalibrationInput> = loaded
        .iter()
        .map(|c| CalibrationInput::new(Some(&c.dir), &c.capture, c.assignment))
        .collect();
    let rough_path = dir.join("rough.json");
    let rough = crate::io::read_rough_pose(&rough_path).unwrap();
    let settings = CalibrationSettings {
        mode: crate::refine::RefineMode::Full6Dof,
        ..CalibrationSettings::default()
    };
    let calibrated = calibrate(&inputs, &rough, Some(&rough_path), &settings).unwrap();
    let result = &calibrated.result;
    assert!(result.placements.is_empty());
    let frames = Frames::default();
    let from_disk = ExportPlacements::load(result, None);
    let err = export_text(result, ExportFormat::Ply, &frames, Some(&from_disk))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("placement_1") && err.contains("no assignment recorded"),
        "{err}"
    );
    let html = export_text(result, ExportFormat::Report, &frames, Some(&from_disk)).unwrap();
    assert!(html.contains("pictures left out") && html.contains("observations"));
    let from_gui = ExportPlacements::new(
        calibrated
            .analyses
            .iter()
            .enumerate()
            .map(|(k, (name, a))| {
                ExportPlacement::from_analysis(k + 1, name.display().to_string(), a)
            })
            .collect(),
    );
    let pcd = export_text(result, ExportFormat::Pcd, &frames, Some(&from_gui)).unwrap();
    let rows = read_pcd(&pcd);
    let per_state: usize = calibrated
        .analyses
        .iter()
        .map(|(_, a)| {
            Role::ALL
                .iter()
                .map(|r| a.face_points.get(*r).len())
                .sum::<usize>()
        })
        .sum();
    assert_eq!(rows.len(), 2 * per_state);
    let html = export_text(result, ExportFormat::Report, &frames, Some(&from_gui)).unwrap();
    assert_eq!(html.matches("<svg").count(), 12);
}
