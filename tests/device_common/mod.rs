//! What the device tests share: the sample placement's frames and short timeouts.

use std::time::Duration;

use dual_lidar_calib::device::link::Timeouts;
use dual_lidar_calib::io::load_capture_dir;
use dual_lidar_calib::scan::{ScanFrame, SensorRole};

/// The frames of `role` in the bundled `placement_1`.
pub fn sample_frames(role: SensorRole) -> Vec<ScanFrame> {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_scans/paper/placement_1");
    let capture = load_capture_dir(&dir).unwrap().capture;
    match role {
        SensorRole::Positioning => capture.positioning.frames,
        SensorRole::Acquisition => capture.acquisition.frames,
    }
}

/// Timeouts short enough for tests, long enough for a loaded machine.
pub fn fast() -> Timeouts {
    Timeouts {
        connect: Duration::from_secs(2),
        reply: Duration::from_millis(700),
        stream: Duration::from_millis(700),
    }
}
