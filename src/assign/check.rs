//! An assignment being edited by hand (roles may be missing or given from
//! the wrong lidar's scan) and the checks that flag, in words, what would
//! make it fail or mislead before it is solved.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::segment_window::segment_in_window;
use super::straight_run::straight_run;
use super::window::{Assignment, BearingWindow, Role};
use crate::geometry::LineFit;
use crate::scan::{ScanPoint, SensorRole};
use crate::segment::Segment;
use crate::solve::SolveSettings;

/// A role's bearing window and the lidar whose scan it was taken from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoleWindow {
    pub window: BearingWindow,
    pub sensor: SensorRole,
}

/// An assignment under edit: each role has a window or not.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(
    from = "BTreeMap<Role, RoleWindow>",
    into = "BTreeMap<Role, RoleWindow>"
)]
pub struct DraftAssignment {
    windows: [Option<RoleWindow>; 5],
}

fn slot(role: Role) -> usize {
    Role::ALL.iter().position(|r| *r == role).unwrap_or(0)
}

impl DraftAssignment {
    pub fn get(&self, role: Role) -> Option<RoleWindow> {
        self.windows[slot(role)]
    }

    pub fn set(&mut self, role: Role, window: Option<RoleWindow>) {
        self.windows[slot(role)] = window;
    }

    /// All five roles, each from its own lidar: the assignment to solve with.
    pub fn complete(&self) -> Option<Assignment> {
        let w = |role: Role| {
            self.get(role)
                .filter(|rw| rw.sensor == role.sensor())
                .map(|rw| rw.window)
        };
        Some(Assignment {
            h_a: w(Role::HA)?,
            h_b: w(Role::HB)?,
            l_a: w(Role::LA)?,
            l_b: w(Role::LB)?,
            l_c: w(Role::LC)?,
        })
    }

    /// The roles whose window (taken from `sensor`'s scan) holds most of the segment.
    pub fn roles_of_segment(
        &self,
        sensor: SensorRole,
        segment: &Segment,
        points: &[ScanPoint],
    ) -> Vec<Role> {
        Role::ALL
            .into_iter()
            .filter(|&role| {
                self.get(role).is_some_and(|rw| {
                    rw.sensor == sensor && segment_in_window(segment, points, &rw.window)
                })
            })
            .collect()
    }
}

impl From<Assignment> for DraftAssignment {
    fn from(a: Assignment) -> Self {
        let mut d = DraftAssignment::default();
        for role in Role::ALL {
            d.set(
                role,
                Some(RoleWindow {
                    window: a.window(role),
                    sensor: role.sensor(),
                }),
            );
        }
        d
    }
}

impl From<BTreeMap<Role, RoleWindow>> for DraftAssignment {
    fn from(map: BTreeMap<Role, RoleWindow>) -> Self {
        let mut d = DraftAssignment::default();
        for (role, rw) in map {
            d.set(role, Some(rw));
        }
        d
    }
}

impl From<DraftAssignment> for BTreeMap<Role, RoleWindow> {
    fn from(d: DraftAssignment) -> Self {
        Role::ALL
            .into_iter()
            .filter_map(|role| d.get(role).map(|rw| (role, rw)))
            .collect()
    }
}

/// One lidar's averaged points and segments.
#[derive(Debug, Clone, Copy)]
pub struct ScanData<'a> {
    pub points: &'a [ScanPoint],
    pub segments: &'a [Segment],
}

/// The limits the checks apply (the solver's, by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckLimits {
    pub min_points_per_face: usize,
    pub max_line_rms_m: f64,
    pub max_face_angle_error_rad: f64,
}

impl Default for CheckLimits {
    fn default() -> Self {
        CheckLimits::from(&SolveSettings::default())
    }
}

impl From<&SolveSettings> for CheckLimits {
    fn from(s: &SolveSettings) -> Self {
        CheckLimits {
            min_points_per_face: s.min_points_per_face,
            max_line_rms_m: s.max_line_rms_m,
            max_face_angle_error_rad: s.max_face_angle_error_rad,
        }
    }
}

