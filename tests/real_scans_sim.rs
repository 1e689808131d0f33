//! The averaging on the simulator's real-rig effects (issue 7 §6 and §8):
//! beam footprints with mixed pixels (the URG-04LX averages the surfaces
//! under its footprint into one phantom range, the LMS111 flips between
//! them from frame to frame).

use nalgebra::{Isometry3, Point3};

use dual_lidar_calib::assign::{auto_assign, Role};
use dual_lidar_calib::pipeline::{face_points_from_assignment, PipelineSettings};
use dual_lidar_calib::scan::{AverageParams, AveragedScan, Capture, ScanPoint, SensorRole};
use dual_lidar_calib::segment::segment_scan;
use dual_lidar_calib::sim::{simulate, Realism, SimCapture, SimConfig, Simulation};
use dual_lidar_calib::solve::solve_placement;

fn footprint_sim(seed: u64) -> Simulation {
    let config = SimConfig {
        seed,
        realism: Realism {
            footprint: true,
            ..Realism::default()
        },
        ..SimConfig::paper()
    };
    simulate(&config).unwrap()
}

/// Averaged points, auto-assigned as the pipeline does.
struct Assigned {
    positioning: Vec<ScanPoint>,
    acquisition: Vec<ScanPoint>,
    assignment: dual_lidar_calib::assign::Assignment,
}

fn assign(capture: &Capture, rough: &Isometry3<f64>, params: &AverageParams) -> Assigned {
    let settings = PipelineSettings::default();
    let view = |scan| {
        let points = AveragedScan::from_scan_with(scan, params).points();
        let segments = segment_scan(&points, &settings.segment);
        (points, segments)
    };
    let (pp, ps) = view(&capture.positioning);
    let (ap, as_) = view(&capture.acquisition);
    let auto = auto_assign(&pp, &ps, &ap, &as_, rough, &settings.assign).unwrap();
    Assigned {
        positioning: pp,
        acquisition: ap,
        assignment: auto.assignment,
    }
}

#[test]
fn footprint_mixed_pixels_are_flagged_and_clean_face_beams_kept() {
    for seed in 1..=4 {
        let sim = footprint_sim(seed);
        for c in &sim.captures {
            let p = AveragedScan::from_scan(&c.capture.positioning);
            let a = AveragedScan::from_scan(&c.capture.acquisition);
            // The URG's phantoms at the target's outer edges.
            assert!(a.counts.mixed_pixel >= 2, "seed {seed}: {:?}", a.counts);
            // The LMS flips at them.
            let flips = p.counts.bimodal_dropped + p.counts.bimodal_majority;
            assert!(flips >= 1, "seed {seed}: {:?}", p.counts);
            for (avg, faces, mixed) in [
                (&p, &c.positioning_faces, &c.positioning_mixed),
                (&a, &c.acquisition_faces, &c.acquisition_mixed),
            ] {
                for b in 0..faces.len() {
                    if faces[b].is_some() && !mixed[b] {
                        assert!(
                            avg.status[b].is_used(),
                            "seed {seed} {} beam {b}: {:?}",
                            c.name,
                            avg.status[b]
                        );
                    }
                }
            }
        }
    }
}

/// Largest distance (m) of an assigned averaged point to its true face plane.
fn worst_face_distance(c: &SimCapture, sim: &Simulation, params: &AverageParams) -> f64 {
    let a = assign(&c.capture, &sim.rough, params);
    let target_from_positioning = c.positioning_from_target.inverse();
    let mut worst: f64 = 0.0;
    for role in Role::ALL {
        let (points, sensor_pose) = match role.sensor() {
            SensorRole::Positioning => (&a.positioning, Isometry3::identity()),
            SensorRole::Acquisition => (&a.acquisition, sim.positioning_from_acquisition),
        };
        for p in a.assignment.window(role).select(points) {
            // Target frame: A is the plane y = 0, B x = 0, C z = 0.
            let q = target_from_positioning * (sensor_pose * Point3::new(p.xy.x, p.xy.y, 0.0));
            let d = match role {
                Role::HA | Role::LA => q.y,
                Role::HB | Role::LB => q.x,
                Role::LC => q.z,
            };
            worst = worst.max(d.abs());
        }
    }
    worst
}

#[test]
fn no_phantom_point_enters_a_face() {
    for seed in 1..=4 {
        let sim = footprint_sim(seed);
        for c in &sim.captures {
            let d = worst_face_distance(c, &sim, &AverageParams::default());
            // Phantoms at the edges sit 10 cm and more off; mixed pixels at
            // the concave creases (no range jump) up to about 3 cm.
            assert!(d < 0.04, "seed {seed} {}: {d}", c.name);
        }
    }
    let sim = simulate(&SimConfig::paper()).unwrap();
    for c in &sim.captures {
        let d = worst_face_distance(c, &sim, &AverageParams::default());
        assert!(d < 0.015, "{}: {d}", c.name);
    }
}

