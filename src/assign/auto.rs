//! Automatic suggestion of `H_A`/`H_B` and `L_A`/`L_B`/`L_C` from segments.
//!
//! The positioning scan must hold a concave right-angle corner (two
//! segments meeting near their inner ends); the acquisition scan three
//! segments that, under the rough pose, lie on that corner's two vertical
//! faces and on a horizontal face between them. Every pairing of a corner
//! candidate with a triple is scored; the best consistent one wins, so room
//! corners, walls, the floor beyond the target and the platform are passed over.

use nalgebra::{Isometry3, Point3, Unit, Vector3};

use super::segment_window::window_for_segment;
use super::window::{Assignment, BearingWindow};
use crate::scan::ScanPoint;
use crate::segment::Segment;
use crate::{Error, Result};

/// Auto-assignment settings (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssignParams {
    /// Segments with fewer points are not faces.
    pub min_points: usize,
    /// Shortest face cut (m).
    pub min_length_m: f64,
    /// Longest face cut (m): longer segments are room walls.
    pub max_length_m: f64,
    /// How far from 90° the positioning corner may be (rad).
    pub corner_angle_tolerance_rad: f64,
    /// How far a segment's inner end may be from the corner or from its
    /// neighbouring face (m).
    pub corner_gap_m: f64,
    /// How far, under the rough pose, an acquisition segment may be from
    /// the face it is assigned to (m).
    pub plane_tolerance_m: f64,
    /// How far from horizontal `L_C` may run under the rough pose (rad).
    pub horizontal_tolerance_rad: f64,
}

impl Default for AssignParams {
    fn default() -> Self {
        AssignParams {
            min_points: 10,
            min_length_m: 0.15,
            max_length_m: 2.0,
            corner_angle_tolerance_rad: 12f64.to_radians(),
            corner_gap_m: 0.25,
            plane_tolerance_m: 0.15,
            horizontal_tolerance_rad: 15f64.to_radians(),
        }
    }
}

/// An automatic assignment: windows, the segments they came from and how
/// clear-cut the choice was.
#[derive(Debug, Clone, PartialEq)]
pub struct AutoAssignment {
    pub assignment: Assignment,
    /// Segment ids in the positioning scan: `[H_A, H_B]`.
    pub positioning_segments: [usize; 2],
    /// Segment ids in the acquisition scan: `[L_A, L_B, L_C]`.
    pub acquisition_segments: [usize; 3],
    /// Lower is better (sum of normalised misfits).
    pub score: f64,
    /// How many consistent (corner, triple) pairings there were.
    pub candidates: usize,
    /// Score of the best pairing using other segments, if any.
    pub runner_up_score: Option<f64>,
}

struct Corner {
    a: usize,
    b: usize,
    /// Vertical planes of faces A and B (normals toward the lidar).
    plane_normals: [Unit<Vector3<f64>>; 2],
    plane_offsets: [f64; 2],
    score: f64,
}

/// An acquisition segment in the positioning frame (under the rough pose).
struct Piece {
    id: usize,
    ends: [Point3<f64>; 2],
    direction: Vector3<f64>,
    centroid: Point3<f64>,
}

