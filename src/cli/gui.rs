//! `dual-lidar-calib gui [CAPTURE_DIR...]`: opens the desktop GUI (also what
//! the binary does without a subcommand).

use std::path::PathBuf;

/// Arguments of `gui`.
#[derive(Debug, Default, clap::Args)]
pub struct GuiArgs {
    /// Capture directories to open (one per target placement).
    pub captures: Vec<PathBuf>,
    /// Rough pose file to read.
    #[arg(long)]
    pub rough: Option<PathBuf>,
    /// Solve each capture as soon as it is loaded and assigned.
    #[arg(long)]
    pub solve: bool,
    /// Do not reopen the last session on start (the session is still
    /// autosaved on quit, and the settings file still kept).
    #[arg(long)]
    pub no_restore: bool,
    /// Neither read nor write the GUI's settings file (recent captures,
    /// theme, autosaved session): a run that leaves no trace.
    #[arg(long)]
    pub no_config: bool,
    /// A ROS bag (file or rosbag2 directory) to open in the bag window.
    #[arg(long)]
    pub bag: Option<PathBuf>,
    /// A live positioning lidar to connect to (sick://HOST, hokuyo:///dev/ttyACM0, ...).
    #[arg(long)]
    pub positioning: Option<String>,
    /// A live acquisition lidar to connect to.
    #[arg(long)]
    pub acquisition: Option<String>,
    /// A drive directory (acquisition.json, trajectory.tum, positioning.json)
    /// to reconstruct in the drive check window, with --calibration.
    #[arg(long, requires = "calibration")]
    pub drive: Option<PathBuf>,
    /// The result file the drive is checked against (with --drive).
    #[arg(long)]
    pub calibration: Option<PathBuf>,
}

pub fn run(args: GuiArgs) -> anyhow::Result<()> {
    let config_dir = if args.no_config {
        None
    } else {
        dual_lidar_calib::gui::config::default_config_dir()
    };
    dual_lidar_calib::gui::run(dual_lidar_calib::gui::AppOptions {
        captures: args.captures,
        rough: args.rough,
        solve: args.solve,
        restore: !args.no_restore,
        config_dir,
        show_frame_time: true,
        bag: args.bag,
        live: (args.positioning.is_some() || args.acquisition.is_some())
            .then_some((args.positioning, args.acquisition)),
        drive: args.drive.map(|dir| {
            let positioning = dir.join("positioning.json");
            dual_lidar_calib::reconstruct::files::DriveFiles {
                acquisition: dir.join("acquisition.json"),
                positioning: positioning.exists().then_some(positioning),
                trajectory: dual_lidar_calib::trajectory::spec::TrajectorySpec::Tum(
                    dir.join("trajectory.tum"),
                ),
                calibration: args.calibration.clone().unwrap_or_default(),
                bag_topics: None,
            }
        }),
    })
}
