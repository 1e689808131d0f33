//! Point-to-line Gauss–Newton on SE(2) with a Huber weight and a weak
//! prior toward the motion model's prediction. Directions the scan does not
//! constrain (eigenvalues of the data Hessian far below the largest) are
//! left to the prior alone, so they follow the prediction instead of
//! drifting with the noise of the map's normals.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::map::MapPoint;
use super::se2::{wrap_angle, Se2};

/// What one match needs to know.
#[derive(Debug, Clone, Copy)]
pub struct MatchParams {
    pub max_iterations: usize,
    pub max_correspondence_m: f64,
    pub robust_kernel_m: f64,
    pub range_sigma_m: f64,
    /// 1σ of the prior per scan; `f64::INFINITY` for none.
    pub prior_sigma_m: f64,
    pub prior_sigma_rad: f64,
    pub degeneracy_ratio: f64,
}

/// How a match went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchOutcome {
    pub pose: Se2,
    pub iterations: usize,
    /// Correspondences found within `max_correspondence_m` at the end.
    pub correspondences: usize,
    /// Of these, residuals within `robust_kernel_m`.
    pub inliers: usize,
    pub rms_m: f64,
    /// A unit world direction of translation the scan did not determine.
    pub weak_translation: Option<[f64; 2]>,
    /// The scan did not determine the heading.
    pub weak_rotation: bool,
}

/// The data term's normal equations at one pose.
struct Normal {
    h: Matrix3<f64>,
    g: Vector3<f64>,
    correspondences: usize,
    inliers: usize,
    sum_sq_inliers: f64,
    sum_sq_radius: f64,
}

/// Matches the scan `points` (sensor frame) from `start`, with the prior
/// pulling toward `prior`. `correspond(i, world_point)` gives the line for
/// point `i` (the map's nearest within the correspondence radius).
pub fn match_scan(
    points: &[[f64; 2]],
    start: &Se2,
    prior: &Se2,
    params: &MatchParams,
    correspond: impl Fn(usize, &[f64; 2]) -> Option<MapPoint>,
) -> MatchOutcome {
    let info_t = prior_information(params.prior_sigma_m);
    let info_r = prior_information(params.prior_sigma_rad);
    let mut pose = *start;
    let mut iterations = 0;
    let mut weak = (None, false);
    while iterations < params.max_iterations.max(1) {
        iterations += 1;
        let normal = accumulate(points, &pose, params, &correspond);
        let radius = if normal.correspondences > 0 {
            (normal.sum_sq_radius / normal.correspondences as f64)
                .sqrt()
                .max(0.1)
        } else {
            1.0
        };
        // Scaled coordinates (x, y, L·θ): a turn counts as the displacement
        // it causes at the scan's typical radius.
        let scale = Vector3::new(1.0, 1.0, 1.0 / radius);
        let hs = Matrix3::from_fn(|i, j| normal.h[(i, j)] * scale[i] * scale[j]);
        let gs = normal.g.component_mul(&scale);
        let eigen = SymmetricEigen::new(hs);
        let largest = eigen.eigenvalues.max();
        let (mut h_kept, mut g_kept) = (Matrix3::zeros(), Vector3::zeros());
        weak = (None, false);
        for k in 0..3 {
            let v = eigen.eigenvectors.column(k).into_owned();
            let lambda = eigen.eigenvalues[k];
            if largest > 0.0 && lambda >= params.degeneracy_ratio * largest {
                h_kept += v * v.transpose() * lambda;
                g_kept += v * v.dot(&gs);
            } else if v.x * v.x + v.y * v.y >= 0.5 {
                let n = (v.x * v.x + v.y * v.y).sqrt();
                weak.0 = Some([v.x / n, v.y / n]);
            } else {
                weak.1 = true;
            }
        }
        // The prior, in the same scaled coordinates.
        let d = Vector3::new(
            pose.x - prior.x,
            pose.y - prior.y,
            wrap_angle(pose.theta - prior.theta),
        );
        let hp = Matrix3::from_diagonal(&Vector3::new(info_t, info_t, info_r / (radius * radius)));
        let gp = Vector3::new(info_t * d.x, info_t * d.y, info_r * d.z / radius);
        let mut a = h_kept + hp;
        // A touch of damping keeps a prior-free, degenerate problem solvable.
        let damping = 1e-12 * (a.trace() + largest.max(0.0)) + 1e-300;
        for k in 0..3 {
            a[(k, k)] += damping;
        }
        let rhs = -(g_kept + gp);
        let step = a
            .cholesky()
            .map(|c| c.solve(&rhs))
            .unwrap_or_else(Vector3::zeros);
        let dx = step.component_mul(&scale);
        pose = Se2::new(pose.x + dx.x, pose.y + dx.y, wrap_angle(pose.theta + dx.z));
        if dx.x.hypot(dx.y) < 1e-7 && dx.z.abs() < 1e-8 {
            break;
        }
    }
    // The statistics at the pose returned.
    let normal = accumulate(points, &pose, params, &correspond);
    let rms_m = if normal.inliers > 0 {
        (normal.sum_sq_inliers / normal.inliers as f64).sqrt()
    } else {
        f64::NAN
    };
    MatchOutcome {
        pose,
        iterations,
        correspondences: normal.correspondences,
        inliers: normal.inliers,
        rms_m,
        weak_translation: weak.0,
        weak_rotation: weak.1,
    }
}

