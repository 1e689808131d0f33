//! System file dialogs (rfd), run on a worker thread. Every dialog has a
//! typed-path field beside it: under a bare X server (no portal, no zenity)
//! rfd answers `None` at once.

use std::path::PathBuf;

use super::command::DialogPurpose;

/// Shows the dialog for `purpose` and waits for the answer (call off the UI thread).
pub fn pick(purpose: DialogPurpose) -> Option<PathBuf> {
    let json = |d: rfd::FileDialog| d.add_filter("JSON", &["json"]);
    let scans = |d: rfd::FileDialog| d.add_filter("Scan files", &["json", "csv"]);
    let d = rfd::FileDialog::new();
    match purpose {
        DialogPurpose::CaptureDir => d.set_title("Open a capture directory").pick_folder(),
        DialogPurpose::PositioningFile => {
            scans(d.set_title("Positioning lidar scan file")).pick_file()
        }
        DialogPurpose::AcquisitionFile => {
            scans(d.set_title("Acquisition lidar scan file")).pick_file()
        }
        DialogPurpose::RoughFile => json(d.set_title("Rough pose file")).pick_file(),
        DialogPurpose::OpenSession => json(d.set_title("Open a session")).pick_file(),
        DialogPurpose::SaveSession => json(d.set_title("Save the session"))
            .set_file_name("session.json")
            .save_file(),
        DialogPurpose::ExportResult => json(d.set_title("Export the result"))
            .set_file_name("calibration.json")
            .save_file(),
        DialogPurpose::ExportAs => d
            .set_title("Export for the robot stack")
            .set_file_name("rig.urdf")
            .save_file(),
        DialogPurpose::BagFile => d
            .set_title("Open a ROS bag")
            .add_filter("ROS bags", &["bag", "mcap", "db3"])
            .pick_file(),
        DialogPurpose::BagFolder => d
            .set_title("Open a rosbag2 directory (with metadata.yaml)")
            .pick_folder(),
        DialogPurpose::BagOutDir => d.set_title("Where the imported captures go").pick_folder(),
        DialogPurpose::LiveOutDir => d.set_title("Where new live captures go").pick_folder(),
        DialogPurpose::DriveAcquisition => scans(d.set_title("The drive's acquisition scans"))
            .add_filter("JSON lines", &["jsonl"])
            .pick_file(),
        DialogPurpose::DrivePositioning => scans(d.set_title("The drive's positioning scans"))
            .add_filter("JSON lines", &["jsonl"])
            .pick_file(),
        DialogPurpose::DriveTrajectory => d
            .set_title("The positioning lidar's trajectory (TUM, or a ROS bag)")
            .add_filter("TUM trajectory", &["tum", "txt"])
            .add_filter("ROS bags", &["bag", "mcap", "db3"])
            .pick_file(),
        DialogPurpose::DriveCalibration => {
            json(d.set_title("The calibration's result file")).pick_file()
        }
        DialogPurpose::DriveCloud => d
            .set_title("Export the calibrated cloud")
            .add_filter("Point cloud", &["ply", "pcd"])
            .set_file_name("cloud.ply")
            .save_file(),
    }
}
