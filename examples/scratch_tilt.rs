use dual_lidar_calib::assign::Role;
use dual_lidar_calib::scan::SensorRole;
use dual_lidar_calib::sim::*;
use nalgebra::Isometry3;
fn main() {
    let truth = paper_truth_pose().to_isometry();
    let (pm, am) = (SensorModel::lms111(), SensorModel::urg04lx_ug01());
    let deg = std::f64::consts::PI / 180.0;
    for r in (-25..=25).step_by(5) {
        let mut line = format!("roll {r:+3}: ");
        for p in (-25..=25).step_by(5) {
            let mut best = (0usize, 0.0, 0.0);
            for dist10 in 14..40 {
                let mut pl = TargetPlacement::level(dist10 as f64 / 10.0, 0.0, 0.0);
                pl.tilt_roll_rad = r as f64 * deg;
                pl.tilt_pitch_rad = p as f64 * deg;
                let low = pl.lowest_z_m();
                pl.height_m = (-POSITIONING_HEIGHT_M - low).max(0.0);
                if pl.validate().is_err() { continue; }
                let scene = Scene::new(&pl.world_from_target(), true);
                let ps = labelled_scan(&scene, &pm, SensorRole::Positioning, &Isometry3::identity());
                let a = labelled_scan(&scene, &am, SensorRole::Acquisition, &truth);
                let ok = labels_in_order(&ps.faces, &[Role::HB, Role::HA]) && labels_in_order(&a.faces, &[Role::LB, Role::LC, Role::LA]);
                let fewest = role_counts(&ps.faces, &a.faces).iter().map(|x| x.1).min().unwrap();
                if ok && fewest > best.0 { best = (fewest, pl.distance_m, pl.height_m); }
            }
            line += &format!("{:3}@{:.1}/{:.2} ", best.0, best.1, best.2);
        }
        println!("{line}");
    }
}
