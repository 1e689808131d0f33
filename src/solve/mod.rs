//! The closed-form calibration of Chen et al., made robust: target frame
//! from each lidar, both closed-form roots, compensation, `f_cop`, and the
//! checks that refuse an untrustworthy answer.

mod closed_form;
mod combine;
mod compensation;
mod coplanarity;
mod positioning_frame;
mod residuals;

pub use closed_form::{closed_form_roots, Line3, Root};
pub use combine::{combine_placements, CombinedPose};
pub use compensation::{compensation, rotation_between_frames, ZPolicy};
pub use coplanarity::{coplanarity, Coplanarity};
pub use positioning_frame::{positioning_target, PositioningTarget};
pub use residuals::{
    face_residuals, histogram, points_in_positioning, residual_range_m, FaceResiduals, Histogram,
    IdealFaces,
};

use nalgebra::{Isometry3, Point2, Point3, Unit, Vector3};

use crate::assign::Role;
use crate::geometry::LineFit;
use crate::{Error, Result};

/// The points of each face, each in its own lidar's frame (m).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FacePoints {
    pub h_a: Vec<Point2<f64>>,
    pub h_b: Vec<Point2<f64>>,
    pub l_a: Vec<Point2<f64>>,
    pub l_b: Vec<Point2<f64>>,
    pub l_c: Vec<Point2<f64>>,
}

impl FacePoints {
    pub fn get(&self, role: Role) -> &[Point2<f64>] {
        match role {
            Role::HA => &self.h_a,
            Role::HB => &self.h_b,
            Role::LA => &self.l_a,
            Role::LB => &self.l_b,
            Role::LC => &self.l_c,
        }
    }

    pub fn get_mut(&mut self, role: Role) -> &mut Vec<Point2<f64>> {
        match role {
            Role::HA => &mut self.h_a,
            Role::HB => &mut self.h_b,
            Role::LA => &mut self.l_a,
            Role::LB => &mut self.l_b,
            Role::LC => &mut self.l_c,
        }
    }
}

/// What the solver may accept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveSettings {
    pub z: ZPolicy,
    /// Fewer points on any face is refused.
    pub min_points_per_face: usize,
    /// H_A and H_B must meet within this of 90° (rad).
    pub max_face_angle_error_rad: f64,
    /// A line fit with a larger RMS residual (m) is not a straight face.
    pub max_line_rms_m: f64,
    /// The chosen root's normals must each agree with the positioning
    /// lidar's within this angle (rad).
    pub max_normal_disagreement_rad: f64,
    /// Refuse a result whose rotation differs more from the rough pose (rad).
    pub max_rotation_change_rad: f64,
    /// Refuse a result whose translation differs more from the rough pose (m).
    pub max_translation_change_m: f64,
    /// Use this closed-form root instead of the one that agrees best with
    /// the positioning lidar (the operator's choice; index into the roots).
    pub forced_root: Option<usize>,
}

impl Default for SolveSettings {
    fn default() -> Self {
        SolveSettings {
            z: ZPolicy::Rough,
            min_points_per_face: 10,
            max_face_angle_error_rad: 10f64.to_radians(),
            max_line_rms_m: 0.05,
            max_normal_disagreement_rad: 15f64.to_radians(),
            max_rotation_change_rad: 15f64.to_radians(),
            max_translation_change_m: 0.30,
            forced_root: None,
        }
    }
}

/// A root of the closed form, as reported: its normals in the positioning
/// frame under the rough pose and how well they agree with the positioning lidar's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootReport {
    pub root: Root,
    /// `n'_i · n_i` for A, B, C.
    pub agreement: [f64; 3],
}

/// The calibration from one placement of the target.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacementSolution {
    pub positioning_from_acquisition: Isometry3<f64>,
    pub rough: Isometry3<f64>,
    /// `M_com`, with `positioning_from_acquisition = compensation · rough`.
    pub compensation: Isometry3<f64>,
    pub z_policy: ZPolicy,
    pub roots: Vec<RootReport>,
    pub chosen_root: usize,
    pub positioning_target: PositioningTarget,
    /// Vertex of the acquisition view, in the acquisition frame (chosen root).
    pub vertex_in_acquisition: Point3<f64>,
    pub f_cop_before: Coplanarity,
    pub f_cop_after: Coplanarity,
    /// The line fitted to each role's points (own lidar frame).
    pub lines: [(Role, LineFit); 5],
    pub warnings: Vec<String>,
}

impl PlacementSolution {
    pub fn line(&self, role: Role) -> &LineFit {
        // `lines` holds every role once, in `Role::ALL` order.
        &self.lines[Role::ALL.iter().position(|r| *r == role).unwrap_or(0)].1
    }
}

fn fit_face(points: &FacePoints, role: Role, settings: &SolveSettings) -> Result<LineFit> {
    let pts = points.get(role);
    if pts.len() < settings.min_points_per_face {
        return Err(Error::Rejected(format!(
            "{role} has {} points, at least {} are needed (check the assignment)",
            pts.len(),
            settings.min_points_per_face
        )));
    }
    let fit = LineFit::fit(pts)
        .ok_or_else(|| Error::Rejected(format!("{role}: points do not define a line")))?;
    if fit.rms_m > settings.max_line_rms_m {
        return Err(Error::Rejected(format!(
            "{role}: points are not on one straight face (line RMS {:.1} mm > {:.1} mm; check the assignment)",
            fit.rms_m * 1e3,
            settings.max_line_rms_m * 1e3
        )));
    }
    Ok(fit)
}

