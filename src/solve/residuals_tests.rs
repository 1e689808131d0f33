use super::*;
use crate::pipeline::{solve_capture, PipelineSettings};
use crate::sim::{simulate, SimConfig};
use crate::solve::coplanarity;

fn solved(
    noise: bool,
) -> (
    crate::pipeline::PlacementAnalysis,
    crate::solve::PlacementSolution,
) {
    let config = SimConfig {
        frames: 3,
        placements: 1,
        noise,
        ..SimConfig::paper()
    };
    let sim = simulate(&config).unwrap();
    let mut settings = PipelineSettings::default();
    settings.solve.z =
        crate::solve::ZPolicy::Measured(sim.positioning_from_acquisition.translation.vector.z);
    solve_capture(&sim.captures[0].capture, None, &sim.rough, &settings).unwrap()
}

#[test]
fn mean_absolute_residuals_are_f_cop() {
    let (analysis, s) = solved(true);
    let f = &analysis.face_points;
    let faces: [&[Point2<f64>]; 3] = [&f.l_a, &f.l_b, &f.l_c];
    for (transform, expected) in [
        (s.rough, s.f_cop_before),
        (s.positioning_from_acquisition, s.f_cop_after),
    ] {
        let r = face_residuals(
            faces,
            &transform,
            &s.positioning_target,
            &s.vertex_in_acquisition,
        );
        assert_eq!(r.a.len(), f.l_a.len());
        assert_eq!(r.c.len(), f.l_c.len());
        let m = r.mean_abs();
        let c = coplanarity(
            faces,
            &transform,
            &s.positioning_target,
            &s.vertex_in_acquisition,
        );
        for (got, want) in m.iter().zip([c.a, c.b, c.c, c.all]) {
            assert!((got - want).abs() < 1e-12, "{m:?} vs {c:?}");
        }
        assert_eq!(expected, c);
    }
    // Signed: before calibration the points of some face lie on both sides or off to one.
    let before = face_residuals(
        faces,
        &s.rough,
        &s.positioning_target,
        &s.vertex_in_acquisition,
    );
    assert!(
        before.a.iter().any(|d| d.abs() > 0.005),
        "the rough pose is visibly off"
    );
}

#[test]
fn noise_free_points_lie_on_the_ideal_faces_after_calibration() {
    let (analysis, s) = solved(false);
    let f = &analysis.face_points;
    let faces: [&[Point2<f64>]; 3] = [&f.l_a, &f.l_b, &f.l_c];
    let after = face_residuals(
        faces,
        &s.positioning_from_acquisition,
        &s.positioning_target,
        &s.vertex_in_acquisition,
    );
    for face in after.faces() {
        assert!(face.iter().all(|d| d.abs() < 1e-6), "{face:?}");
    }
}

#[test]
fn outlines_lie_on_their_faces_and_cover_the_points() {
    let (analysis, s) = solved(true);
    let m = s.positioning_from_acquisition;
    let ideal = IdealFaces::new(&m, &s.positioning_target, &s.vertex_in_acquisition);
    for plane in &ideal.planes {
        assert!(plane.signed_distance_m(&ideal.corner).abs() < 1e-9);
    }
    let f = &analysis.face_points;
    let points = points_in_positioning([&f.l_a, &f.l_b, &f.l_c], &m);
    for (face, face_points) in points.iter().enumerate() {
        let [e1, e2] = ideal.edges(face);
        assert!(e1.dot(&ideal.planes[face].normal).abs() < 1e-9);
        assert!(e2.dot(&ideal.planes[face].normal).abs() < 1e-9);
        // Each edge runs along another face, on the front side of the third.
        let others: Vec<usize> = (0..3).filter(|&f| f != face).collect();
        let on_other = |e: &Unit<Vector3<f64>>| {
            others
                .iter()
                .filter(|&&o| e.dot(&ideal.planes[o].normal).abs() < 1e-6)
                .count()
        };
        assert_eq!(on_other(&e1) + on_other(&e2), 2, "face {face}");
        let size = ideal.extent_m(face, face_points);
        assert!(size > 0.2 && size < 2.0, "face {face}: {size}");
        let outline = ideal.outline(face, size);
        for q in outline {
            assert!(ideal.planes[face].signed_distance_m(&q).abs() < 1e-9);
        }
        // The points project inside the outline (within noise).
        for p in face_points {
            let d = p - ideal.corner;
            let (u, v) = (d.dot(&e1), d.dot(&e2));
            assert!(
                u > -0.05 && v > -0.05 && u <= size + 1e-9 && v <= size + 1e-9,
                "face {face}: {u} {v}"
            );
        }
    }
    // C is horizontal: its edges are horizontal, A's and B's shared edge vertical.
    let [c1, c2] = ideal.edges(2);
    assert!(c1.z.abs() < 1e-9 && c2.z.abs() < 1e-9);
    assert!(ideal.edges(0)[1].z > 0.999);
}

#[test]
fn histograms_count_every_value_once() {
    let values = [-0.004, -0.0015, 0.0004, 0.0005, 0.0029, 0.0104, f64::NAN];
    let h = histogram(&values, -0.003, 0.003, 6);
    assert_eq!(h.counts, vec![0, 1, 0, 2, 0, 1]);
    assert_eq!(h.outside, 3);
    assert_eq!(h.counts.iter().sum::<usize>() + h.outside, values.len());
    assert!((h.center(0) + 0.0025).abs() < 1e-12);
    assert_eq!(histogram(&[], 0.0, 0.0, 0).counts, vec![0]);
    assert!((residual_range_m(&[&values[..6]]) - 0.011).abs() < 1e-12);
    assert!((residual_range_m(&[&[0.00012], &[-0.0021]]) - 0.003).abs() < 1e-12);
    assert_eq!(residual_range_m(&[]), 1e-3);
}
