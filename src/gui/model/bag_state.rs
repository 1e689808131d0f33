//! What the model knows about the open ROS bag (data only; `bag.rs`
//! changes it): its summary, the two topics chosen, their timeline with the
//! still windows, the windows the operator keeps or edits, the running job.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use crate::bag::import::{BagSummary, ImportedWindow, Timeline, TopicPair};

/// A window the operator may import: found by the still detector or typed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BagWindow {
    pub from_ns: u64,
    pub to_ns: u64,
    /// Import it (ticked).
    pub used: bool,
    /// Found by the detector (as opposed to added or edited by hand).
    pub found: bool,
}

/// Which bag job runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BagJobKind {
    Open,
    Scan,
    Import,
}

impl BagJobKind {
    pub fn describe(self) -> &'static str {
        match self {
            BagJobKind::Open => "reading the bag's topics",
            BagJobKind::Scan => "finding the still windows",
            BagJobKind::Import => "importing windows",
        }
    }
}

/// A bag job in flight.
#[derive(Debug, Clone)]
pub struct BagJob {
    pub kind: BagJobKind,
    pub generation: u64,
    /// 0..=1.
    pub fraction: f64,
    pub cancel: Arc<AtomicBool>,
}

/// The open bag.
#[derive(Debug, Clone, Default)]
pub struct BagState {
    pub path: Option<PathBuf>,
    pub summary: Option<Arc<BagSummary>>,
    pub topics: Option<TopicPair>,
    pub timeline: Option<Arc<Timeline>>,
    pub windows: Vec<BagWindow>,
    pub job: Option<BagJob>,
    /// Bumped by every job started; replies of older ones are dropped.
    pub generation: u64,
    pub error: Option<String>,
    /// What the last import did, window by window.
    pub imported: Vec<ImportedWindow>,
    /// The job generation of the last import (the window closes once after it).
    pub import_generation: Option<u64>,
}

impl BagState {
    /// The bag's first log time (ns): the GUI shows times from here.
    pub fn start_ns(&self) -> u64 {
        self.timeline
            .as_ref()
            .map(|t| t.start_ns)
            .or_else(|| self.summary.as_ref().and_then(|s| s.start_ns))
            .unwrap_or(0)
    }

    /// Ticked windows, in time order.
    pub fn used_windows(&self) -> Vec<(u64, u64)> {
        let mut w: Vec<(u64, u64)> = self
            .windows
            .iter()
            .filter(|w| w.used && w.to_ns > w.from_ns)
            .map(|w| (w.from_ns, w.to_ns))
            .collect();
        w.sort();
        w
    }

    /// Whether a job runs.
    pub fn busy(&self) -> bool {
        self.job.is_some()
    }
}

/// Guesses which LaserScan topic is which lidar from names (`pos`, `lms`,
/// `sick` / `acq`, `urg`, `hokuyo`), else the first two in order.
pub fn guess_topics(summary: &BagSummary) -> Option<TopicPair> {
    let names: Vec<&str> = summary
        .laser_scans
        .iter()
        .filter(|t| t.messages > 0)
        .map(|t| t.name.as_str())
        .collect();
    let has = |n: &str, keys: &[&str]| {
        let n = n.to_ascii_lowercase();
        keys.iter().any(|k| n.contains(k))
    };
    let positioning = names
        .iter()
        .find(|n| has(n, &["posit", "lms", "sick", "front", "level"]))
        .or(names.first())?;
    let acquisition = names
        .iter()
        .filter(|n| *n != positioning)
        .find(|n| has(n, &["acqui", "urg", "hokuyo", "tilt", "pitch"]))
        .or_else(|| names.iter().find(|n| *n != positioning))
        .unwrap_or(positioning);
    Some(TopicPair {
        positioning: positioning.to_string(),
        acquisition: acquisition.to_string(),
    })
}
