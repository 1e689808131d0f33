//! Tests of the real-rig effects (`realism.rs`, `footprint.rs`): each effect
//! is there, and off by default.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::refine::{predicted_range, Face as RefineFace, TargetShape};

fn paper_fixed(realism: Realism, noise: bool, frames: usize) -> SimConfig {
    SimConfig {
        noise,
        frames,
        target_placements: Some(paper_placements()),
        realism,
        ..SimConfig::paper()
    }
}

fn refine_face(role: Role) -> RefineFace {
    match role {
        Role::HA | Role::LA => RefineFace::A,
        Role::HB | Role::LB => RefineFace::B,
        Role::LC => RefineFace::C,
    }
}

#[test]
fn default_realism_is_off_and_draws_stay_in_their_limits() {
    assert!(Realism::default().is_off());
    assert!(SimConfig::paper().realism.is_off());
    let limits = RealismLimits {
        range_offset_m: 0.020,
        positioning_tilt_rad: 0.5_f64.to_radians(),
        ..RealismLimits::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let r = Realism::draw(&mut rng, &limits);
        r.validate().unwrap();
        assert!(r.range_offset_m.iter().all(|o| o.abs() <= 0.020));
        assert_eq!(r.range_scale, [0.0; 2]);
        let tilt = r.positioning_tilt_rad[0].hypot(r.positioning_tilt_rad[1]);
        assert!((tilt - limits.positioning_tilt_rad).abs() < 1e-12);
        for e in r.face_angle_error_rad {
            assert!((e.abs() - 0.1_f64.to_radians()).abs() < 1e-15);
        }
        assert!(r.footprint && r.incidence_noise);
    }
    assert_eq!(Realism::for_seed(5, &limits), Realism::for_seed(5, &limits));
    assert_ne!(Realism::for_seed(5, &limits), Realism::for_seed(6, &limits));
    let bad = Realism {
        range_offset_m: [f64::NAN, 0.0],
        ..Realism::default()
    };
    assert!(simulate(&paper_fixed(bad, false, 1)).is_err());
}

