//! The uncertainty budget of the joint refinement, as metrologists report it
//! (GUM, JCGM 100:2008): the statistical (type A) covariance from the range
//! noise, plus each systematic (type B) source the solve holds fixed — a
//! lidar's range offset, the positioning lidar's level, the target's face
//! angles, a held z — propagated to the extrinsic through the sensitivity of
//! the estimate to it, `∂θ̂/∂b = (J_θᵀJ_θ)⁻¹ J_θᵀ J_b` (first order, the
//! refinement's own Jacobian at its solution), times its prior sigma.
//! Sources are independent; each one's covariance `S Σ_b Sᵀ` keeps the
//! correlations between axes, and the total is their sum.

use nalgebra::{DMatrix, Matrix6};

use super::model::State;
use super::problem::{Problem, Slot};
use crate::scan::SensorRole;

/// What a budget line stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BudgetSource {
    /// The range noise of both lidars (statistical, type A).
    RangeNoise,
    /// A lidar's constant range offset, held at its value (type B).
    RangeOffset(SensorRole),
    /// The positioning lidar's roll and pitch against the targets' vertical,
    /// assumed zero in level mode (type B).
    Level,
    /// The target's three face angles, assumed square (type B).
    TargetAngles,
    /// The held z of the extrinsic (rough or measured; type B).
    HeldZ,
}

impl BudgetSource {
    /// A short name for tables and the result file.
    pub fn name(self) -> &'static str {
        match self {
            BudgetSource::RangeNoise => "range noise",
            BudgetSource::RangeOffset(SensorRole::Positioning) => "range offset, positioning",
            BudgetSource::RangeOffset(SensorRole::Acquisition) => "range offset, acquisition",
            BudgetSource::Level => "level of the positioning lidar",
            BudgetSource::TargetAngles => "target face angles",
            BudgetSource::HeldZ => "held z",
        }
    }

    /// "A" (statistical) or "B" (systematic, from a prior).
    pub fn gum_type(self) -> &'static str {
        match self {
            BudgetSource::RangeNoise => "A",
            _ => "B",
        }
    }
}

/// The 1-sigma priors of the systematic sources the solve does not estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Priors {
    /// Range offset of `[positioning, acquisition]` (m).
    pub range_offset_sigma_m: [f64; 2],
    /// Roll and pitch of the positioning lidar against the vertical (rad).
    pub level_sigma_rad: f64,
    /// Each of the target's three face angles (rad).
    pub target_angle_sigma_rad: f64,
    /// The held z (m).
    pub z_sigma_m: f64,
}

impl Default for Priors {
    /// Datasheets: LMS111 systematic error ±30 mm, URG-04LX ±30 mm below
    /// 1 m (a rectangular ±30 mm is σ = 30/√3 ≈ 17 mm); a spirit level 0.1°;
    /// a carefully built target 0.1°; z from a tape measure 5 mm.
    fn default() -> Self {
        Priors {
            range_offset_sigma_m: [DATASHEET_OFFSET_SIGMA_M; 2],
            level_sigma_rad: 0.1f64.to_radians(),
            target_angle_sigma_rad: 0.1f64.to_radians(),
            z_sigma_m: 0.005,
        }
    }
}

/// ±30 mm systematic error (LMS111 and URG-04LX datasheets) as a
/// rectangular distribution: σ = 30 mm / √3.
pub const DATASHEET_OFFSET_SIGMA_M: f64 = 0.030 / 1.732_050_807_568_877_2;

/// One source's share of the uncertainty.
#[derive(Debug, Clone, PartialEq)]
pub struct BudgetLine {
    pub source: BudgetSource,
    /// The prior 1-sigma of each of the source's parameters (m or rad);
    /// empty for the statistical line.
    pub prior_sigma: f64,
    /// Its covariance of `[x, y, z, roll, pitch, yaw]`.
    pub covariance: Matrix6<f64>,
    /// The error of the estimate (estimate − truth) when the true value of
    /// each of the source's parameters is +1 prior sigma from what the solve
    /// assumed, `[x, y, z, roll, pitch, yaw]`.
    pub effect_per_sigma: Vec<[f64; 6]>,
    /// The same for the estimated range offsets `[positioning, acquisition]`
    /// (zero where an offset is not estimated).
    pub offset_effect_per_sigma: Vec<[f64; 2]>,
}

