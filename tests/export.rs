//! `export` on a solved sample through the CLI: every pose format parsed
//! back with a real parser (roxmltree, yaml-rust2, a shell-word split) gives
//! the result's transform to 1e-9, on the sample's pose and on one with
//! clearly different roll, pitch and yaw; the clouds' counts, the report,
//! and the errors. The clouds' points are checked one by one against the
//! pipeline's face points in `src/export/cloud_tests.rs` (PLY/PCD readers).

use std::path::{Path, PathBuf};
use std::process::Command;

use dual_lidar_calib::assign::Role;
use dual_lidar_calib::export::{export_text, ExportFormat, Frames};
use dual_lidar_calib::geometry::{isometry_from_matrix, Pose};
use dual_lidar_calib::io::result_file::{read_result, write_result, ResultFile};
use nalgebra::{Matrix4, Rotation3, Vector3};

const BIN: &str = env!("CARGO_BIN_EXE_dual-lidar-calib");

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sample_scans/paper")
        .join(name)
}

/// `solve` on the three sample placements into `dir/result.json`.
fn solve_sample(dir: &Path) -> PathBuf {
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
fn tilted_pose() -> Pose {
    Pose::new(
        [-0.318_765_432_1, 0.023_456_789_1, 0.951_234_567_8],
        [0.041_234_567, 0.487_654_321, -0.123_456_789],
    )
}

/// The sample's result with its pose replaced by `pose`, written beside it.
fn with_pose(result_path: &Path, pose: &Pose) -> (PathBuf, ResultFile) {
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
fn results(dir: &Path) -> Vec<(PathBuf, ResultFile)> {
    let solved = solve_sample(dir);
    let sample_result = read_result(&solved).unwrap();
    vec![
        (solved.clone(), sample_result),
        with_pose(&solved, &tilted_pose()),
    ]
}

/// Runs `export` and gives (success, stdout, stderr).
fn export(args: &[&str]) -> (bool, String, String) {
    let output = Command::new(BIN).arg("export").args(args).output().unwrap();
    (
        output.status.success(),
        String::from_utf8_lossy(&output.stdout).to_string(),
        String::from_utf8_lossy(&output.stderr).to_string(),
    )
}

/// Exports `result` as `format` into `dir` with the default frames; gives the text.
fn export_file(result: &Path, format: &str, dir: &Path) -> String {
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
fn matrix_from(xyz: [f64; 3], rpy: [f64; 3]) -> Matrix4<f64> {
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

fn assert_is_result(result: &ResultFile, xyz: [f64; 3], rpy: [f64; 3], what: &str) {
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

fn floats(text: &str) -> Vec<f64> {
    text.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

fn three(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

#[test]
fn urdf_round_trips_the_pose() {
    let dir = tempfile::tempdir().unwrap();
    for (path, result) in results(dir.path()) {
        let text = export_file(&path, "urdf", dir.path());
        let doc = roxmltree::Document::parse(&text).unwrap();
        let robot = doc.root_element();
        assert_eq!(robot.tag_name().name(), "robot");
        let links: Vec<&str> = robot
            .children()
            .filter(|n| n.has_tag_name("link"))
            .filter_map(|n| n.attribute("name"))
            .collect();
        assert_eq!(links, ["laser_positioning", "laser_acquisition"]);
        let joint = robot.children().find(|n| n.has_tag_name("joint")).unwrap();
        assert_eq!(joint.attribute("type"), Some("fixed"));
        assert_eq!(
            joint.attribute("name"),
            Some("laser_positioning_to_laser_acquisition")
        );
        let child = |tag: &str| joint.children().find(|n| n.has_tag_name(tag)).unwrap();
        assert_eq!(child("parent").attribute("link"), Some("laser_positioning"));
        assert_eq!(child("child").attribute("link"), Some("laser_acquisition"));
        let origin = child("origin");
        let xyz = floats(origin.attribute("xyz").unwrap());
        let rpy = floats(origin.attribute("rpy").unwrap());
        assert_is_result(&result, three(&xyz), three(&rpy), "urdf");
        assert!(text.contains("maps child-frame points into the parent frame"));
        assert!(text.contains(&result.created));
    }
}

#[test]
fn xacro_round_trips_through_its_properties() {
    let dir = tempfile::tempdir().unwrap();
    for (path, result) in results(dir.path()) {
        let text = export_file(&path, "xacro", dir.path());
        let doc = roxmltree::Document::parse(&text).unwrap();
        let xacro_ns = "http://www.ros.org/wiki/xacro";
        let properties: std::collections::HashMap<String, String> = doc
            .descendants()
            .filter(|n| {
                n.tag_name().name() == "property" && n.tag_name().namespace() == Some(xacro_ns)
            })
            .map(|n| {
                (
                    n.attribute("name").unwrap().to_string(),
                    n.attribute("value").unwrap().to_string(),
                )
            })
            .collect();
        assert_eq!(properties.len(), 6);
        let substitute = |attr: &str| -> Vec<f64> {
            attr.split_whitespace()
                .map(|word| {
                    let name = word
                        .strip_prefix("${")
                        .and_then(|w| w.strip_suffix('}'))
                        .unwrap_or_else(|| panic!("{word} is not a property"));
                    properties[name].parse().unwrap()
                })
                .collect()
        };
        let origin = doc
            .descendants()
            .find(|n| n.has_tag_name("origin"))
            .unwrap();
        let xyz = substitute(origin.attribute("xyz").unwrap());
        let rpy = substitute(origin.attribute("rpy").unwrap());
        assert_is_result(&result, three(&xyz), three(&rpy), "xacro");
    }
}

/// POSIX-ish shell words: whitespace-separated, with '…', "…" and \ escapes.
fn shell_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        match c {
            '\'' => {
                in_word = true;
                for q in chars.by_ref() {
                    if q == '\'' {
                        break;
                    }
                    word.push(q);
                }
            }
            '"' => {
                in_word = true;
                while let Some(q) = chars.next() {
                    match q {
                        '"' => break,
                        '\\' => word.extend(chars.next()),
                        q => word.push(q),
                    }
                }
            }
            '\\' => {
                in_word = true;
                word.extend(chars.next());
            }
            c if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            c => {
                in_word = true;
                word.push(c);
            }
        }
    }
    if in_word {
        words.push(word);
    }
    words
}

/// The value after `--flag` in ROS 2 words.
fn flag<'a>(words: &'a [String], name: &str) -> &'a str {
    let i = words.iter().position(|w| w == name).unwrap();
    &words[i + 1]
}

fn ros2_pose(words: &[String]) -> ([f64; 3], [f64; 3]) {
    let f = |n: &str| flag(words, n).parse::<f64>().unwrap();
    (
        [f("--x"), f("--y"), f("--z")],
        [f("--roll"), f("--pitch"), f("--yaw")],
    )
}

#[test]
fn tf2_ros2_command_and_launch_snippet_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    for (path, result) in results(dir.path()) {
        let text = export_file(&path, "tf2-ros2", dir.path());
        let commands: Vec<&str> = text
            .lines()
            .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
            .collect();
        assert_eq!(
            commands.len(),
            1,
            "one command outside comments: {commands:?}"
        );
        let words = shell_words(commands[0]);
        assert_eq!(
            &words[..4],
            ["ros2", "run", "tf2_ros", "static_transform_publisher"]
        );
        assert_eq!(flag(&words, "--frame-id"), "laser_positioning");
        assert_eq!(flag(&words, "--child-frame-id"), "laser_acquisition");
        let (xyz, rpy) = ros2_pose(&words);
        assert_is_result(&result, xyz, rpy, "ros2 command");
        // The launch snippet: the Python list of arguments, commented.
        let launch = text
            .lines()
            .find(|l| l.contains("arguments=["))
            .expect("launch snippet");
        assert!(launch.starts_with('#'));
        assert!(
            text.contains("package='tf2_ros'")
                && text.contains("executable='static_transform_publisher'")
        );
        let list = launch
            .split_once("arguments=[")
            .and_then(|(_, rest)| rest.rsplit_once(']'))
            .unwrap()
            .0;
        let launch_words = shell_words(&list.replace(',', " "));
        assert_eq!(launch_words, words[4..]);
    }
}

#[test]
fn tf_ros1_positional_order_is_yaw_pitch_roll() {
    let dir = tempfile::tempdir().unwrap();
    for (path, result) in results(dir.path()) {
        let text = export_file(&path, "tf-ros1", dir.path());
        assert!(text.contains("YAW PITCH ROLL"), "{text}");
        let line = text
            .lines()
            .find(|l| l.starts_with("rosrun "))
            .expect("rosrun line");
        let words = shell_words(line);
        assert_eq!(
            &words[..3],
            ["rosrun", "tf2_ros", "static_transform_publisher"]
        );
        let args = &words[3..];
        assert_eq!(args.len(), 8, "{args:?}");
        let v: Vec<f64> = args[..6].iter().map(|a| a.parse().unwrap()).collect();
        // Positional 4, 5, 6 (1-based) are yaw, pitch, roll.
        let (xyz, rpy) = ([v[0], v[1], v[2]], [v[5], v[4], v[3]]);
        assert_is_result(&result, xyz, rpy, "ros1 rosrun");
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(v[3], result.rpy[2]), "4th is yaw");
        assert!(close(v[4], result.rpy[1]), "5th is pitch");
        assert!(close(v[5], result.rpy[0]), "6th is roll");
        assert_eq!(&args[6..], ["laser_positioning", "laser_acquisition"]);
        // The roslaunch line (commented) has the same arguments.
        let node_line = text
            .lines()
            .find(|l| l.contains("<node pkg=\"tf2_ros\""))
            .expect("roslaunch line");
        let xml = node_line.trim_start_matches('#').trim();
        let doc = roxmltree::Document::parse(xml).unwrap();
        let node = doc.root_element();
        assert_eq!(node.attribute("type"), Some("static_transform_publisher"));
        assert_eq!(shell_words(node.attribute("args").unwrap()), args);
    }
    // The tilted pose really tells the orders apart.
    let [roll, pitch, yaw] = tilted_pose().rpy_rad;
    assert!((roll - yaw).abs() > 0.1 && (roll - pitch).abs() > 0.1 && (pitch - yaw).abs() > 0.1);
}

#[test]
fn autoware_yaml_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    for (path, result) in results(dir.path()) {
        let text = export_file(&path, "autoware-yaml", dir.path());
        assert!(text.starts_with('#'));
        let docs = yaml_rust2::YamlLoader::load_from_str(&text).unwrap();
        let entry = &docs[0]["laser_positioning"]["laser_acquisition"];
        let get = |k: &str| {
            entry[k]
                .as_f64()
                .unwrap_or_else(|| panic!("{k} is not a float: {:?}", entry[k]))
        };
        let xyz = [get("x"), get("y"), get("z")];
        let rpy = [get("roll"), get("pitch"), get("yaw")];
        assert_is_result(&result, xyz, rpy, "autoware yaml");
    }
}

