//! The coplanarity index `f_cop` (paper eq. 13): mean distance of the
//! acquisition lidar's points to the ideal target faces.

use nalgebra::{Isometry3, Point2, Point3};
use serde::{Deserialize, Serialize};

use super::positioning_frame::PositioningTarget;
use crate::geometry::Plane;

/// Mean point-to-face distance (m) per face and over all points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coplanarity {
    #[serde(rename = "A")]
    pub a: f64,
    #[serde(rename = "B")]
    pub b: f64,
    #[serde(rename = "C")]
    pub c: f64,
    pub all: f64,
}

/// The ideal faces `[A, B, C]` in the positioning frame: normals from the
/// positioning lidar, A and B through its vertical edge, C (horizontal)
/// through the acquisition vertex under `positioning_from_acquisition`; and
/// the corner where they meet (the edge at the vertex's height).
pub(crate) fn ideal_planes(
    positioning_from_acquisition: &Isometry3<f64>,
    target: &PositioningTarget,
    vertex_in_acquisition: &Point3<f64>,
) -> ([Plane; 3], Point3<f64>) {
    let vertex = positioning_from_acquisition * vertex_in_acquisition;
    let edge = target.edge_point(vertex.z);
    let planes = [
        Plane::through(target.n_a, &edge),
        Plane::through(target.n_b, &edge),
        Plane::through(target.n_c, &vertex),
    ];
    (planes, edge)
}

/// `f_cop` of the acquisition points `[L_A, L_B, L_C]` (each in the
/// acquisition frame) under `positioning_from_acquisition`. The ideal faces:
/// normals from the positioning lidar, A and B through its vertical edge, C
/// (horizontal) at the height of the acquisition vertex `vertex_in_acquisition`
/// under the same transform.
pub fn coplanarity(
    faces: [&[Point2<f64>]; 3],
    positioning_from_acquisition: &Isometry3<f64>,
    target: &PositioningTarget,
    vertex_in_acquisition: &Point3<f64>,
) -> Coplanarity {
    let (planes, _) = ideal_planes(positioning_from_acquisition, target, vertex_in_acquisition);
    let mut means = [0.0; 3];
    let (mut total, mut count) = (0.0, 0usize);
    for ((points, plane), mean) in faces.iter().zip(planes.iter()).zip(means.iter_mut()) {
        let sum: f64 = points
            .iter()
            .map(|p| {
                let q = positioning_from_acquisition * Point3::new(p.x, p.y, 0.0);
                plane.signed_distance_m(&q).abs()
            })
            .sum();
        *mean = if points.is_empty() {
            f64::NAN
        } else {
            sum / points.len() as f64
        };
        total += sum;
        count += points.len();
    }
    Coplanarity {
        a: means[0],
        b: means[1],
        c: means[2],
        all: if count == 0 {
            f64::NAN
        } else {
            total / count as f64
        },
    }
}