/// Something wrong with an assignment, said in words by `Display`.
#[derive(Debug, Clone, PartialEq)]
pub enum AssignmentIssue {
    /// The role has no window.
    Missing { role: Role },
    /// The role's window was taken from the other lidar's scan.
    WrongLidar { role: Role, given: SensorRole },
    /// Two roles of one lidar hold the same segment.
    SharedSegment { roles: [Role; 2], segment: usize },
    /// Two windows of one lidar share beams.
    Overlap { roles: [Role; 2], beams: usize },
    /// Fewer points than the solver accepts.
    TooFewPoints {
        role: Role,
        points: usize,
        min: usize,
    },
    /// The points are not on one straight face.
    NotStraight {
        role: Role,
        rms_m: f64,
        limit_m: f64,
    },
    /// The window covers parts of several segments.
    SeveralSegments { role: Role, segments: Vec<usize> },
    /// H_A and H_B are far from perpendicular.
    NotPerpendicular { angle_rad: f64, limit_rad: f64 },
    /// The straight run of points the window lies on continues well beyond
    /// it and past the segments it touches: the window holds `in_window` of
    /// the `on_line` points of its face (a face split by the segmentation).
    /// Not blocking.
    PartOfFace {
        role: Role,
        in_window: usize,
        on_line: usize,
    },
}

impl AssignmentIssue {
    /// The assignment cannot be solved (or saved) as it is.
    pub fn is_blocking(&self) -> bool {
        matches!(
            self,
            AssignmentIssue::Missing { .. }
                | AssignmentIssue::WrongLidar { .. }
                | AssignmentIssue::SharedSegment { .. }
                | AssignmentIssue::Overlap { .. }
        )
    }
}

impl std::fmt::Display for AssignmentIssue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AssignmentIssue::Missing { role } => write!(f, "{role} has no segment"),
            AssignmentIssue::WrongLidar { role, given } => write!(
                f,
                "{role} is a {} role but was given a segment of the {given} scan",
                role.sensor()
            ),
            AssignmentIssue::SharedSegment { roles, segment } => write!(
                f,
                "{} and {} are on the same {} segment #{segment}",
                roles[0],
                roles[1],
                roles[0].sensor()
            ),
            AssignmentIssue::Overlap { roles, beams } => {
                write!(
                    f,
                    "the windows of {} and {} share {beams} beam(s)",
                    roles[0], roles[1]
                )
            }
            AssignmentIssue::TooFewPoints { role, points, min } => {
                write!(f, "{role} has {points} points, at least {min} are needed")
            }
            AssignmentIssue::NotStraight {
                role,
                rms_m,
                limit_m,
            } => write!(
                f,
                "{role} is not one straight face (line RMS {:.1} mm > {:.1} mm)",
                rms_m * 1e3,
                limit_m * 1e3
            ),
            AssignmentIssue::SeveralSegments { role, segments } => {
                let ids: Vec<String> = segments.iter().map(|s| format!("#{s}")).collect();
                write!(
                    f,
                    "{role}'s window covers several segments ({})",
                    ids.join(", ")
                )
            }
            AssignmentIssue::NotPerpendicular {
                angle_rad,
                limit_rad,
            } => write!(
                f,
                "H_A and H_B meet at {:.1}°, not within ±{:.1}° of 90°",
                angle_rad.to_degrees(),
                limit_rad.to_degrees()
            ),
            AssignmentIssue::PartOfFace {
                role,
                in_window,
                on_line,
            } => write!(
                f,
                "{role}: the window holds {in_window} of the {on_line} points on its straight line; \
                 the face was split by the segmentation (raise h0) or widen the window"
            ),
        }
    }
}

