//! The large planes of a reconstruction (floor, walls, a cube's faces),
//! grown from the quality voxels, each with its thickness (RMS distance of
//! its points to the fitted plane) and the separation between its passes:
//! a surface seen twice through a wrong extrinsic comes out doubled, its
//! passes some millimetres or centimetres apart (paper Fig. 6).

use std::collections::{HashSet, VecDeque};

use nalgebra::{Point3, Unit, Vector3};

use super::grid::neighbours;
use super::quality::{MIN_VOXEL_POINTS, PATCH_EXTENT};
use super::{QualityCell, Reconstruction, VoxelKey, VoxelMoments};
use crate::geometry::Plane;

/// How planes are grown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneSettings {
    /// A voxel joins a plane when its normal is within this angle (rad).
    pub normal_tolerance_rad: f64,
    /// ... and its centroid within this distance of the plane (m).
    pub offset_tolerance_m: f64,
    /// Planes of fewer voxels are not reported.
    pub min_voxels: usize,
    /// A pass counts towards the separation with at least this many points.
    pub min_pass_points: u64,
    /// Normals are turned to face this point (world, m; the trajectory's
    /// centroid), or up when `None`.
    pub viewpoint: Option<[f64; 3]>,
}

impl Default for PlaneSettings {
    fn default() -> Self {
        PlaneSettings {
            normal_tolerance_rad: 15f64.to_radians(),
            offset_tolerance_m: 0.08,
            min_voxels: 5,
            min_pass_points: 20,
            viewpoint: None,
        }
    }
}

/// Which way a plane faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlaneKind {
    /// Normal within 10° of vertical: a floor, a ceiling, a table top; at height `z_m`.
    Horizontal {
        z_m: f64,
    },
    /// Normal within 10° of horizontal: a wall or a side face, its normal's azimuth (rad).
    Vertical {
        azimuth_rad: f64,
    },
    Oblique,
}

/// How far apart a plane's passes lie.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassSeparation {
    /// Median over the plane's voxels seen in two or more passes of the
    /// largest difference of their passes' offsets along the normal (m).
    pub median_m: f64,
    /// What the range noise alone would give that median (m): the expected
    /// difference of two pass means with the pooled within-pass scatter.
    pub noise_median_m: f64,
    /// Voxels seen in two or more passes.
    pub voxels: usize,
}

/// A plane found in the reconstruction.
#[derive(Debug, Clone, PartialEq)]
pub struct FoundPlane {
    pub plane: Plane,
    pub kind: PlaneKind,
    /// RMS distance of its points to the plane (m), robust: the median over
    /// its voxels of their mean squared distance to the plane, so voxels
    /// shared with a neighbouring surface (edges, corners) do not count.
    pub thickness_m: f64,
    /// The same over all its points (m): edges and clutter touching it included.
    pub rms_all_m: f64,
    pub centroid_m: [f64; 3],
    pub points: u64,
    pub voxels: usize,
    /// Area covered (m²): voxels times the voxel's face.
    pub area_m2: f64,
    /// `None` when no voxel was seen in two passes.
    pub separation: Option<PassSeparation>,
    /// The voxels it was grown from.
    pub keys: Vec<VoxelKey>,
}

/// Mean squared distance (m²) of the points behind `m` to `plane`.
fn mean_square_distance(m: &VoxelMoments, plane: &Plane) -> Option<f64> {
    let c = m.covariance()?;
    let n = plane.normal.into_inner();
    let d = plane.signed_distance_m(&m.mean()?);
    Some((n.transpose() * c * n)[(0, 0)].max(0.0) + d * d)
}

fn fit(moments: &VoxelMoments) -> Option<Plane> {
    let s = moments.spread()?;
    Some(Plane::through(
        Unit::new_normalize(s.normal),
        &moments.mean()?,
    ))
}