/// Suggests the five roles from segmented scans and the rough pose
/// (`positioning_from_acquisition`).
pub fn auto_assign(
    positioning_points: &[ScanPoint],
    positioning_segments: &[Segment],
    acquisition_points: &[ScanPoint],
    acquisition_segments: &[Segment],
    rough: &Isometry3<f64>,
    params: &AssignParams,
) -> Result<AutoAssignment> {
    let usable = |s: &&Segment| {
        s.n_points() >= params.min_points
            && s.length_m >= params.min_length_m
            && s.length_m <= params.max_length_m
    };
    let corners = find_corners(positioning_points, positioning_segments, params, &usable);
    if corners.is_empty() {
        return Err(Error::Assignment(format!(
            "no right-angle corner in the positioning scan ({} segments): is the target in view?",
            positioning_segments.len()
        )));
    }
    let pieces: Vec<Piece> = acquisition_segments
        .iter()
        .filter(usable)
        .map(|s| piece(s, acquisition_points, rough))
        .collect();
    let mut scored: Vec<(f64, usize, [usize; 3])> = Vec::new();
    for (ci, corner) in corners.iter().enumerate() {
        for (k, s) in score_triples(corner, &pieces, params) {
            scored.push((corner.score + s, ci, k));
        }
    }
    scored.sort_by(|x, y| x.0.total_cmp(&y.0));
    let Some(&(score, ci, [ia, ib, ic])) = scored.first() else {
        return Err(Error::Assignment(format!(
            "found {} corner(s) in the positioning scan but no three acquisition segments on its faces under the rough pose ({} segments): check the rough pose or assign by hand",
            corners.len(),
            acquisition_segments.len()
        )));
    };
    let corner = &corners[ci];
    let best_ids = [
        corner.a,
        corner.b,
        pieces[ia].id,
        pieces[ib].id,
        pieces[ic].id,
    ];
    let runner_up_score = scored
        .iter()
        .skip(1)
        .find(|(_, c, k)| {
            let ids = [
                corners[*c].a,
                corners[*c].b,
                pieces[k[0]].id,
                pieces[k[1]].id,
                pieces[k[2]].id,
            ];
            ids != best_ids
        })
        .map(|(s, _, _)| *s);
    let seg = |segments: &[Segment], id: usize| segments.iter().find(|s| s.id == id).copied();
    let window = |segments: &[Segment], points: &[ScanPoint], id: usize| -> Result<BearingWindow> {
        let s =
            seg(segments, id).ok_or_else(|| Error::Assignment(format!("segment {id} vanished")))?;
        Ok(window_for_segment(&s, points))
    };
    let assignment = Assignment {
        h_a: window(positioning_segments, positioning_points, corner.a)?,
        h_b: window(positioning_segments, positioning_points, corner.b)?,
        l_a: window(acquisition_segments, acquisition_points, pieces[ia].id)?,
        l_b: window(acquisition_segments, acquisition_points, pieces[ib].id)?,
        l_c: window(acquisition_segments, acquisition_points, pieces[ic].id)?,
    };
    Ok(AutoAssignment {
        assignment,
        positioning_segments: [corner.a, corner.b],
        acquisition_segments: [pieces[ia].id, pieces[ib].id, pieces[ic].id],
        score,
        candidates: scored.len(),
        runner_up_score,
    })
}

fn find_corners(
    points: &[ScanPoint],
    segments: &[Segment],
    params: &AssignParams,
    usable: &dyn Fn(&&Segment) -> bool,
) -> Vec<Corner> {
    let candidates: Vec<&Segment> = segments.iter().filter(usable).collect();
    let mut corners = Vec::new();
    for (i, b) in candidates.iter().enumerate() {
        for a in candidates.iter().skip(i + 1) {
            // a has the larger bearing (face A, left).
            let cos = b.fit.line.direction.dot(&a.fit.line.direction).abs();
            let deviation = cos.clamp(0.0, 1.0).asin();
            if deviation > params.corner_angle_tolerance_rad {
                continue;
            }
            let Some(corner) = a.fit.line.intersect(&b.fit.line) else {
                continue;
            };
            let inner_b = points[b.last].xy;
            let inner_a = points[a.first].xy;
            let gap_b = (inner_b - corner).norm();
            let gap_a = (inner_a - corner).norm();
            if gap_a > params.corner_gap_m || gap_b > params.corner_gap_m {
                continue;
            }
            // Concave: the corner is the farthest part of both faces.
            let range = corner.coords.norm();
            if range <= a.fit.line.point.coords.norm() || range <= b.fit.line.point.coords.norm() {
                continue;
            }
            let plane = |s: &Segment| {
                let n = s.fit.line.normal();
                let n = if n.dot(&s.fit.line.point.coords) > 0.0 {
                    -n
                } else {
                    n
                };
                let n3 = Unit::new_normalize(Vector3::new(n.x, n.y, 0.0));
                (n3, n.dot(&s.fit.line.point.coords))
            };
            let (na, oa) = plane(a);
            let (nb, ob) = plane(b);
            corners.push(Corner {
                a: a.id,
                b: b.id,
                plane_normals: [na, nb],
                plane_offsets: [oa, ob],
                score: deviation / params.corner_angle_tolerance_rad
                    + (gap_a + gap_b) / params.corner_gap_m,
            });
        }
    }
    corners
}