/// The data rows of an ASCII cloud after its header's last line, and the
/// count the header declares (`element vertex N` / `POINTS N`).
fn cloud_rows<'a>(text: &'a str, count_key: &str, last: &str) -> (usize, Vec<&'a str>) {
    let count = text
        .lines()
        .find_map(|l| l.strip_prefix(count_key))
        .and_then(|n| n.trim().parse().ok())
        .expect("point count");
    let rows = text
        .lines()
        .skip_while(|l| !l.starts_with(last))
        .skip(1)
        .collect();
    (count, rows)
}

/// The CLI writes both clouds with every face point twice (before, after);
/// their content is checked point by point in `export::cloud_tests`.
#[test]
fn ply_and_pcd_from_the_cli_hold_every_face_point_twice() {
    let dir = tempfile::tempdir().unwrap();
    let solved = solve_sample(dir.path());
    let result = read_result(&solved).unwrap();
    let face_points: usize = result
        .placements
        .iter()
        .map(|p| p.points.values().sum::<usize>())
        .sum();
    let ply = export_file(&solved, "ply", dir.path());
    let (n, rows) = cloud_rows(&ply, "element vertex ", "end_header");
    assert_eq!((n, rows.len()), (2 * face_points, 2 * face_points));
    let pcd = export_file(&solved, "pcd", dir.path());
    let (n, pcd_rows) = cloud_rows(&pcd, "POINTS ", "DATA ascii");
    assert_eq!((n, pcd_rows.len()), (2 * face_points, 2 * face_points));
    assert_eq!(rows, pcd_rows, "the same points in both");
    for row in rows {
        let words: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(words.len(), 6, "{row}");
        assert!(words[..3].iter().all(|w| w.parse::<f64>().is_ok()), "{row}");
        assert!(words[3].parse::<u8>().unwrap() <= 4 && ["0", "1"].contains(&words[5]));
    }
}

