//! Observations from prepared captures: each assigned averaged beam with
//! the standard deviation of its mean.

use super::model::{Face, Observation};
use crate::assign::Role;
use crate::pipeline::PlacementAnalysis;
use crate::scan::{ScanPoint, SensorRole};

/// Per-frame range noise assumed when a capture has a single frame (m).
pub const DEFAULT_POSITIONING_SIGMA_M: f64 = 0.012;
/// Per-frame range noise assumed when a capture has a single frame (m).
pub const DEFAULT_ACQUISITION_SIGMA_M: f64 = 0.010;

fn face_of(role: Role) -> Face {
    match role {
        Role::HA | Role::LA => Face::A,
        Role::HB | Role::LB => Face::B,
        Role::LC => Face::C,
    }
}

/// The per-frame noise of one lidar in one capture: estimated from the
/// spread of the assigned beams over the frames, else the default.
pub fn sensor_sigma_m(analysis: &PlacementAnalysis, sensor: SensorRole) -> f64 {
    let (view, default) = match sensor {
        SensorRole::Positioning => (&analysis.positioning, DEFAULT_POSITIONING_SIGMA_M),
        SensorRole::Acquisition => (&analysis.acquisition, DEFAULT_ACQUISITION_SIGMA_M),
    };
    let beams: Vec<usize> = Role::ALL
        .into_iter()
        .filter(|r| r.sensor() == sensor)
        .flat_map(|r| analysis.assignment.window(r).select(&view.points))
        .map(|p| p.beam)
        .collect();
    // Rounding to 1 mm adds 1/12 mm² of variance: harmless, kept.
    view.averaged
        .range_sigma_m(beams)
        .filter(|s| s.is_finite() && *s > 1e-5)
        .unwrap_or(default)
}

/// Every assigned beam of one placement as an observation.
pub fn observations(analysis: &PlacementAnalysis, placement: usize) -> Vec<Observation> {
    let mut out = Vec::new();
    for sensor in [SensorRole::Positioning, SensorRole::Acquisition] {
        let sigma = sensor_sigma_m(analysis, sensor);
        let points: &[ScanPoint] = match sensor {
            SensorRole::Positioning => &analysis.positioning.points,
            SensorRole::Acquisition => &analysis.acquisition.points,
        };
        for role in Role::ALL.into_iter().filter(|r| r.sensor() == sensor) {
            for p in analysis.assignment.window(role).select(points) {
                out.push(Observation {
                    placement,
                    sensor,
                    face: face_of(role),
                    bearing_rad: p.bearing_rad,
                    range_m: p.range_m,
                    sigma_m: sigma / f64::from(p.samples.max(1)).sqrt(),
                });
            }
        }
    }
    out
}