fn kind_of(plane: &Plane, centroid: &Point3<f64>) -> PlaneKind {
    let n = plane.normal.into_inner();
    let sin10 = 10f64.to_radians().sin();
    if n.z.abs() > 10f64.to_radians().cos() {
        PlaneKind::Horizontal { z_m: centroid.z }
    } else if n.z.abs() < sin10 {
        PlaneKind::Vertical {
            azimuth_rad: n.y.atan2(n.x),
        }
    } else {
        PlaneKind::Oblique
    }
}

/// Grows planes over the quality voxels; the largest (by points) first.
pub fn find_planes(reconstruction: &Reconstruction, settings: &PlaneSettings) -> Vec<FoundPlane> {
    let voxel = reconstruction.settings().voxel_m;
    let extent = PATCH_EXTENT * voxel;
    // Candidates: surface patches, thin against their spread; seeds thinnest first.
    let mut seeds: Vec<(f64, VoxelKey)> = reconstruction
        .quality_cells()
        .filter(|(_, c)| c.all.n >= MIN_VOXEL_POINTS)
        .filter_map(|(k, c)| {
            let s = c.all.spread()?;
            (s.is_patch(extent) && s.lambda_m2[0] <= 0.1 * s.lambda_m2[1])
                .then(|| (s.lambda_m2[0] / s.lambda_m2[1], *k))
        })
        .collect();
    seeds.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let candidates: HashSet<VoxelKey> = seeds.iter().map(|(_, k)| *k).collect();
    let cos_tol = settings.normal_tolerance_rad.cos();
    let mut taken: HashSet<VoxelKey> = HashSet::new();
    let mut planes = Vec::new();
    for (_, seed) in &seeds {
        if taken.contains(seed) {
            continue;
        }
        let Some(cell) = reconstruction.quality_cell(seed) else {
            continue;
        };
        let mut moments = cell.all;
        let mut keys = vec![*seed];
        taken.insert(*seed);
        let mut queue = VecDeque::from([*seed]);
        let mut plane = fit(&moments);
        while let (Some(key), Some(current)) = (queue.pop_front(), plane) {
            for nb in neighbours(&key) {
                if taken.contains(&nb) || !candidates.contains(&nb) {
                    continue;
                }
                let Some(c) = reconstruction.quality_cell(&nb) else {
                    continue;
                };
                let (Some(s), Some(mean)) = (c.all.spread(), c.all.mean()) else {
                    continue;
                };
                if s.normal.dot(&current.normal).abs() < cos_tol
                    || current.signed_distance_m(&mean).abs() > settings.offset_tolerance_m
                {
                    continue;
                }
                taken.insert(nb);
                keys.push(nb);
                moments = moments.merged(&c.all);
                queue.push_back(nb);
                plane = fit(&moments).or(plane);
            }
        }
        if keys.len() < settings.min_voxels {
            continue;
        }
        if let Some(found) = finish(reconstruction, keys, settings) {
            planes.push(found);
        }
    }
    planes.sort_by_key(|p| std::cmp::Reverse(p.points));
    planes
}