#[test]
fn range_offset_and_scale_shift_every_return() {
    let ideal = simulate(&paper_fixed(Realism::default(), false, 1)).unwrap();
    let realism = Realism {
        range_offset_m: [0.010, -0.007],
        range_scale: [0.0, 0.002],
        ..Realism::default()
    };
    let biased = simulate(&paper_fixed(realism, false, 1)).unwrap();
    let mut checked = 0;
    for (a, b) in ideal.captures.iter().zip(&biased.captures) {
        for (s, (sa, sb)) in [
            (&a.capture.positioning, &b.capture.positioning),
            (&a.capture.acquisition, &b.capture.acquisition),
        ]
        .into_iter()
        .enumerate()
        {
            for (ra, rb) in sa.frames[0].ranges_m.iter().zip(&sb.frames[0].ranges_m) {
                if ra.is_finite() && rb.is_finite() {
                    let want = ra * (1.0 + realism.range_scale[s]) + realism.range_offset_m[s];
                    assert!((rb - want).abs() < 1e-12, "{rb} vs {want}");
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 3000);
    // Noisy: the mean range of the face-B beams shifts by the offset.
    let frames = 60;
    let only_offset = Realism {
        range_offset_m: [0.010, -0.007],
        ..Realism::default()
    };
    let noisy = simulate(&paper_fixed(only_offset, true, frames)).unwrap();
    let cap = (&ideal.captures[0], &noisy.captures[0]);
    for (sensor, role, exact, scan) in [
        (
            0,
            Role::HB,
            &cap.0.capture.positioning,
            &cap.1.capture.positioning,
        ),
        (
            1,
            Role::LB,
            &cap.0.capture.acquisition,
            &cap.1.capture.acquisition,
        ),
    ] {
        let labels = if sensor == 0 {
            &cap.1.positioning_faces
        } else {
            &cap.1.acquisition_faces
        };
        let (mut sum, mut n) = (0.0, 0usize);
        for frame in &scan.frames {
            for (i, l) in labels.iter().enumerate() {
                if *l == Some(role) && frame.ranges_m[i].is_finite() {
                    sum += frame.ranges_m[i] - exact.frames[0].ranges_m[i];
                    n += 1;
                }
            }
        }
        let mean = sum / n as f64;
        let sigma = if sensor == 0 { 0.012 } else { 0.010 };
        let tolerance = 4.0 * sigma / (n as f64).sqrt() + 1e-4;
        assert!(
            (mean - only_offset.range_offset_m[sensor]).abs() < tolerance,
            "{role}: mean shift {mean} over {n} ranges"
        );
    }
}

/// A scene of one wall rectangle 2 m ahead of the origin, turned by
/// `turn_rad` about the vertical (its normal makes that angle with x).
fn wall_scene(turn_rad: f64) -> Scene {
    let normal = Vector3::new(-turn_rad.cos(), -turn_rad.sin(), 0.0);
    let along = Vector3::z().cross(&normal);
    let centre = Point3::new(2.0, 0.0, 0.0);
    let rect = Rect::from_corner(
        centre - 0.5 * along - 0.5 * Vector3::z(),
        along,
        Vector3::z(),
        Surface::Clutter,
    );
    assert!(rect.normal.dot(&normal) > 0.999);
    Scene {
        rects: vec![rect],
        boxes: vec![],
    }
}

#[test]
fn noise_grows_with_the_incidence_angle() {
    let lms = SensorModel::lms111();
    let centre_beam = 270;
    assert!(lms.bearing_rad(centre_beam).abs() < 1e-12);
    let realism = Realism {
        incidence_noise: true,
        ..Realism::default()
    };
    let mut stds = Vec::new();
    for turn_deg in [0.0_f64, 70.0] {
        let scene = wall_scene(turn_deg.to_radians());
        let cast = cast_sensor(
            &scene,
            &lms,
            SensorRole::Positioning,
            &Isometry3::identity(),
            &realism,
        );
        let beam = &cast.returns[centre_beam];
        let factor = incidence_noise_factor(turn_deg.to_radians().cos());
        assert!((beam.sigma_m() - lms.sigma_m * factor).abs() < 1e-12);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let scan = frames_of(
            &lms,
            SensorRole::Positioning,
            &cast.returns,
            &realism,
            2000,
            true,
            &mut rng,
        );
        let ranges: Vec<f64> = scan
            .frames
            .iter()
            .map(|f| f.ranges_m[centre_beam])
            .collect();
        let mean = ranges.iter().sum::<f64>() / ranges.len() as f64;
        let var = ranges.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / ranges.len() as f64;
        stds.push(var.sqrt());
        assert!(
            (var.sqrt() / (lms.sigma_m * factor) - 1.0).abs() < 0.08,
            "{turn_deg} deg: std {} vs {}",
            var.sqrt(),
            lms.sigma_m * factor
        );
    }
    assert!(stds[1] > 2.5 * stds[0], "{stds:?}");
    // Off: the same sigma at any incidence.
    let scene = wall_scene(70f64.to_radians());
    let cast = cast_sensor(
        &scene,
        &lms,
        SensorRole::Positioning,
        &Isometry3::identity(),
        &Realism::default(),
    );
    assert_eq!(cast.returns[centre_beam].sigma_m(), lms.sigma_m);
}

/// Unit normal of the plane through `points` (total least squares).
fn plane_normal(points: &[Point3<f64>]) -> Vector3<f64> {
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut scatter = Matrix3::zeros();
    for p in points {
        let d = p.coords - mean;
        scatter += d * d.transpose();
    }
    let eig = scatter.symmetric_eigen();
    let k = eig.eigenvalues.imin();
    eig.eigenvectors.column(k).into_owned()
}

#[test]
fn face_angle_errors_change_the_measured_dihedral_angles() {
    let errors = [0.004, -0.003, 0.002];
    let scene = Scene::with_shape(&Isometry3::identity(), false, &errors);
    let square = Scene::new(&Isometry3::identity(), false);
    // Rays from a point inside the corner at a grid of directions.
    let origin = Point3::new(1.5, 1.5, 0.8);
    let measure = |scene: &Scene| -> [f64; 3] {
        let mut points: [Vec<Point3<f64>>; 3] = Default::default();
        for a in 0..40 {
            for b in 0..40 {
                let target = Point3::new(0.05 + 0.028 * a as f64, 0.05 + 0.028 * b as f64, 0.0);
                for aim in [
                    target,
                    Point3::new(target.x, 0.0, target.y * 0.8),
                    Point3::new(0.0, target.x, target.y * 0.8),
                ] {
                    let dir = (aim - origin).normalize();
                    if let Some(hit) = cast(scene, &origin, &dir) {
                        if let Surface::Target(face) = hit.surface {
                            let k = match face {
                                Face::A => 0,
                                Face::B => 1,
                                Face::C => 2,
                            };
                            points[k].push(origin + hit.range_m * dir);
                        }
                    }
                }
            }
        }
        let n: Vec<Vector3<f64>> = points
            .iter()
            .map(|p| {
                assert!(p.len() > 300, "{}", p.len());
                plane_normal(p)
            })
            .collect();
        // Orient toward the inside of the corner (the normals' reference).
        let toward = |v: Vector3<f64>, reference: Vector3<f64>| {
            if v.dot(&reference) < 0.0 {
                -v
            } else {
                v
            }
        };
        let (na, nb, nc) = (
            toward(n[0], Vector3::y()),
            toward(n[1], Vector3::x()),
            toward(n[2], Vector3::z()),
        );
        let dihedral = |u: &Vector3<f64>, v: &Vector3<f64>| (-u.dot(v)).clamp(-1.0, 1.0).acos();
        [dihedral(&na, &nb), dihedral(&na, &nc), dihedral(&nb, &nc)]
    };
    let want = TargetShape::from_array(errors).dihedral_angles_rad();
    let got = measure(&scene);
    let right = measure(&square);
    for k in 0..3 {
        assert!(
            (got[k] - want[k]).abs() < 1e-9,
            "{k}: {} vs {}",
            got[k],
            want[k]
        );
        assert!((right[k] - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        // Off square by the requested amount (first order).
        let requested = errors[[0, 1, 2][k]].abs();
        let off = (got[k] - std::f64::consts::FRAC_PI_2).abs();
        assert!((off - requested).abs() < 2e-5, "{k}: {off} vs {requested}");
    }
}

#[test]
fn tilted_positioning_and_bent_target_match_the_refinement_model() {
    // Without footprint and offsets, every labelled noise-free range is
    // the model's prediction in P's real frame with the true shape.
    let realism = Realism {
        positioning_tilt_rad: [0.4_f64.to_radians(), -0.3_f64.to_radians()],
        face_angle_error_rad: [0.003, -0.002, 0.0025],
        ..Realism::default()
    };
    let sim = simulate(&paper_fixed(realism, false, 1)).unwrap();
    assert!((sim.world_from_positioning.rotation.angle() - 0.5_f64.to_radians()).abs() < 1e-4);
    let normals = realism.target_shape().normals();
    let mut checked = 0;
    for cap in &sim.captures {
        let d =
            cap.world_from_target.to_homogeneous() - cap.positioning_from_target.to_homogeneous();
        assert!(d.norm() > 1e-3, "P's tilt must show in the target pose");
        for (scan, labels, pose) in [
            (
                &cap.capture.positioning,
                &cap.positioning_faces,
                Isometry3::identity(),
            ),
            (
                &cap.capture.acquisition,
                &cap.acquisition_faces,
                sim.positioning_from_acquisition,
            ),
        ] {
            let frame = &scan.frames[0];
            for (i, l) in labels.iter().enumerate() {
                let Some(role) = l else { continue };
                let r = predicted_range(
                    &pose,
                    &cap.positioning_from_target,
                    &normals,
                    refine_face(*role),
                    frame.bearing_rad(i),
                )
                .unwrap();
                assert!(
                    (r - frame.ranges_m[i]).abs() < 1e-9,
                    "{role} {i}: {r} vs {}",
                    frame.ranges_m[i]
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 400, "{checked}");
}

#[test]
fn a_tilted_positioning_lidar_sees_the_floor_and_slanted_faces() {
    let world_points = |sim: &Simulation, cap: &SimCapture| -> Vec<(Option<Role>, Point3<f64>)> {
        let frame = &cap.capture.positioning.frames[0];
        (0..frame.ranges_m.len())
            .filter_map(|i| {
                let r = frame.valid_range_m(i)?;
                let phi = frame.bearing_rad(i);
                let p = sim.world_from_positioning * Point3::new(r * phi.cos(), r * phi.sin(), 0.0);
                Some((cap.positioning_faces[i], p))
            })
            .collect()
    };
    let on_floor = |pts: &[(Option<Role>, Point3<f64>)]| {
        pts.iter()
            .filter(|(_, p)| (p.z + POSITIONING_HEIGHT_M).abs() < 1e-6)
            .count()
    };
    let level = simulate(&paper_fixed(Realism::default(), false, 1)).unwrap();
    assert_eq!(on_floor(&world_points(&level, &level.captures[0])), 0);
    // Pitched 6° down: the beams ahead reach the floor 3.3 m out, short of the far wall.
    let pitched = Realism {
        positioning_tilt_rad: [0.0, 6f64.to_radians()],
        ..Realism::default()
    };
    let sim = simulate(&paper_fixed(pitched, false, 1)).unwrap();
    let pts = world_points(&sim, &sim.captures[0]);
    assert!(on_floor(&pts) > 20, "{}", on_floor(&pts));
    // Rolled 0.5°: the cut through the vertical faces climbs along y.
    let roll = 0.5_f64.to_radians();
    let rolled = Realism {
        positioning_tilt_rad: [roll, 0.0],
        ..Realism::default()
    };
    let sim = simulate(&paper_fixed(rolled, false, 1)).unwrap();
    let pts = world_points(&sim, &sim.captures[0]);
    let face: Vec<&Point3<f64>> = pts
        .iter()
        .filter(|(l, _)| matches!(l, Some(Role::HA | Role::HB)))
        .map(|(_, p)| p)
        .collect();
    assert!(face.len() > 80);
    for p in face {
        // Rx(roll) takes P's (x, y, 0) to (x, y cos roll, y sin roll).
        assert!((p.z - p.y * roll.tan()).abs() < 1e-9, "{p}");
    }
}
