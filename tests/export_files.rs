//! `export` of the clouds and the report through the CLI, and its errors:
//! the clouds' counts, the report's contents, missing captures, bad frame
//! names, a missing output directory. The clouds' points are checked one by
//! one against the pipeline's face points in `src/export/cloud_tests.rs`.

mod export_common;

use export_common::*;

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