/// Fits the grown plane, leaves out voxels far thicker than its median
/// (edges, corners, clutter touching it), and measures its passes.
fn finish(
    reconstruction: &Reconstruction,
    keys: Vec<VoxelKey>,
    settings: &PlaneSettings,
) -> Option<FoundPlane> {
    let cells: Vec<(&VoxelKey, &QualityCell)> = keys
        .iter()
        .filter_map(|k| reconstruction.quality_cell(k).map(|c| (k, c)))
        .collect();
    let all = cells
        .iter()
        .fold(VoxelMoments::default(), |acc, (_, c)| acc.merged(&c.all));
    let first = fit(&all)?;
    let mut msd: Vec<f64> = cells
        .iter()
        .filter_map(|(_, c)| mean_square_distance(&c.all, &first))
        .collect();
    msd.sort_by(f64::total_cmp);
    let limit = 9.0 * msd.get(msd.len() / 2).copied().unwrap_or(0.0).max(1e-8);
    let kept: Vec<(&VoxelKey, &QualityCell)> = cells
        .into_iter()
        .filter(|(_, c)| mean_square_distance(&c.all, &first).is_some_and(|d| d <= limit))
        .collect();
    let moments = kept
        .iter()
        .fold(VoxelMoments::default(), |acc, (_, c)| acc.merged(&c.all));
    let spread = moments.spread()?;
    let centroid = moments.mean()?;
    let mut normal = spread.normal;
    // Facing the viewpoint (the trajectory), or up when there is none.
    let towards = settings
        .viewpoint
        .map_or(Vector3::z(), |v| Vector3::from(v) - centroid.coords);
    if normal.dot(&towards) < 0.0 {
        normal = -normal;
    }
    let plane = Plane::through(Unit::new_normalize(normal), &centroid);
    let mut per_voxel: Vec<f64> = kept
        .iter()
        .filter_map(|(_, c)| mean_square_distance(&c.all, &plane))
        .collect();
    per_voxel.sort_by(f64::total_cmp);
    let voxel = reconstruction.settings().voxel_m;
    Some(FoundPlane {
        kind: kind_of(&plane, &centroid),
        separation: separation(&kept, &plane, settings.min_pass_points),
        thickness_m: per_voxel
            .get(per_voxel.len() / 2)
            .copied()
            .unwrap_or(0.0)
            .sqrt(),
        rms_all_m: spread.thickness_m(),
        centroid_m: [centroid.x, centroid.y, centroid.z],
        points: moments.n,
        voxels: kept.len(),
        area_m2: kept.len() as f64 * voxel * voxel,
        keys: kept.iter().map(|(k, _)| **k).collect(),
        plane,
    })
}

/// The separation of a plane's passes, voxel by voxel.
fn separation(
    cells: &[(&VoxelKey, &QualityCell)],
    plane: &Plane,
    min_points: u64,
) -> Option<PassSeparation> {
    let n: Vector3<f64> = plane.normal.into_inner();
    let mut spreads = Vec::new();
    let mut noise = Vec::new();
    for (_, cell) in cells {
        // Each pass's mean offset and its variance (σ²/n) along the normal.
        let passes: Vec<(f64, f64)> = cell
            .passes
            .iter()
            .filter(|p| p.moments.n >= min_points)
            .filter_map(|p| {
                let mean = p.moments.mean()?;
                let c = p.moments.covariance()?;
                let var = (n.transpose() * c * n)[(0, 0)].max(0.0);
                Some((plane.signed_distance_m(&mean), var / p.moments.n as f64))
            })
            .collect();
        if passes.len() < 2 {
            continue;
        }
        let lo = passes.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let hi = passes.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        spreads.push(hi - lo);
        // |a − b| of two normal means: √(2/π)·√(var_a + var_b) (two passes; more spread wider).
        let mean_var = passes.iter().map(|p| p.1).sum::<f64>() / passes.len() as f64;
        noise.push((2.0 / std::f64::consts::PI).sqrt() * (2.0 * mean_var).sqrt());
    }
    if spreads.is_empty() {
        return None;
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Some(PassSeparation {
        voxels: spreads.len(),
        median_m: median(&mut spreads),
        noise_median_m: median(&mut noise),
    })
}

/// The plane of at least `min_area_m2` whose passes lie furthest apart:
/// where a bad extrinsic doubles a surface, this is it.
pub fn most_separated(
    planes: &[FoundPlane],
    min_area_m2: f64,
) -> Option<(&FoundPlane, PassSeparation)> {
    planes
        .iter()
        .filter(|p| p.area_m2 >= min_area_m2)
        .filter_map(|p| p.separation.map(|s| (p, s)))
        .max_by(|a, b| a.1.median_m.total_cmp(&b.1.median_m))
}
