//! `dual-lidar-calib`: the command line (and, later, the GUI entry).

fn main() {}
