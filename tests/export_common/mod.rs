//! Shared helpers of the export tests: solve the sample, export through the CLI, rebuild a transform.
#![allow(dead_code, unused_imports)]

pub use std::path::{Path, PathBuf};
pub use std::process::Command;

pub use dual_lidar_calib::assign::Role;
pub use dual_lidar_calib::export::{export_text, ExportFormat, Frames};
pub use dual_lidar_calib::geometry::{isometry_from_matrix, Pose};
pub use dual_lidar_calib::io::result_file::{read_result, write_result, ResultFile};
pub use nalgebra::{Matrix4, Rotation3, Vector3};

pub const BIN: &str = env!("CARGO_BIN_EXE_dual-lidar-calib");

pub fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sample_scans/paper")
        .join(name)
}

/// `solve` on the three sample placements into `dir/result.json`.
pub fn solve_sample(dir: &Path) -> PathBuf {
    let out = dir.join("result.json");
    let output = Command::new(BIN)
        .arg("solve")
        .args([
            sample("placement_1"),
            sample("placement_2"),
            sample("placement_3"),
        ])
        .arg("--rough")
        .arg(sample("rough.json"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    out
}

/// A pose whose roll, pitch and yaw all differ (and differ in sign).
pub fn tilted_pose() -> Pose {
    Pose::new(
        [-0.318_765_432_1, 0.023_456_789_1, 0.951_234_567_8],
        [0.041_234_567, 0.487_654_321, -0.123_456_789],
    )
}

/// The sample's result with its pose replaced by `pose`, written beside it.
pub fn with_pose(result_path: &Path, pose: &Pose) -> (PathBuf, ResultFile) {
    let mut result = read_result(result_path).unwrap();
    let record = dual_lidar_calib::io::result_file::PoseRecord::new(&pose.to_isometry());
    result.positioning_from_acquisition = record.matrix;
    result.xyz = record.xyz;
    result.rpy = record.rpy;
    result.quaternion_xyzw = record.quaternion_xyzw;
    let path = result_path.with_file_name("result_tilted.json");
    write_result(&path, &result).unwrap();
    (path, result)
}

/// Both results the round trips run on: the sample's and the tilted one.
pub fn results(dir: &Path) -> Vec<(PathBuf, ResultFile)> {
    let solved = solve_sample(dir);
    let sample_result = read_result(&solved).unwrap();
    vec![
        (solved.clone(), sample_result),
        with_pose(&solved, &tilted_pose()),
    ]
}

/// Runs `export` and gives (success, stdout, stderr).
pub fn export(args: &[&str]) -> (bool, String, String) {
    let output = Command::new(BIN).arg("export").args(args).output().unwrap();
    (
        output.status.success(),
        String::from_utf8_lossy(&output.stdout).to_string(),
        String::from_utf8_lossy(&output.stderr).to_string(),
    )
}

/// Exports `result` as `format` into `dir` with the default frames; gives the text.
pub fn export_file(result: &Path, format: &str, dir: &Path) -> String {
    let out = dir.join(format!("out.{format}"));
    let (ok, stdout, stderr) = export(&[
        result.to_str().unwrap(),
        "--format",
        format,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{format}: {stdout}\n{stderr}");
    assert!(
        stdout.contains("wrote") && stdout.contains("convention"),
        "{stdout}"
    );
    std::fs::read_to_string(&out).unwrap()
}

/// `Rz(yaw) Ry(pitch) Rx(roll)` with the translation, built from the axes
/// (not through the crate's `Pose`).
pub fn matrix_from(xyz: [f64; 3], rpy: [f64; 3]) -> Matrix4<f64> {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), rpy[2])
        * Rotation3::from_axis_angle(&Vector3::y_axis(), rpy[1])
        * Rotation3::from_axis_angle(&Vector3::x_axis(), rpy[0]);
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(r.matrix());
    for i in 0..3 {
        m[(i, 3)] = xyz[i];
    }
    m
}

pub fn assert_is_result(result: &ResultFile, xyz: [f64; 3], rpy: [f64; 3], what: &str) {
    let m = matrix_from(xyz, rpy);
    for r in 0..4 {
        for c in 0..4 {
            let want = result.positioning_from_acquisition[r][c];
            assert!(
                (m[(r, c)] - want).abs() < 1e-9,
                "{what}: [{r}][{c}] {} vs {want}",
                m[(r, c)]
            );
        }
    }
}

pub fn floats(text: &str) -> Vec<f64> {
    text.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

pub fn three(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}
