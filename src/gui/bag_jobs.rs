//! What the bag jobs compute, as plain functions over the core's
//! `bag::import` (the CLI's `topics` and `import` call the same).

use std::path::Path;
use std::sync::atomic::AtomicBool;

use crate::bag::import::{
    import_windows, summarise, timeline, BagSummary, Control, ImportedWindow, Timeline, TopicPair,
};
use crate::bag::still::StillParams;

/// Most frames per lidar the GUI keeps in an imported capture (as the CLI's default).
pub const BAG_MAX_FRAMES: usize = 500;

fn bag_control<'a>(progress: &'a dyn Fn(f64), cancel: &'a AtomicBool) -> Control<'a> {
    Control::new(progress, Some(cancel))
}

/// Opens a bag and summarises its LaserScan topics (the CLI's `topics`).
pub fn bag_open(
    path: &Path,
    progress: &dyn Fn(f64),
    cancel: &AtomicBool,
) -> Result<BagSummary, String> {
    let mut bag = crate::bag::open_bag(path).map_err(|e| e.to_string())?;
    summarise(bag.as_mut(), &mut bag_control(progress, cancel)).map_err(|e| e.to_string())
}

/// The timeline of two topics and their still windows (the CLI's `import` without a window).
pub fn bag_scan(
    path: &Path,
    topics: &TopicPair,
    progress: &dyn Fn(f64),
    cancel: &AtomicBool,
) -> Result<Timeline, String> {
    let mut bag = crate::bag::open_bag(path).map_err(|e| e.to_string())?;
    timeline(
        bag.as_mut(),
        topics,
        &StillParams::default(),
        &mut bag_control(progress, cancel),
    )
    .map_err(|e| e.to_string())
}

/// Writes the windows as capture directories under `out` (the CLI's `import`).
pub fn bag_import(
    path: &Path,
    topics: &TopicPair,
    windows: &[(u64, u64)],
    out: &Path,
    progress: &dyn Fn(f64),
    cancel: &AtomicBool,
) -> Result<Vec<ImportedWindow>, String> {
    let mut bag = crate::bag::open_bag(path).map_err(|e| e.to_string())?;
    import_windows(
        bag.as_mut(),
        topics,
        windows,
        out,
        BAG_MAX_FRAMES,
        false,
        &mut bag_control(progress, cancel),
    )
    .map_err(|e| e.to_string())
}