impl BudgetLine {
    /// 1-sigma per axis (sqrt of the covariance's diagonal).
    pub fn per_axis(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.covariance[(i, i)].max(0.0).sqrt())
    }
}

/// The whole budget.
#[derive(Debug, Clone, PartialEq)]
pub struct Budget {
    pub lines: Vec<BudgetLine>,
    /// Sum of the lines' covariances.
    pub total_covariance: Matrix6<f64>,
    /// Total 1-sigma of each estimated range offset (statistical plus the
    /// held sources), `None` where not estimated.
    pub offset_total_sigma_m: [Option<f64>; 2],
    /// With the shape held: the face angles the data would pick (one
    /// Gauss–Newton step from the square-target solution), for the
    /// squareness check; `None` when the shape is free.
    pub shape_check: Option<super::ShapeEstimate>,
}

impl Budget {
    /// Combined standard uncertainty per axis (statistical and systematic).
    pub fn total_sigma(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.total_covariance[(i, i)].max(0.0).sqrt())
    }

    /// The line of a source, if present.
    pub fn line(&self, source: BudgetSource) -> Option<&BudgetLine> {
        self.lines.iter().find(|l| l.source == source)
    }

    /// The source with the largest share of an axis, other than the noise.
    pub fn dominant_systematic(&self, axis: usize) -> Option<&BudgetLine> {
        self.lines
            .iter()
            .filter(|l| l.source != BudgetSource::RangeNoise)
            .max_by(|a, b| a.per_axis()[axis].total_cmp(&b.per_axis()[axis]))
    }
}

/// The held sources with their slots and prior, given what the solve freed.
fn held_sources(
    problem: &Problem,
    priors: &Priors,
    level_mode: bool,
) -> Vec<(BudgetSource, Vec<Slot>, f64)> {
    let free = |s: Slot| problem.free.contains(&s);
    let mut out = Vec::new();
    for (k, sensor) in [SensorRole::Positioning, SensorRole::Acquisition]
        .into_iter()
        .enumerate()
    {
        if !free(Slot::RangeOffset(k)) && priors.range_offset_sigma_m[k] > 0.0 {
            out.push((
                BudgetSource::RangeOffset(sensor),
                vec![Slot::RangeOffset(k)],
                priors.range_offset_sigma_m[k],
            ));
        }
    }
    if level_mode && !free(Slot::Tilt(0)) && priors.level_sigma_rad > 0.0 {
        out.push((
            BudgetSource::Level,
            vec![Slot::Tilt(0), Slot::Tilt(1)],
            priors.level_sigma_rad,
        ));
    }
    if !free(Slot::Shape(0)) && priors.target_angle_sigma_rad > 0.0 {
        out.push((
            BudgetSource::TargetAngles,
            (0..3).map(Slot::Shape).collect(),
            priors.target_angle_sigma_rad,
        ));
    }
    if !free(Slot::Extrinsic(2)) && priors.z_sigma_m > 0.0 {
        out.push((
            BudgetSource::HeldZ,
            vec![Slot::Extrinsic(2)],
            priors.z_sigma_m,
        ));
    }
    out
}

