//! Roles and bearing windows: an assignment independent of segmentation.

use serde::{Deserialize, Serialize};

use crate::scan::{ScanPoint, SensorRole};

/// A target face as seen by one lidar.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Role {
    /// Positioning lidar on face A (larger bearing, left, +y).
    #[serde(rename = "H_A")]
    HA,
    /// Positioning lidar on face B (smaller bearing, right).
    #[serde(rename = "H_B")]
    HB,
    /// Acquisition lidar on face A.
    #[serde(rename = "L_A")]
    LA,
    /// Acquisition lidar on face B.
    #[serde(rename = "L_B")]
    LB,
    /// Acquisition lidar on the horizontal face C.
    #[serde(rename = "L_C")]
    LC,
}

impl Role {
    pub const ALL: [Role; 5] = [Role::HA, Role::HB, Role::LA, Role::LB, Role::LC];

    pub fn name(self) -> &'static str {
        match self {
            Role::HA => "H_A",
            Role::HB => "H_B",
            Role::LA => "L_A",
            Role::LB => "L_B",
            Role::LC => "L_C",
        }
    }

    pub fn from_name(name: &str) -> Option<Role> {
        Role::ALL.into_iter().find(|r| r.name() == name)
    }

    /// The lidar that sees this role.
    pub fn sensor(self) -> SensorRole {
        match self {
            Role::HA | Role::HB => SensorRole::Positioning,
            Role::LA | Role::LB | Role::LC => SensorRole::Acquisition,
        }
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A closed range of bearings `[min_rad, max_rad]` in a sensor's own frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "[f64; 2]", into = "[f64; 2]")]
pub struct BearingWindow {
    pub min_rad: f64,
    pub max_rad: f64,
}

impl BearingWindow {
    pub fn new(min_rad: f64, max_rad: f64) -> Result<Self, String> {
        if !(min_rad.is_finite() && max_rad.is_finite()) {
            return Err(format!(
                "bearing window [{min_rad}, {max_rad}] is not finite"
            ));
        }
        if min_rad >= max_rad {
            return Err(format!(
                "bearing window [{min_rad}, {max_rad}] is empty (min must be below max)"
            ));
        }
        Ok(BearingWindow { min_rad, max_rad })
    }

    pub fn contains(&self, bearing_rad: f64) -> bool {
        bearing_rad >= self.min_rad && bearing_rad <= self.max_rad
    }

    pub fn overlaps(&self, other: &BearingWindow) -> bool {
        self.min_rad <= other.max_rad && other.min_rad <= self.max_rad
    }

    /// The points whose bearing lies in the window.
    pub fn select<'a>(&self, points: &'a [ScanPoint]) -> Vec<&'a ScanPoint> {
        points
            .iter()
            .filter(|p| self.contains(p.bearing_rad))
            .collect()
    }
}

impl TryFrom<[f64; 2]> for BearingWindow {
    type Error = String;
    fn try_from(value: [f64; 2]) -> Result<Self, Self::Error> {
        BearingWindow::new(value[0], value[1])
    }
}

impl From<BearingWindow> for [f64; 2] {
    fn from(w: BearingWindow) -> Self {
        [w.min_rad, w.max_rad]
    }
}

/// The five face windows of one capture (`assignment.json`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Assignment {
    #[serde(rename = "H_A")]
    pub h_a: BearingWindow,
    #[serde(rename = "H_B")]
    pub h_b: BearingWindow,
    #[serde(rename = "L_A")]
    pub l_a: BearingWindow,
    #[serde(rename = "L_B")]
    pub l_b: BearingWindow,
    #[serde(rename = "L_C")]
    pub l_c: BearingWindow,
}

impl Assignment {
    pub fn window(&self, role: Role) -> BearingWindow {
        match role {
            Role::HA => self.h_a,
            Role::HB => self.h_b,
            Role::LA => self.l_a,
            Role::LB => self.l_b,
            Role::LC => self.l_c,
        }
    }

    /// Checks that windows of the same lidar do not overlap.
    pub fn validate(&self) -> Result<(), String> {
        let pairs = [
            (Role::HA, Role::HB),
            (Role::LA, Role::LB),
            (Role::LA, Role::LC),
            (Role::LB, Role::LC),
        ];
        for (a, b) in pairs {
            if self.window(a).overlaps(&self.window(b)) {
                return Err(format!("windows {a} and {b} overlap"));
            }
        }
        Ok(())
    }
}
