//! Starting points of the joint refinement.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use super::model::{pose_vector, State};
use crate::geometry::{nearest_rotation, LineFit, Plane};
use crate::pipeline::PlacementAnalysis;
use crate::solve::{closed_form_roots, Line3, PlacementSolution, ZPolicy};
use crate::{Error, Result};

/// Level mode: the extrinsic from the closed form (z per policy), each
/// target at the positioning lidar's edge and yaw, at the height of the
/// acquisition vertex.
pub fn seed_level(
    solutions: &[&PlacementSolution],
    extrinsic: &Isometry3<f64>,
    z: ZPolicy,
) -> Result<State> {
    if solutions.is_empty() {
        return Err(Error::InvalidInput(
            "level refinement needs the closed-form solutions".into(),
        ));
    }
    let mut e = pose_vector(extrinsic);
    if let ZPolicy::Measured(z) = z {
        e[2] = z;
    }
    let seeded = super::isometry(&e);
    let targets = solutions
        .iter()
        .map(|s| {
            let t = &s.positioning_target;
            let vertex = seeded * s.vertex_in_acquisition;
            [
                t.edge_xy_m.x,
                t.edge_xy_m.y,
                vertex.z,
                0.0,
                0.0,
                super::yaw_of(&t.n_b),
            ]
        })
        .collect();
    Ok(State {
        extrinsic: e,
        targets,
        shape: [0.0; 3],
        ..State::default()
    })
}

fn fit(points: &[nalgebra::Point2<f64>], name: &str) -> Result<LineFit> {
    LineFit::fit(points)
        .ok_or_else(|| Error::Rejected(format!("{name} has too few points to seed the refinement")))
}

/// 6-DoF mode: the extrinsic from the rough pose, each target from the
/// acquisition lidar's closed form under it, the root whose faces A and B
/// hold the positioning lidar's lines best.
pub fn seed_full(analyses: &[&PlacementAnalysis], rough: &Isometry3<f64>) -> Result<State> {
    let mut targets = Vec::with_capacity(analyses.len());
    for (j, a) in analyses.iter().enumerate() {
        let f = &a.face_points;
        let line = |pts: &[nalgebra::Point2<f64>], name: &str| -> Result<Line3> {
            let fit = fit(pts, name)?;
            let d = fit.line.direction;
            Ok(Line3 {
                point: rough * Point3::new(fit.line.point.x, fit.line.point.y, 0.0),
                direction: Unit::new_normalize(rough.rotation * Vector3::new(d.x, d.y, 0.0)),
            })
        };
        let lines = [
            line(&f.l_a, "L_A")?,
            line(&f.l_b, "L_B")?,
            line(&f.l_c, "L_C")?,
        ];
        let roots = closed_form_roots(&lines, &Point3::from(rough.translation.vector))?;
        let misfit = |normals: &[Unit<Vector3<f64>>; 3], vertex: &Point3<f64>| {
            let on = |pts: &[nalgebra::Point2<f64>], n: &Unit<Vector3<f64>>| {
                let plane = Plane::through(*n, vertex);
                pts.iter()
                    .map(|p| plane.signed_distance_m(&Point3::new(p.x, p.y, 0.0)).abs())
                    .sum::<f64>()
                    / pts.len().max(1) as f64
            };
            on(&f.h_a, &normals[0]) + on(&f.h_b, &normals[1])
        };
        let best = roots
            .iter()
            .min_by(|x, y| misfit(&x.normals, &x.vertex).total_cmp(&misfit(&y.normals, &y.vertex)))
            .ok_or_else(|| Error::Rejected(format!("placement {}: no closed-form root", j + 1)))?;
        let [n_a, n_b, n_c] = best.normals;
        let m = Matrix3::from_columns(&[n_b.into_inner(), n_a.into_inner(), n_c.into_inner()]);
        let rotation = nearest_rotation(&m);
        let target = Isometry3::from_parts(
            Translation3::from(best.vertex.coords),
            UnitQuaternion::from_rotation_matrix(&rotation),
        );
        targets.push(pose_vector(&target));
    }
    Ok(State {
        extrinsic: pose_vector(rough),
        targets,
        shape: [0.0; 3],
        ..State::default()
    })
}