#[test]
fn report_has_the_pose_sigmas_f_cop_and_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let (path, result) = results(dir.path()).pop().unwrap();
    let html = export_file(&path, "report", dir.path());
    assert!(html.starts_with("<!DOCTYPE html>"));
    let pose =
        Pose::from_isometry(&isometry_from_matrix(&result.positioning_from_acquisition).unwrap());
    for v in pose.to_vector() {
        assert!(html.contains(&format!("{v}")), "pose value {v}");
    }
    assert!(html.contains(&format!("{:.3} mm", result.xyz[0] * 1e3)));
    assert!(html.contains(&format!("{:.4}°", result.rpy[1].to_degrees())));
    assert!(html.contains("statistical 1σ") && html.contains("total 1σ"));
    let sigma = result.sigma_total.unwrap();
    assert!(html.contains(&format!("{:.3} mm", sigma.x.unwrap() * 1e3)));
    assert!(html.contains(">held<"), "z is held in level mode");
    assert!(html.contains("f_cop"));
    assert!(html.contains(&format!("{:.3}", result.f_cop_m.after.all * 1e3)));
    assert!(html.contains(&format!("{:.3}", result.f_cop_m.before.all * 1e3)));
    assert!(html.contains("Uncertainty budget") && html.contains("Range offsets"));
    assert_eq!(
        html.matches("<svg").count(),
        6,
        "two pictures per placement"
    );
    for role in Role::ALL {
        assert!(html.contains(&format!("data-face=\"{}\"", role.name())));
    }
    assert!(!html.contains("<script") && !html.contains("src=") && !html.contains("href="));
    assert!(!html.contains("pictures left out"));
}

