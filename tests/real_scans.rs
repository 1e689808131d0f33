//! What real scans do (issue 7, section 6), through the loaders and the CLI:
//! a clockwise driver (negative `angle_increment`) gives the same averaged
//! points and the same calibration as the counter-clockwise original.

use std::path::{Path, PathBuf};
use std::process::Command;

use dual_lidar_calib::io::capture_dir::load_capture_dir;
use dual_lidar_calib::io::result_file::{read_result, ResultFile};
use dual_lidar_calib::scan::{csv, json, AveragedScan, Scan, ScanFrame};

const BIN: &str = env!("CARGO_BIN_EXE_dual-lidar-calib");

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sample_scans/paper")
        .join(name)
}

/// The frame as a clockwise driver reports the same beams: beam order
/// reversed, `angle_min` the largest bearing, negative increment.
fn clockwise(frame: &ScanFrame) -> ScanFrame {
    let n = frame.ranges_m.len();
    let mut out = frame.clone();
    out.angle_min_rad = frame.angle_min_rad + (n - 1) as f64 * frame.angle_increment_rad;
    out.angle_increment_rad = -frame.angle_increment_rad;
    out.ranges_m.reverse();
    if let Some(i) = &mut out.intensities {
        i.reverse();
    }
    out
}

/// Writes a clockwise copy of each sample placement into `root`: JSON for
/// both lidars, except placement 3's acquisition lidar as CSV.
fn clockwise_copies(root: &Path) -> Vec<PathBuf> {
    (1..=3)
        .map(|k| {
            let name = format!("placement_{k}");
            let dir = root.join(&name);
            std::fs::create_dir_all(&dir).unwrap();
            for role in ["positioning", "acquisition"] {
                let text =
                    std::fs::read_to_string(sample(&name).join(format!("{role}.json"))).unwrap();
                // The raw file, not the loader: the loader would normalise.
                let original = json::parse_scan_json(&text).unwrap();
                assert!(original.frames[0].angle_increment_rad > 0.0);
                let reversed = Scan {
                    frames: original.frames.iter().map(clockwise).collect(),
                    ..original
                };
                if k == 3 && role == "acquisition" {
                    let csv_text = csv::to_csv_string(&reversed);
                    assert!(csv_text.contains(",-0.00"), "negative step written");
                    std::fs::write(dir.join(format!("{role}.csv")), csv_text).unwrap();
                } else {
                    let json_text = json::to_json_string(&reversed);
                    assert!(
                        json_text.contains("\"angle_increment\":-"),
                        "negative step written"
                    );
                    std::fs::write(dir.join(format!("{role}.json")), json_text).unwrap();
                }
            }
            dir
        })
        .collect()
}

fn solve(captures: &[PathBuf]) -> (ResultFile, String) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("result.json");
    let output = Command::new(BIN)
        .arg("solve")
        .args(captures)
        .arg("--rough")
        .arg(sample("rough.json"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout).to_string();
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    (read_result(&out).unwrap(), stdout)
}

#[test]
fn a_clockwise_driver_gives_the_same_points_and_the_same_pose() {
    let tmp = tempfile::tempdir().unwrap();
    let reversed = clockwise_copies(tmp.path());
    let originals: Vec<PathBuf> = (1..=3).map(|k| sample(&format!("placement_{k}"))).collect();
    for (original, reversed) in originals.iter().zip(&reversed) {
        let a = load_capture_dir(original).unwrap().capture;
        let b = load_capture_dir(reversed).unwrap().capture;
        for (sa, sb) in [
            (&a.positioning, &b.positioning),
            (&a.acquisition, &b.acquisition),
        ] {
            assert!(sb.frames.iter().all(|f| f.angle_increment_rad > 0.0));
            let (pa, pb) = (
                AveragedScan::from_scan(sa).points(),
                AveragedScan::from_scan(sb).points(),
            );
            assert_eq!(pa.len(), pb.len(), "{}", reversed.display());
            assert!(pa.len() > 100);
            for (p, q) in pa.iter().zip(&pb) {
                assert_eq!(p.beam, q.beam);
                assert!((p.bearing_rad - q.bearing_rad).abs() < 1e-12);
                assert_eq!(p.range_m, q.range_m);
                assert_eq!(p.samples, q.samples);
            }
        }
    }
    let (ra, _) = solve(&originals);
    let (rb, stdout) = solve(&reversed);
    for i in 0..3 {
        assert!(
            (ra.xyz[i] - rb.xyz[i]).abs() < 1e-9,
            "xyz {i}: {} vs {}\n{stdout}",
            ra.xyz[i],
            rb.xyz[i]
        );
        assert!(
            (ra.rpy[i] - rb.rpy[i]).abs() < 1e-9,
            "rpy {i}: {} vs {}",
            ra.rpy[i],
            rb.rpy[i]
        );
    }
    let truth = dual_lidar_calib::sim::read_truth(&sample("truth.json")).unwrap();
    assert!((rb.xyz[0] - truth.xyz[0]).abs() < 0.01);
    assert!((rb.rpy[1] - truth.rpy[1]).abs() < 0.01);
}

