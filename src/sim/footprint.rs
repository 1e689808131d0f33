//! What each beam returns, cast once per capture: a thin ray, or a cone of
//! sub-rays (the beam footprint) grouped by the surface they hit; then each
//! frame's reported ranges from that, with the range offset and scale, the
//! (incidence-dependent) noise and the 1 mm rounding.
//!
//! The footprint: `SUBRAYS_PER_AXIS`² sub-rays on a square grid spanning
//! ±`FOOTPRINT_SPAN` 1/e² radii of the beam in bearing (in the scan plane)
//! and in elevation (out of it), the 1/e² radius being half the sensor's
//! `beam_divergence_rad`. Each sub-ray's weight is its share of the returned
//! power: the Gaussian beam profile `exp(-2 ρ²/w²)` times `cos θ / r²`
//! (a Lambertian surface at incidence θ and range r). Sub-rays that hit
//! nothing within the range limits return nothing.

use nalgebra::{Isometry3, Point3, Vector3};
use rand::RngExt;
use rand_distr::StandardNormal;

use super::placement::role_of;
use super::raycast::{cast_rect, surface_seen};
use super::realism::{incidence_noise_factor, MixedPixel, Realism};
use super::scene::Scene;
use super::sensor::{round_to_resolution, SensorModel};
use crate::assign::Role;
use crate::scan::{Scan, ScanFrame, SensorRole};

/// Sub-rays per axis of the footprint grid (odd: the centre ray is one).
pub const SUBRAYS_PER_AXIS: usize = 7;
/// Half-width of the footprint grid in 1/e² radii of the beam.
pub const FOOTPRINT_SPAN: f64 = 1.5;

/// One surface seen by a beam.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Echo {
    /// True range (m): the power-weighted mean over the sub-rays on this surface.
    pub range_m: f64,
    /// Share of the beam's returned power (the echoes of a beam sum to 1).
    pub weight: f64,
    /// Per-frame range noise of this echo (m, before rounding).
    pub sigma_m: f64,
}

/// What one beam returns, before offset, noise and rounding.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamReturn {
    /// The echoes a frame draws from (by weight): none for no return, one
    /// for a thin ray or an averaging lidar, one per surface for a flipping
    /// lidar.
    pub echoes: Vec<Echo>,
    /// Whether the footprint covered more than one surface (a mixed pixel).
    pub mixed: bool,
}

impl BeamReturn {
    /// The beam's per-frame noise (weighted over its echoes; NaN for no return).
    pub fn sigma_m(&self) -> f64 {
        if self.echoes.is_empty() {
            return f64::NAN;
        }
        self.echoes.iter().map(|e| e.weight * e.sigma_m).sum()
    }
}

/// One sensor's beams cast once: truth labels (the centre ray's face) and returns.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorCast {
    pub faces: Vec<Option<Role>>,
    pub returns: Vec<BeamReturn>,
}

/// Unit direction in the sensor frame at bearing `phi` and elevation `elevation` (rad).
fn direction(phi: f64, elevation: f64) -> Vector3<f64> {
    if elevation == 0.0 {
        return Vector3::new(phi.cos(), phi.sin(), 0.0);
    }
    let c = elevation.cos();
    Vector3::new(c * phi.cos(), c * phi.sin(), elevation.sin())
}

/// Casts every beam of `model` at `world_from_sensor` once: the centre ray
/// gives the truth label (as `placement::labelled_scan`), and the return
/// is the centre ray's (a thin beam) or, with `realism.footprint`, the
/// footprint's echoes combined per the sensor's `mixed_pixel`.
pub fn cast_sensor(
    scene: &Scene,
    model: &SensorModel,
    sensor: SensorRole,
    world_from_sensor: &Isometry3<f64>,
    realism: &Realism,
) -> SensorCast {
    let origin = world_from_sensor * Point3::origin();
    let mut faces = Vec::with_capacity(model.n_beams);
    let mut returns = Vec::with_capacity(model.n_beams);
    let sigma_of = |cos_incidence: f64| {
        if realism.incidence_noise {
            model.sigma_m * incidence_noise_factor(cos_incidence)
        } else {
            model.sigma_m
        }
    };
    let grid = footprint_grid(model.beam_divergence_rad);
    let mut hits: Vec<(usize, f64, f64, f64)> = Vec::with_capacity(grid.len());
    for i in 0..model.n_beams {
        let phi = model.bearing_rad(i);
        let dir = world_from_sensor * direction(phi, 0.0);
        let centre = cast_rect(scene, &origin, &dir).filter(|(t, _)| model.in_limits(*t));
        faces.push(
            centre.and_then(|(_, k)| role_of(sensor, Some(surface_seen(&scene.rects[k], &dir)))),
        );
        if !realism.footprint || grid.len() == 1 {
            let echoes = centre
                .map(|(t, k)| Echo {
                    range_m: t,
                    weight: 1.0,
                    sigma_m: sigma_of(scene.rects[k].normal.dot(&dir)),
                })
                .into_iter()
                .collect();
            returns.push(BeamReturn {
                echoes,
                mixed: false,
            });
            continue;
        }
        // (rect, weight, weight × range, weight × sigma) per sub-ray hit.
        hits.clear();
        for &(da, db, profile) in &grid {
            let d = world_from_sensor * direction(phi + da, db);
            let Some((t, k)) = cast_rect(scene, &origin, &d) else {
                continue;
            };
            if !model.in_limits(t) {
                continue;
            }
            let cos = scene.rects[k].normal.dot(&d).abs();
            let w = profile * cos / (t * t);
            if w > 0.0 && w.is_finite() {
                hits.push((k, w, w * t, w * sigma_of(cos)));
            }
        }
        returns.push(combine(&mut hits, model.mixed_pixel));
    }
    SensorCast { faces, returns }
}