/// The line of a 2D fit in the acquisition frame, taken into the positioning frame.
fn line_in_positioning(fit: &LineFit, positioning_from_acquisition: &Isometry3<f64>) -> Line3 {
    let d = fit.line.direction;
    Line3 {
        point: positioning_from_acquisition * Point3::new(fit.line.point.x, fit.line.point.y, 0.0),
        direction: Unit::new_normalize(
            positioning_from_acquisition.rotation * Vector3::new(d.x, d.y, 0.0),
        ),
    }
}

/// Solves one placement: the paper's closed form with robust parametrisation,
/// both roots, root choice by agreement with the positioning lidar under the
/// rough pose, compensation and `f_cop` before and after.
pub fn solve_placement(
    points: &FacePoints,
    rough: &Isometry3<f64>,
    settings: &SolveSettings,
) -> Result<PlacementSolution> {
    let mut fits = Vec::with_capacity(5);
    for role in Role::ALL {
        fits.push((role, fit_face(points, role, settings)?));
    }
    let lines: [(Role, LineFit); 5] = [fits[0], fits[1], fits[2], fits[3], fits[4]];
    let target = positioning_target(&lines[0].1, &lines[1].1, settings.max_face_angle_error_rad)?;
    let acquisition_lines = [
        line_in_positioning(&lines[2].1, rough),
        line_in_positioning(&lines[3].1, rough),
        line_in_positioning(&lines[4].1, rough),
    ];
    let origin = Point3::from(rough.translation.vector);
    let roots = closed_form_roots(&acquisition_lines, &origin)?;
    let p_normals = target.normals();
    let reports: Vec<RootReport> = roots
        .into_iter()
        .map(|root| RootReport {
            agreement: [0, 1, 2].map(|i| root.normals[i].dot(&p_normals[i])),
            root,
        })
        .collect();
    let worst = |r: &RootReport| r.agreement.iter().copied().fold(f64::INFINITY, f64::min);
    let best_root = (0..reports.len())
        .max_by(|&i, &j| worst(&reports[i]).total_cmp(&worst(&reports[j])))
        .unwrap_or(0);
    let chosen_root = match settings.forced_root {
        Some(i) if i < reports.len() => i,
        Some(i) => {
            return Err(Error::InvalidInput(format!(
                "root {} was asked for, the closed form has {} root(s)",
                i + 1,
                reports.len()
            )))
        }
        None => best_root,
    };
    let chosen = &reports[chosen_root];
    let limit = settings.max_normal_disagreement_rad.cos();
    if settings.forced_root.is_none() && worst(chosen) < limit {
        return Err(Error::Rejected(format!(
            "no root of the closed form agrees with the positioning lidar within {:.0}° (best normal off by {:.1}°): the rough pose is far off or the assignment is wrong",
            settings.max_normal_disagreement_rad.to_degrees(),
            worst(chosen).clamp(-1.0, 1.0).acos().to_degrees()
        )));
    }
    let m_com = compensation(
        &chosen.root.normals,
        &chosen.root.vertex,
        &p_normals,
        &target.edge_xy_m,
        rough,
        settings.z,
    );
    let result = m_com * rough;
    let rotation_change = (result.rotation * rough.rotation.inverse()).angle();
    let translation_change = (result.translation.vector - rough.translation.vector).norm();
    if rotation_change > settings.max_rotation_change_rad
        || translation_change > settings.max_translation_change_m
    {
        return Err(Error::Rejected(format!(
            "result is far from the rough pose ({:.1}°, {:.0} mm; limits {:.0}°, {:.0} mm): check the rough pose and the assignment",
            rotation_change.to_degrees(),
            translation_change * 1e3,
            settings.max_rotation_change_rad.to_degrees(),
            settings.max_translation_change_m * 1e3
        )));
    }
    let vertex_in_acquisition = rough.inverse() * chosen.root.vertex;
    let faces = [
        points.l_a.as_slice(),
        points.l_b.as_slice(),
        points.l_c.as_slice(),
    ];
    let f_cop_before = coplanarity(faces, rough, &target, &vertex_in_acquisition);
    let f_cop_after = coplanarity(faces, &result, &target, &vertex_in_acquisition);
    let mut warnings = Vec::new();
    if chosen_root != best_root {
        warnings.push(format!(
            "root {} was chosen by hand; root {} agrees better with the positioning lidar",
            chosen_root + 1,
            best_root + 1
        ));
    }
    if reports.len() == 2 {
        let other = &reports[1 - chosen_root];
        if worst(other) > limit {
            warnings.push(
                "both closed-form roots agree with the positioning lidar: the root choice is ambiguous, check both".into(),
            );
        }
    }
    Ok(PlacementSolution {
        positioning_from_acquisition: result,
        rough: *rough,
        compensation: m_com,
        z_policy: settings.z,
        roots: reports,
        chosen_root,
        positioning_target: target,
        vertex_in_acquisition,
        f_cop_before,
        f_cop_after,
        lines,
        warnings,
    })
}