#[test]
fn clean_simulated_captures_keep_every_target_beam() {
    let truth = dual_lidar_calib::sim::read_truth(&sample("truth.json")).unwrap();
    for placement in &truth.placements {
        let capture = load_capture_dir(&sample(&placement.capture))
            .unwrap()
            .capture;
        for (scan, faces) in [
            (&capture.positioning, &placement.positioning_faces),
            (&capture.acquisition, &placement.acquisition_faces),
        ] {
            let avg = AveragedScan::from_scan(scan);
            eprintln!(
                "{} {:?}: {:?} {:?}",
                placement.capture,
                scan.sensor,
                avg.counts,
                avg.noise.map(|n| n.summary())
            );
            let lost: Vec<(usize, &str)> = faces
                .iter()
                .enumerate()
                .filter(|(b, f)| f.is_some() && !avg.status[*b].is_used())
                .map(|(b, _)| (b, avg.status[b].name()))
                .collect();
            assert!(lost.is_empty(), "{}: {lost:?}", placement.capture);
        }
    }
}

#[test]
fn the_sample_captures_are_static_and_a_moved_target_is_refused() {
    use dual_lidar_calib::scan::check_static;
    let truth = dual_lidar_calib::sim::read_truth(&sample("truth.json")).unwrap();
    for placement in &truth.placements {
        let capture = load_capture_dir(&sample(&placement.capture))
            .unwrap()
            .capture;
        for (scan, faces) in [
            (&capture.positioning, &placement.positioning_faces),
            (&capture.acquisition, &placement.acquisition_faces),
        ] {
            let target: Vec<usize> = (0..faces.len()).filter(|&b| faces[b].is_some()).collect();
            assert!(target.len() > 50);
            let report = check_static(scan, &target);
            assert!(report.can_tell && report.is_static, "{}", report.summary());
            assert!(
                (report.duration_s.unwrap() - 19.0 * scan.frames[1].stamp_s.unwrap()).abs() < 1e-9
            );
            // The target slides 1 cm away during the 20 frames.
            let mut moved = scan.clone();
            let n = moved.frames.len();
            for (k, frame) in moved.frames.iter_mut().enumerate() {
                for &b in &target {
                    frame.ranges_m[b] += 0.010 * k as f64 / (n - 1) as f64;
                }
            }
            let report = check_static(&moved, &target);
            assert!(!report.is_static, "{}: {report:?}", placement.capture);
            let summary = report.summary();
            assert!(
                summary.starts_with("not static: target beams moved"),
                "{summary}"
            );
            eprintln!("{} {:?}: {summary}", placement.capture, scan.sensor);
        }
    }
}

#[test]
fn the_measured_noise_is_the_simulators() {
    let capture = load_capture_dir(&sample("placement_2")).unwrap().capture;
    for (scan, sigma) in [(&capture.positioning, 0.012), (&capture.acquisition, 0.010)] {
        let model = AveragedScan::from_scan(scan).noise.unwrap();
        for s in [model.sigma_1m, model.sigma_3m] {
            assert!((s / sigma - 1.0).abs() < 0.1, "{}", model.summary());
        }
        assert!(model.beams_used > 400);
    }
}

/// Beams just off the ends of the target's faces (clutter or background
/// next to a face beam) and the face beam they border.
fn face_ends(faces: &[Option<dual_lidar_calib::assign::Role>]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for b in 1..faces.len().saturating_sub(1) {
        if faces[b].is_none() {
            if faces[b - 1].is_some() {
                out.push((b, b - 1));
            } else if faces[b + 1].is_some() {
                out.push((b, b + 1));
            }
        }
    }
    out
}

#[test]
fn beams_flipping_at_the_face_ends_are_dropped_and_the_solve_holds() {
    use dual_lidar_calib::pipeline::{solve_capture, PipelineSettings};
    let truth = dual_lidar_calib::sim::read_truth(&sample("truth.json")).unwrap();
    let rough = dual_lidar_calib::io::read_rough_pose(&sample("rough.json")).unwrap();
    let settings = PipelineSettings::default();
    for placement in &truth.placements {
        let clean = load_capture_dir(&sample(&placement.capture))
            .unwrap()
            .capture;
        let mut flipped = clean.clone();
        let mut injected = 0;
        for (scan, faces) in [
            (&mut flipped.positioning, &placement.positioning_faces),
            (&mut flipped.acquisition, &placement.acquisition_faces),
        ] {
            for (edge, face) in face_ends(faces) {
                // Half the frames see the face through the edge beam's
                // footprint: averaged, a phantom between the surfaces.
                let far = scan.frames[0].ranges_m[edge];
                let near = scan.frames[0].ranges_m[face];
                if !(far.is_finite() && near.is_finite() && (far - near).abs() > 0.2) {
                    continue;
                }
                for (k, frame) in scan.frames.iter_mut().enumerate() {
                    if k % 2 == 0 {
                        frame.ranges_m[edge] = frame.ranges_m[face];
                    }
                }
                injected += 1;
            }
        }
        assert!(injected >= 3, "{}: {injected}", placement.capture);
        let (_, a) = solve_capture(&clean, None, &rough, &settings).unwrap();
        let (analysis, b) = solve_capture(&flipped, None, &rough, &settings).unwrap();
        let dropped = analysis.positioning.averaged.counts.bimodal_dropped
            + analysis.acquisition.averaged.counts.bimodal_dropped;
        assert_eq!(dropped, injected, "{}", placement.capture);
        let summary = analysis.acquisition.averaged.counts.summary().unwrap();
        assert!(summary.contains("bimodal"), "{summary}");
        let (ta, tb) = (
            a.positioning_from_acquisition.translation.vector,
            b.positioning_from_acquisition.translation.vector,
        );
        assert!(
            (ta - tb).norm() < 2e-3,
            "{}: {ta} vs {tb}",
            placement.capture
        );
        let angle = a
            .positioning_from_acquisition
            .rotation
            .angle_to(&b.positioning_from_acquisition.rotation);
        assert!(angle < 2e-3, "{}: {angle}", placement.capture);
    }
}