fn piece(s: &Segment, points: &[ScanPoint], rough: &Isometry3<f64>) -> Piece {
    let line = &s.fit.line;
    let end = |p: &ScanPoint| {
        let q = line.point + line.direction.into_inner() * line.along_m(&p.xy);
        rough * Point3::new(q.x, q.y, 0.0)
    };
    let d = line.direction;
    Piece {
        id: s.id,
        ends: [end(&points[s.first]), end(&points[s.last])],
        direction: rough.rotation * Vector3::new(d.x, d.y, 0.0),
        centroid: rough * Point3::new(line.point.x, line.point.y, 0.0),
    }
}

/// Consistent `(L_A, L_B, L_C)` index triples into `pieces`, with scores.
fn score_triples(
    corner: &Corner,
    pieces: &[Piece],
    params: &AssignParams,
) -> Vec<([usize; 3], f64)> {
    let distance = |face: usize, p: &Point3<f64>| {
        corner.plane_normals[face].dot(&p.coords) - corner.plane_offsets[face]
    };
    let tol = params.plane_tolerance_m;
    // Misfit of a piece on a vertical face: worst end distance.
    let on_face = |face: usize, piece: &Piece| {
        let d = distance(face, &piece.ends[0])
            .abs()
            .max(distance(face, &piece.ends[1]).abs());
        (d < tol).then_some(d)
    };
    let mut out = Vec::new();
    let sin_h = params.horizontal_tolerance_rad.sin();
    for (ic, c) in pieces.iter().enumerate() {
        if c.direction.z.abs() > sin_h || c.centroid.z >= 0.0 {
            continue;
        }
        // In front of both walls.
        if c.ends
            .iter()
            .any(|e| distance(0, e) < -tol || distance(1, e) < -tol)
        {
            continue;
        }
        // The end of C nearer each wall must reach it.
        let reach = |face: usize| {
            let d = distance(face, &c.ends[0]).min(distance(face, &c.ends[1]));
            (d < params.corner_gap_m + tol).then_some((
                d.max(0.0),
                if distance(face, &c.ends[0]) < distance(face, &c.ends[1]) {
                    c.ends[0]
                } else {
                    c.ends[1]
                },
            ))
        };
        let (Some((reach_a, end_a)), Some((reach_b, end_b))) = (reach(0), reach(1)) else {
            continue;
        };
        for (ia, a) in pieces.iter().enumerate() {
            if ia == ic {
                continue;
            }
            let Some(da) = on_face(0, a) else { continue };
            let gap_a = a
                .ends
                .iter()
                .map(|e| (e - end_a).norm())
                .fold(f64::INFINITY, f64::min);
            if gap_a > params.corner_gap_m + tol {
                continue;
            }
            for (ib, b) in pieces.iter().enumerate() {
                if ib == ic || ib == ia {
                    continue;
                }
                let Some(db) = on_face(1, b) else { continue };
                let gap_b = b
                    .ends
                    .iter()
                    .map(|e| (e - end_b).norm())
                    .fold(f64::INFINITY, f64::min);
                if gap_b > params.corner_gap_m + tol {
                    continue;
                }
                let score = (da + db) / tol
                    + (reach_a + reach_b + gap_a + gap_b) / (params.corner_gap_m + tol);
                out.push(([ia, ib, ic], score));
            }
        }
    }
    out
}
