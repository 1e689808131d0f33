//! Tests of the beam footprint (`footprint.rs`): thin beams unchanged,
//! mixed pixels averaged between the surfaces or flipping between them.

use nalgebra::{Isometry3, Point3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::*;

fn footprint_only() -> Realism {
    Realism {
        footprint: true,
        ..Realism::default()
    }
}

/// The scene of the paper's first placement, with clutter (the A|B edge
/// closed, as with the footprint on).
fn paper_scene() -> (Scene, Isometry3<f64>) {
    let w = paper_placements()[0].world_from_target();
    (Scene::for_realism(&w, true, &footprint_only()), w)
}

#[test]
fn thin_beams_return_the_cast_ranges() {
    let (scene, _) = paper_scene();
    for model in [SensorModel::lms111(), SensorModel::urg04lx_ug01()] {
        let pose = paper_truth_pose().to_isometry();
        let (ranges, surfaces) = cast_scan(&scene, &model, &pose);
        let cast = cast_sensor(
            &scene,
            &model,
            SensorRole::Acquisition,
            &pose,
            &Realism::default(),
        );
        for (i, beam) in cast.returns.iter().enumerate() {
            assert!(!beam.mixed);
            match beam.echoes.as_slice() {
                [] => assert!(ranges[i].is_nan()),
                [e] => {
                    assert_eq!(e.range_m, ranges[i]);
                    assert_eq!(e.sigma_m, model.sigma_m);
                }
                _ => panic!("a thin beam has one echo"),
            }
            assert_eq!(cast.faces[i], role_of(SensorRole::Acquisition, surfaces[i]));
        }
    }
}

#[test]
fn footprint_grid_is_gaussian_and_centred() {
    let grid = footprint_grid(0.015);
    assert_eq!(grid.len(), SUBRAYS_PER_AXIS * SUBRAYS_PER_AXIS);
    let total: f64 = grid.iter().map(|g| g.2).sum();
    let (ma, mb) = grid
        .iter()
        .fold((0.0, 0.0), |(a, b), g| (a + g.0 * g.2, b + g.1 * g.2));
    assert!(ma.abs() < 1e-15 && mb.abs() < 1e-15);
    assert!(grid.iter().any(|g| g.0 == 0.0 && g.1 == 0.0 && g.2 == 1.0));
    let edge = grid.iter().map(|g| g.0.abs()).fold(0.0, f64::max);
    assert!((edge - FOOTPRINT_SPAN * 0.0075).abs() < 1e-15);
    assert!(total > 1.0);
    assert_eq!(footprint_grid(0.0), vec![(0.0, 0.0, 1.0)]);
}

#[test]
fn mixed_pixels_average_between_or_flip_across_a_range_jump() {
    // The positioning lidar's beams across the target's outer edges see the
    // target and the room behind it.
    let (scene, _) = paper_scene();
    let flip_model = SensorModel::lms111();
    let mut average_model = SensorModel::lms111();
    average_model.mixed_pixel = MixedPixel::Average;
    let id = Isometry3::identity();
    let flip = cast_sensor(
        &scene,
        &flip_model,
        SensorRole::Positioning,
        &id,
        &footprint_only(),
    );
    let average = cast_sensor(
        &scene,
        &average_model,
        SensorRole::Positioning,
        &id,
        &footprint_only(),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let frames = 400;
    let flip_scan = frames_of(
        &flip_model,
        SensorRole::Positioning,
        &flip.returns,
        &footprint_only(),
        frames,
        false,
        &mut rng,
    );
    let mut jumps = 0;
    let mut phantom_mm: f64 = 0.0;
    for (i, (f, a)) in flip.returns.iter().zip(&average.returns).enumerate() {
        assert_eq!(f.mixed, a.mixed);
        let [near, far] = match f.echoes.as_slice() {
            [x, y] if (x.range_m - y.range_m).abs() > 0.5 => {
                if x.range_m < y.range_m {
                    [*x, *y]
                } else {
                    [*y, *x]
                }
            }
            _ => continue,
        };
        jumps += 1;
        assert!(f.mixed);
        // Average: one phantom range, the power-weighted mean, between the surfaces.
        let [mean] = a.echoes.as_slice() else {
            panic!("an averaging beam has one echo")
        };
        let want = near.weight * near.range_m + far.weight * far.range_m;
        assert!((mean.range_m - want).abs() < 1e-9);
        assert!(mean.range_m > near.range_m && mean.range_m < far.range_m);
        phantom_mm =
            phantom_mm.max((mean.range_m - near.range_m).min(far.range_m - mean.range_m) * 1e3);
        // Flip: every frame one of the two surfaces, as often as its weight.
        let hits_near = flip_scan
            .frames
            .iter()
            .filter(|fr| fr.ranges_m[i] == near.range_m)
            .count();
        let hits_far = flip_scan
            .frames
            .iter()
            .filter(|fr| fr.ranges_m[i] == far.range_m)
            .count();
        assert_eq!(hits_near + hits_far, frames, "beam {i}");
        let p = near.weight;
        let sd = (p * (1.0 - p) / frames as f64).sqrt();
        assert!(
            (hits_near as f64 / frames as f64 - p).abs() < 5.0 * sd + 1e-9,
            "beam {i}: {hits_near}/{frames} vs {p}"
        );
    }
    assert!(jumps >= 2, "{jumps} beams straddle a range jump");
    assert!(
        phantom_mm > 100.0,
        "the deepest phantom is {phantom_mm} mm from both surfaces"
    );
    // Some straddling beam really flips (both surfaces seen over the frames).
    let bimodal = flip.returns.iter().enumerate().any(|(i, f)| {
        f.echoes.len() == 2 && {
            let seen: Vec<f64> = flip_scan.frames.iter().map(|fr| fr.ranges_m[i]).collect();
            seen.iter().any(|r| *r == f.echoes[0].range_m)
                && seen.iter().any(|r| *r == f.echoes[1].range_m)
        }
    });
    assert!(bimodal);
}

#[test]
fn averaging_beams_round_off_the_concave_corner() {
    // At the A|B edge the footprint covers both faces: the averaged point
    // lies in front of the face its centre ray hits (a chamfered corner).
    let (scene, w) = paper_scene();
    let mut model = SensorModel::lms111();
    model.mixed_pixel = MixedPixel::Average;
    let cast = cast_sensor(
        &scene,
        &model,
        SensorRole::Positioning,
        &Isometry3::identity(),
        &footprint_only(),
    );
    let target_from_world = w.inverse();
    let mut deepest: f64 = 0.0;
    let mut corner_beams = 0;
    for (i, beam) in cast.returns.iter().enumerate() {
        let (Some(role), true, [echo]) = (cast.faces[i], beam.mixed, beam.echoes.as_slice()) else {
            continue;
        };
        let phi = model.bearing_rad(i);
        let p = target_from_world
            * Point3::new(echo.range_m * phi.cos(), echo.range_m * phi.sin(), 0.0);
        // Only the beams at the vertex (both coordinates within 5 cm).
        if p.x > 0.05 || p.y > 0.05 {
            continue;
        }
        corner_beams += 1;
        let in_front = match role {
            Role::HA => p.y,
            Role::HB => p.x,
            _ => continue,
        };
        assert!(in_front > -1e-4, "beam {i}: {in_front} m behind its face");
        deepest = deepest.max(in_front);
    }
    assert!(corner_beams >= 1, "{corner_beams}");
    assert!(
        deepest > 0.5e-3,
        "deepest {deepest} m over {corner_beams} beams"
    );
}

#[test]
fn a_realistic_capture_is_cheap_to_cast_and_to_draw() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let config = SimConfig {
        frames: 100,
        realism: Realism::realistic(&mut rng),
        target_placements: Some(paper_placements()),
        ..SimConfig::paper()
    };
    let started = std::time::Instant::now();
    let sim = simulate(&config).unwrap();
    let elapsed = started.elapsed();
    // Unoptimised test builds are slower; the release build takes well under a second.
    assert!(elapsed.as_secs_f64() < 20.0, "{elapsed:?}");
    let mixed: usize = sim
        .captures
        .iter()
        .map(|c| {
            c.positioning_mixed
                .iter()
                .chain(&c.acquisition_mixed)
                .filter(|m| **m)
                .count()
        })
        .sum();
    assert!(mixed > 10, "{mixed} mixed pixels");
}