/// The footprint's echoes from its sub-ray hits `(rect, w, w·r, w·σ)`.
fn combine(hits: &mut [(usize, f64, f64, f64)], mode: MixedPixel) -> BeamReturn {
    let total: f64 = hits.iter().map(|h| h.1).sum();
    if hits.is_empty() || total <= 0.0 {
        return BeamReturn {
            echoes: Vec::new(),
            mixed: false,
        };
    }
    hits.sort_by_key(|h| h.0);
    let mut groups: Vec<Echo> = Vec::new();
    let mut last = usize::MAX;
    for &(k, w, wr, ws) in hits.iter() {
        if k != last {
            groups.push(Echo {
                range_m: 0.0,
                weight: 0.0,
                sigma_m: 0.0,
            });
            last = k;
        }
        if let Some(g) = groups.last_mut() {
            g.range_m += wr;
            g.weight += w;
            g.sigma_m += ws;
        }
    }
    let mixed = groups.len() > 1;
    let echoes = match mode {
        MixedPixel::Average => {
            let (wr, ws) = groups
                .iter()
                .fold((0.0, 0.0), |(a, b), g| (a + g.range_m, b + g.sigma_m));
            vec![Echo {
                range_m: wr / total,
                weight: 1.0,
                sigma_m: ws / total,
            }]
        }
        MixedPixel::Flip => groups
            .iter()
            .map(|g| Echo {
                range_m: g.range_m / g.weight,
                weight: g.weight / total,
                sigma_m: g.sigma_m / g.weight,
            })
            .collect(),
    };
    BeamReturn { echoes, mixed }
}

/// Sub-ray offsets `(bearing, elevation, profile weight)` (rad) of a beam
/// of full divergence `divergence_rad`; only the centre ray for a zero divergence.
pub fn footprint_grid(divergence_rad: f64) -> Vec<(f64, f64, f64)> {
    let w = 0.5 * divergence_rad;
    if w <= 0.0 {
        return vec![(0.0, 0.0, 1.0)];
    }
    let half = (SUBRAYS_PER_AXIS / 2) as f64;
    let step = FOOTPRINT_SPAN * w / half;
    let mut grid = Vec::with_capacity(SUBRAYS_PER_AXIS * SUBRAYS_PER_AXIS);
    for a in 0..SUBRAYS_PER_AXIS {
        for b in 0..SUBRAYS_PER_AXIS {
            let da = (a as f64 - half) * step;
            let db = (b as f64 - half) * step;
            let profile = (-2.0 * (da * da + db * db) / (w * w)).exp();
            grid.push((da, db, profile));
        }
    }
    grid
}

/// The range one frame reports for a beam: an echo drawn by weight (the
/// only one unless the lidar flips), biased by `realism` for `sensor`
/// (0 positioning, 1 acquisition), with Gaussian noise of the echo's sigma
/// and 1 mm rounding when `noise`; NaN for no return or a range outside
/// the limits. Draws one uniform only for a beam with several echoes and
/// one normal only for a noisy return, so a thin-beam, offset-free
/// simulation draws exactly as `SensorModel::measure` does.
pub fn measure_beam<R: rand::Rng + ?Sized>(
    model: &SensorModel,
    beam: &BeamReturn,
    realism: &Realism,
    sensor: usize,
    noise: bool,
    rng: &mut R,
) -> f64 {
    let echo = match beam.echoes.as_slice() {
        [] => return f64::NAN,
        [only] => only,
        several => {
            let u: f64 = rng.random();
            let mut acc = 0.0;
            let mut chosen = &several[several.len() - 1];
            for e in several {
                acc += e.weight;
                if u < acc {
                    chosen = e;
                    break;
                }
            }
            chosen
        }
    };
    if !model.in_limits(echo.range_m) {
        return f64::NAN;
    }
    let r = realism.biased_range_m(sensor, echo.range_m);
    if !model.in_limits(r) {
        return f64::NAN;
    }
    if !noise {
        return r;
    }
    let e: f64 = rng.sample(StandardNormal);
    let noisy = round_to_resolution(r + echo.sigma_m * e);
    if model.in_limits(noisy) {
        noisy
    } else {
        f64::NAN
    }
}

/// `frames` frames of one sensor from its cast returns.
pub fn frames_of<R: rand::Rng + ?Sized>(
    model: &SensorModel,
    sensor: SensorRole,
    returns: &[BeamReturn],
    realism: &Realism,
    frames: usize,
    noise: bool,
    rng: &mut R,
) -> Scan {
    let index = usize::from(sensor == SensorRole::Acquisition);
    let frames = (0..frames)
        .map(|k| ScanFrame {
            stamp_s: Some(k as f64 * model.frame_period_s),
            angle_min_rad: model.angle_min_rad,
            angle_increment_rad: model.angle_increment_rad,
            range_min_m: model.range_min_m,
            range_max_m: model.range_max_m,
            ranges_m: returns
                .iter()
                .map(|b| measure_beam(model, b, realism, index, noise, rng))
                .collect(),
            intensities: None,
            time_increment_s: None,
        })
        .collect();
    Scan {
        sensor: Some(sensor),
        model: Some(model.model.clone()),
        frames,
    }
}