/// Checks a draft assignment against both scans: every role present and from
/// its own lidar, no two roles on one segment or sharing bearings, enough
/// points on straight faces, one segment per window, each window over its
/// whole straight run (not part of a split face), H_A ⟂ H_B.
pub fn check_assignment(
    draft: &DraftAssignment,
    positioning: ScanData<'_>,
    acquisition: ScanData<'_>,
    limits: &CheckLimits,
) -> Vec<AssignmentIssue> {
    let data = |sensor: SensorRole| match sensor {
        SensorRole::Positioning => positioning,
        SensorRole::Acquisition => acquisition,
    };
    let mut issues = Vec::new();
    // Roles present and of the right lidar.
    let mut usable: Vec<(Role, BearingWindow)> = Vec::new();
    for role in Role::ALL {
        match draft.get(role) {
            None => issues.push(AssignmentIssue::Missing { role }),
            Some(rw) if rw.sensor != role.sensor() => issues.push(AssignmentIssue::WrongLidar {
                role,
                given: rw.sensor,
            }),
            Some(rw) => usable.push((role, rw.window)),
        }
    }
    // Pairs of one lidar: windows that share beams (touching between beams is fine).
    for (i, (a, wa)) in usable.iter().enumerate() {
        for (b, wb) in usable.iter().skip(i + 1) {
            if a.sensor() != b.sensor() || !wa.overlaps(wb) {
                continue;
            }
            let scan = data(a.sensor());
            let shared_beams = scan
                .points
                .iter()
                .filter(|p| wa.contains(p.bearing_rad) && wb.contains(p.bearing_rad))
                .count();
            if shared_beams == 0 {
                continue;
            }
            let shared = scan.segments.iter().find(|s| {
                segment_in_window(s, scan.points, wa) && segment_in_window(s, scan.points, wb)
            });
            issues.push(match shared {
                Some(s) => AssignmentIssue::SharedSegment {
                    roles: [*a, *b],
                    segment: s.id,
                },
                None => AssignmentIssue::Overlap {
                    roles: [*a, *b],
                    beams: shared_beams,
                },
            });
        }
    }
    // Each role's points.
    let mut fits: BTreeMap<Role, LineFit> = BTreeMap::new();
    for (role, window) in &usable {
        let scan = data(role.sensor());
        let selected: Vec<_> = window.select(scan.points).iter().map(|p| p.xy).collect();
        if selected.len() < limits.min_points_per_face {
            issues.push(AssignmentIssue::TooFewPoints {
                role: *role,
                points: selected.len(),
                min: limits.min_points_per_face,
            });
            continue;
        }
        let touched: Vec<&Segment> = scan
            .segments
            .iter()
            .filter(|s| {
                s.points(scan.points)
                    .iter()
                    .any(|p| window.contains(p.bearing_rad))
            })
            .collect();
        if touched.len() > 1 {
            issues.push(AssignmentIssue::SeveralSegments {
                role: *role,
                segments: touched.iter().map(|s| s.id).collect(),
            });
        }
        if let Some(fit) = LineFit::fit(&selected) {
            if fit.rms_m > limits.max_line_rms_m {
                issues.push(AssignmentIssue::NotStraight {
                    role: *role,
                    rms_m: fit.rms_m,
                    limit_m: limits.max_line_rms_m,
                });
            } else if let Some(run) = straight_run(scan.points, window, &fit) {
                if run.is_part_of_face() && run.leaves(&touched) {
                    issues.push(AssignmentIssue::PartOfFace {
                        role: *role,
                        in_window: run.in_window,
                        on_line: run.on_line,
                    });
                }
            }
            fits.insert(*role, fit);
        }
    }
    if let (Some(a), Some(b)) = (fits.get(&Role::HA), fits.get(&Role::HB)) {
        let cos = a
            .line
            .direction
            .dot(&b.line.direction)
            .abs()
            .clamp(0.0, 1.0);
        let angle_rad = cos.acos();
        if (std::f64::consts::FRAC_PI_2 - angle_rad).abs() > limits.max_face_angle_error_rad {
            issues.push(AssignmentIssue::NotPerpendicular {
                angle_rad,
                limit_rad: limits.max_face_angle_error_rad,
            });
        }
    }
    issues
}

#[cfg(test)]
#[path = "check_tests.rs"]
mod tests;