/// The budget at the solution `state` of `problem`, with the statistical
/// covariance `statistical` (extrinsic block) and the inlier limit of the
/// covariance. `level_mode` adds the level line (6-DoF estimates the tilt
/// with the target poses).
#[allow(clippy::too_many_arguments)]
pub fn budget(
    problem: &Problem,
    state: &State,
    statistical: &Matrix6<f64>,
    offset_statistical_m: [Option<f64>; 2],
    priors: &Priors,
    level_mode: bool,
    inlier_limit: f64,
    residual_scale: f64,
) -> Budget {
    let mut lines = vec![BudgetLine {
        source: BudgetSource::RangeNoise,
        prior_sigma: 0.0,
        covariance: *statistical,
        effect_per_sigma: Vec::new(),
        offset_effect_per_sigma: Vec::new(),
    }];
    let sources = held_sources(problem, priors, level_mode);
    let n_free = problem.free.len();
    let mut extended = problem.clone();
    for (_, slots, _) in &sources {
        extended.free.extend(slots.iter().copied());
    }
    // The face angles join the extended problem even without a prior, for
    // the squareness check: one normal-equations pass serves both.
    for i in 0..3 {
        if !extended.free.contains(&Slot::Shape(i)) {
            extended.free.push(Slot::Shape(i));
        }
    }
    let normal = extended.normal_equations(state, false, inlier_limit);
    let shape_check = shape_step(&extended, &normal, n_free, residual_scale);
    let h = normal.h;
    let h_ff = h.view((0, 0), (n_free, n_free)).into_owned();
    let inverse = h_ff
        .try_inverse()
        .filter(|m| m.iter().all(|v| v.is_finite()));
    let mut column = n_free;
    for (source, slots, sigma) in sources {
        let cols: Vec<usize> = (column..column + slots.len()).collect();
        column += slots.len();
        let Some(inverse) = &inverse else { continue };
        let h_fb = DMatrix::from_fn(n_free, cols.len(), |r, c| h[(r, cols[c])]);
        // Shift of the free parameters per unit of the held ones.
        let s = inverse * h_fb;
        let mut effects = Vec::with_capacity(slots.len());
        let mut offset_effects = Vec::with_capacity(slots.len());
        for (c, slot) in slots.iter().enumerate() {
            let mut e = [0.0; 6];
            let mut o = [0.0; 2];
            for (k, free) in problem.free.iter().enumerate() {
                match free {
                    Slot::Extrinsic(i) => e[*i] = s[(k, c)] * sigma,
                    Slot::RangeOffset(i) => o[*i] = s[(k, c)] * sigma,
                    _ => {}
                }
            }
            offset_effects.push(o);
            // A held extrinsic axis is off by minus its own error.
            if let Slot::Extrinsic(i) = slot {
                e[*i] = -sigma;
            }
            effects.push(e);
        }
        let mut covariance = Matrix6::zeros();
        for e in &effects {
            for r in 0..6 {
                for c in 0..6 {
                    covariance[(r, c)] += e[r] * e[c];
                }
            }
        }
        lines.push(BudgetLine {
            source,
            prior_sigma: sigma,
            covariance,
            effect_per_sigma: effects,
            offset_effect_per_sigma: offset_effects,
        });
    }
    let total_covariance = lines.iter().map(|l| l.covariance).sum();
    let offset_total_sigma_m = std::array::from_fn(|i| {
        let stat = offset_statistical_m[i]?;
        let systematic: f64 = lines
            .iter()
            .flat_map(|l| l.offset_effect_per_sigma.iter())
            .map(|o| o[i] * o[i])
            .sum();
        Some((stat * stat + systematic).sqrt())
    });
    Budget {
        lines,
        total_covariance,
        offset_total_sigma_m,
        shape_check,
    }
}

/// One Gauss–Newton step of the free parameters and the held face angles
/// from the solution (the other held sources stay held), as the face
/// angles with their 1-sigma; `None` when the shape is already free or the
/// system is singular.
fn shape_step(
    extended: &Problem,
    normal: &super::problem::Normal,
    n_free: usize,
    residual_scale: f64,
) -> Option<super::ShapeEstimate> {
    let shape_cols: Vec<usize> = (0..3)
        .map(|i| extended.free.iter().position(|s| *s == Slot::Shape(i)))
        .collect::<Option<_>>()?;
    if shape_cols.iter().any(|&c| c < n_free) {
        return None;
    }
    let idx: Vec<usize> = (0..n_free).chain(shape_cols.iter().copied()).collect();
    let h = DMatrix::from_fn(idx.len(), idx.len(), |r, c| normal.h[(idx[r], idx[c])]);
    let g = nalgebra::DVector::from_fn(idx.len(), |r, _| normal.g[idx[r]]);
    let inverse = h
        .try_inverse()
        .filter(|m| m.iter().all(|v| v.is_finite()))?;
    let step = -(&inverse * g);
    let shape = [step[n_free], step[n_free + 1], step[n_free + 2]];
    let sigma_rad =
        std::array::from_fn(|i| inverse[(n_free + i, n_free + i)].max(0.0).sqrt() * residual_scale);
    Some(super::ShapeEstimate {
        dihedral_rad: super::TargetShape::from_array(shape).dihedral_angles_rad(),
        sigma_rad,
    })
}