#[test]
fn missing_captures_leave_pictures_out_and_refuse_clouds() {
    let dir = tempfile::tempdir().unwrap();
    let solved = solve_sample(dir.path());
    let mut result = read_result(&solved).unwrap();
    let gone = dir.path().join("moved_away/placement_1");
    result.inputs.captures[0] = gone.display().to_string();
    result.placements[0].capture = Some(gone.display().to_string());
    let path = dir.path().join("result_moved.json");
    write_result(&path, &result).unwrap();
    let html = export_file(&path, "report", dir.path());
    assert!(
        html.contains("Captures not found: pictures left out"),
        "report degrades"
    );
    assert!(html.contains("moved_away/placement_1"));
    assert_eq!(html.matches("<svg").count(), 4);
    let out = dir.path().join("cloud.ply");
    let (ok, _, stderr) = export(&[
        path.to_str().unwrap(),
        "--format",
        "ply",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("moved_away/placement_1") && stderr.contains("not found"),
        "{stderr}"
    );
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(!out.exists());
}

#[test]
fn bad_frame_names_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let solved = solve_sample(dir.path());
    for (flag_name, name, why) in [
        ("--parent", "base link", "whitespace"),
        ("--child", "lidar\"2", "quote"),
        ("--child", "a<b", "XML-special"),
        ("--parent", "", "empty"),
    ] {
        let out = dir.path().join("bad.urdf");
        let (ok, _, stderr) = export(&[
            solved.to_str().unwrap(),
            "--format",
            "urdf",
            flag_name,
            name,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!ok, "{name:?} accepted");
        assert!(
            stderr.contains("frame name") && stderr.contains(why),
            "{stderr}"
        );
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(!out.exists());
    }
    // The library says the same.
    let result = read_result(&solved).unwrap();
    let frames = Frames {
        parent: "ok".into(),
        child: "not ok".into(),
    };
    let err = export_text(&result, ExportFormat::Urdf, &frames, None).unwrap_err();
    assert!(err.to_string().contains("child frame name"), "{err}");
}

#[test]
fn out_into_a_missing_directory_is_an_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let solved = solve_sample(dir.path());
    for format in ["urdf", "report", "ply"] {
        let out = dir.path().join("no/such/dir/out.file");
        let (ok, stdout, stderr) = export(&[
            solved.to_str().unwrap(),
            "--format",
            format,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!ok, "{stdout}");
        assert!(
            stderr.contains("out.file") && stderr.contains("does not exist"),
            "{stderr}"
        );
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(!dir.path().join("no").exists());
    }
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["result.json"], "no stray files");
}

#[test]
fn every_format_exports_from_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let solved = solve_sample(dir.path());
    for format in ExportFormat::ALL {
        let text = export_file(&solved, format.name(), dir.path());
        assert!(
            text.contains("maps child-frame points into the parent frame"),
            "{format}"
        );
        assert!(!text.is_empty());
    }
}