fn prior_information(sigma: f64) -> f64 {
    if sigma.is_finite() && sigma > 0.0 {
        1.0 / (sigma * sigma)
    } else {
        0.0
    }
}

/// Correspondences at `pose` and the Huber-weighted normal equations of
/// the point-to-line residuals (in units of the range σ).
fn accumulate(
    points: &[[f64; 2]],
    pose: &Se2,
    params: &MatchParams,
    correspond: &impl Fn(usize, &[f64; 2]) -> Option<MapPoint>,
) -> Normal {
    let (s, c) = pose.theta.sin_cos();
    let info = 1.0 / (params.range_sigma_m * params.range_sigma_m).max(1e-300);
    let k = params.robust_kernel_m;
    let mut out = Normal {
        h: Matrix3::zeros(),
        g: Vector3::zeros(),
        correspondences: 0,
        inliers: 0,
        sum_sq_inliers: 0.0,
        sum_sq_radius: 0.0,
    };
    // Accumulate the six distinct entries in scalars (faster than matrices).
    let (mut h00, mut h01, mut h02, mut h11, mut h12, mut h22) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut g0, mut g1, mut g2) = (0.0, 0.0, 0.0);
    for (i, p) in points.iter().enumerate() {
        let rp = [c * p[0] - s * p[1], s * p[0] + c * p[1]];
        let w = [rp[0] + pose.x, rp[1] + pose.y];
        let Some(m) = correspond(i, &w) else {
            continue;
        };
        let n = m.normal;
        let r = n[0] * (w[0] - m.point[0]) + n[1] * (w[1] - m.point[1]);
        // d r / d θ: the normal against the point turned by 90° about the sensor.
        let j2 = n[1] * rp[0] - n[0] * rp[1];
        let weight = if r.abs() <= k {
            info
        } else {
            info * k / r.abs()
        };
        h00 += weight * n[0] * n[0];
        h01 += weight * n[0] * n[1];
        h02 += weight * n[0] * j2;
        h11 += weight * n[1] * n[1];
        h12 += weight * n[1] * j2;
        h22 += weight * j2 * j2;
        g0 += weight * r * n[0];
        g1 += weight * r * n[1];
        g2 += weight * r * j2;
        out.correspondences += 1;
        out.sum_sq_radius += rp[0] * rp[0] + rp[1] * rp[1];
        if r.abs() <= k {
            out.inliers += 1;
            out.sum_sq_inliers += r * r;
        }
    }
    out.h = Matrix3::new(h00, h01, h02, h01, h11, h12, h02, h12, h22);
    out.g = Vector3::new(g0, g1, g2);
    out
}