/// The closed form of one capture, leaving `trim[sensor]` beams out at
/// each end of every face window.
fn solve_trimmed(c: &Capture, rough: &Isometry3<f64>, trim: [usize; 2]) -> Option<Isometry3<f64>> {
    let settings = PipelineSettings::default();
    let a = assign(c, rough, &AverageParams::default());
    let keep = |points: &[ScanPoint], sensor: SensorRole, k: usize| -> Vec<ScanPoint> {
        let mut out: Vec<ScanPoint> = Vec::new();
        for role in Role::ALL.into_iter().filter(|r| r.sensor() == sensor) {
            let sel = a.assignment.window(role).select(points);
            if sel.len() > 2 * k {
                out.extend(sel[k..sel.len() - k].iter().map(|p| **p));
            }
        }
        out.sort_by_key(|p| p.beam);
        out
    };
    let pp = keep(&a.positioning, SensorRole::Positioning, trim[0]);
    let ap = keep(&a.acquisition, SensorRole::Acquisition, trim[1]);
    let faces = face_points_from_assignment(&pp, &ap, &a.assignment);
    Some(
        solve_placement(&faces, rough, &settings.solve)
            .ok()?
            .positioning_from_acquisition,
    )
}

/// Evidence for the wiring (run with `--ignored --nocapture`): at the
/// concave creases no range jump shows, so the mixed pixels there stay in
/// the faces and bias the closed form; leaving half a footprint
/// (`AveragedScan::footprint_beams().div_ceil(2)`: 1 LMS beam, 2 URG beams)
/// out at each face end removes most of it. Measured (24 captures):
/// x 9.15 → 4.79 mm, pitch 7.96 → 4.18 mrad; dropping exactly the
/// simulator's mixed beams gives 4.37 mm, 3.95 mrad.
#[test]
#[ignore]
fn half_a_footprint_trimmed_at_the_face_ends_removes_the_crease_bias() {
    let mut rmse = Vec::new();
    for trim in [[0, 0], [1, 2], [2, 4]] {
        let mut sq = [0.0f64; 5];
        let mut n = 0;
        for seed in 1..=8 {
            let sim = footprint_sim(seed);
            let truth = sim.positioning_from_acquisition;
            for c in &sim.captures {
                if let Some(pose) = solve_trimmed(&c.capture, &sim.rough, trim) {
                    let (r, p, y) = (truth.inverse() * pose).rotation.euler_angles();
                    let t = pose.translation.vector - truth.translation.vector;
                    for (s, e) in sq.iter_mut().zip([t.x, t.y, r, p, y]) {
                        *s += e * e;
                    }
                    n += 1;
                }
            }
        }
        let r: Vec<f64> = sq.iter().map(|s| 1e3 * (s / n as f64).sqrt()).collect();
        eprintln!("trim {trim:?}, {n} captures: RMSE x {:.2} mm, y {:.2} mm, roll {:.2}, pitch {:.2}, yaw {:.2} mrad", r[0], r[1], r[2], r[3], r[4]);
        rmse.push(r);
    }
    assert!(rmse[1][0] < 0.7 * rmse[0][0] && rmse[1][3] < 0.7 * rmse[0][3]);
}

/// With noise growing with the incidence angle, each beam's own spread
/// (shrunk toward the lidar's fitted model, `beam_sigma_m`) tracks the
/// beam's true noise better than the one sigma per lidar does.
#[test]
fn per_beam_sigma_tracks_incidence_dependent_noise() {
    let config = SimConfig {
        seed: 5,
        realism: Realism {
            incidence_noise: true,
            ..Realism::default()
        },
        ..SimConfig::paper()
    };
    let sim = simulate(&config).unwrap();
    let (mut own, mut lidar, mut n) = (0.0, 0.0, 0);
    for c in &sim.captures {
        for (scan, sigma) in [
            (&c.capture.positioning, &c.positioning_sigma_m),
            (&c.capture.acquisition, &c.acquisition_sigma_m),
        ] {
            let avg = AveragedScan::from_scan(scan);
            let model = avg.noise.unwrap();
            for (b, &truth) in sigma.iter().enumerate() {
                let Some(s) = avg.beam_sigma_m(b, 0.001) else {
                    continue;
                };
                let r = avg.mean_ranges_m[b];
                own += (s / truth).ln().powi(2);
                lidar += (model.sigma_at(r) / truth).ln().powi(2);
                n += 1;
            }
        }
    }
    let (own, lidar) = ((own / n as f64).sqrt(), (lidar / n as f64).sqrt());
    eprintln!(
        "RMS log error of the per-beam sigma: own {own:.3}, lidar model {lidar:.3} ({n} beams)"
    );
    assert!(own < 0.7 * lidar, "own {own}, lidar {lidar}");
    assert!(own < 0.25, "{own}");
}
