//! The result file's uncertainty records: each lidar's range offset, the
//! total (statistical + systematic) 1-sigma and the budget source by source.

use serde::{Deserialize, Serialize};

use super::result_file::{ResultFile, SigmaRecord};
use crate::calibrate::{CalibrationSettings, Check};
use crate::pipeline::PlacementAnalysis;
use crate::refine::{BudgetSource, RefineMode, Refinement};

/// One value per axis `[x, y, z, roll, pitch, yaw]` (m, rad).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct AxesRecord {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
}

impl AxesRecord {
    pub fn new(v: [f64; 6]) -> Self {
        AxesRecord {
            x: v[0],
            y: v[1],
            z: v[2],
            roll: v[3],
            pitch: v[4],
            yaw: v[5],
        }
    }

    pub fn to_array(&self) -> [f64; 6] {
        [self.x, self.y, self.z, self.roll, self.pitch, self.yaw]
    }
}

/// One lidar's range offset (m).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct OffsetRecord {
    /// Estimated value, the given correction, or 0 for a prior.
    pub value: f64,
    /// Its 1-sigma: estimated (statistical), or the prior's.
    pub sigma: f64,
    /// Estimated: statistical plus the held sources of the budget (e.g. the
    /// target's face angles); otherwise the prior's.
    #[serde(default)]
    pub sigma_total: f64,
    /// "estimated", "given" or "prior".
    pub source: String,
}

/// Both lidars' range offsets.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RangeOffsetsRecord {
    pub positioning: OffsetRecord,
    pub acquisition: OffsetRecord,
}

/// One source of the budget.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct BudgetLineRecord {
    pub source: String,
    /// GUM type: "A" (statistical) or "B" (systematic, from a prior).
    #[serde(rename = "type")]
    pub gum_type: String,
    /// The prior 1-sigma of each of its parameters (m or rad); none for type A.
    pub prior_sigma: Option<f64>,
    /// Its 1-sigma contribution per axis (m, rad).
    pub contribution: AxesRecord,
}

/// The budget: its lines and their root sum of squares (correlations kept).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct BudgetRecord {
    pub sources: Vec<BudgetLineRecord>,
    pub total: AxesRecord,
    /// How it was computed.
    pub method: String,
    /// Covariance of [x, y, z, roll, pitch, yaw] of the total (m, rad).
    pub total_covariance: [[f64; 6]; 6],
}

/// The measured per-frame range noise of one lidar (m).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct LidarNoiseRecord {
    /// The noise model `σ(r) = a + b·r` fitted on every used beam's spread, at 1 m and 3 m.
    pub at_1m: Option<f64>,
    pub at_3m: Option<f64>,
    /// The median spread of the target's beams (what the weights fall back to).
    pub target_beams: f64,
}

/// The measured range noise of both lidars (first placement).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct NoiseRecord {
    pub positioning: LidarNoiseRecord,
    pub acquisition: LidarNoiseRecord,
}

/// Adds the uncertainty records of a refinement to its result file.
pub fn with_budget(
    mut result: ResultFile,
    r: &Refinement,
    settings: &CalibrationSettings,
    analyses: &[&PlacementAnalysis],
    loosened: &[Check],
) -> ResultFile {
    let priors = settings.priors();
    let offset = |k: usize| {
        let source = settings.offset_source(k);
        let (value, sigma, sigma_total) = match (source, r.range_offsets_m[k]) {
            ("estimated", Some((v, s))) => (v, s, r.budget.offset_total_sigma_m[k].unwrap_or(s)),
            ("given", _) => {
                let s = priors.range_offset_sigma_m[k];
                (settings.range_offsets_given_m[k].unwrap_or(0.0), s, s)
            }
            _ => (
                0.0,
                priors.range_offset_sigma_m[k],
                priors.range_offset_sigma_m[k],
            ),
        };
        OffsetRecord {
            value,
            sigma,
            sigma_total,
            source: source.to_string(),
        }
    };
    result.range_offset_m = Some(RangeOffsetsRecord {
        positioning: offset(0),
        acquisition: offset(1),
    });
    let total = r.budget.total_sigma();
    let held_z_in_budget = r.budget.line(BudgetSource::HeldZ).is_some();
    result.sigma_total = Some(SigmaRecord {
        x: Some(total[0]),
        y: Some(total[1]),
        z: (r.estimated[2] || held_z_in_budget).then_some(total[2]),
        roll: Some(total[3]),
        pitch: Some(total[4]),
        yaw: Some(total[5]),
    });
    let cov = r.budget.total_covariance;
    result.uncertainty_budget = Some(BudgetRecord {
        sources: r
            .budget
            .lines
            .iter()
            .map(|l| BudgetLineRecord {
                source: l.source.name().to_string(),
                gum_type: l.source.gum_type().to_string(),
                prior_sigma: (l.source != BudgetSource::RangeNoise).then_some(l.prior_sigma),
                contribution: AxesRecord::new(l.per_axis()),
            })
            .collect(),
        total: AxesRecord::new(total),
        method: "GUM first order: each held source's prior 1-sigma through the sensitivity of the refined estimate to it (the refinement's Jacobian at its solution); sources independent, covariances summed (correlations between axes kept)".into(),
        total_covariance: std::array::from_fn(|i| std::array::from_fn(|j| cov[(i, j)])),
    });
    result.parent_frame = Some(match r.mode {
        RefineMode::Level => format!(
            "the positioning lidar, assumed level to ±{:.2}° (1-sigma): in level mode its tilt against the target's vertical cannot be told from the extrinsic and is carried in the budget",
            settings.level_sigma_rad.to_degrees()
        ),
        RefineMode::Full6Dof => "the positioning lidar as it stands (its tilt is absorbed by the tilted target poses)".into(),
    });
    result.checks_loosened = loosened.iter().map(|c| c.name().to_string()).collect();
    if let Some(first) = analyses.first() {
        use crate::refine::sensor_sigma_m;
        use crate::scan::SensorRole;
        let lidar = |sensor: SensorRole| {
            let view = match sensor {
                SensorRole::Positioning => &first.positioning,
                SensorRole::Acquisition => &first.acquisition,
            };
            LidarNoiseRecord {
                at_1m: view.averaged.noise.map(|n| n.sigma_at(1.0)),
                at_3m: view.averaged.noise.map(|n| n.sigma_at(3.0)),
                target_beams: sensor_sigma_m(first, sensor),
            }
        };
        result.measured_noise_m = Some(NoiseRecord {
            positioning: lidar(SensorRole::Positioning),
            acquisition: lidar(SensorRole::Acquisition),
        });
    }
    result
}
