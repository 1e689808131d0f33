//! The simulator's real-rig effects (issue 7, section 8) from the outside:
//! the defaults keep every earlier simulation bit for bit.

use dual_lidar_calib::scan::json::to_json_string;
use dual_lidar_calib::sim::{paper_placements, simulate, SimConfig, Simulation};

/// FNV-1a (64 bit): a stable fingerprint of text.
fn fnv1a(hash: &mut u64, text: &str) {
    for b in text.bytes() {
        *hash ^= u64::from(b);
        *hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

/// Fingerprint of every scan, label list and target pose of a simulation.
fn fingerprint(sim: &Simulation) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325;
    fnv1a(&mut h, &format!("{:?}", sim.positioning_from_acquisition));
    fnv1a(&mut h, &format!("{:?}", sim.rough));
    for c in &sim.captures {
        fnv1a(&mut h, &to_json_string(&c.capture.positioning));
        fnv1a(&mut h, &to_json_string(&c.capture.acquisition));
        fnv1a(&mut h, &format!("{:?}", c.positioning_faces));
        fnv1a(&mut h, &format!("{:?}", c.acquisition_faces));
        fnv1a(&mut h, &format!("{:?}", c.world_from_target));
    }
    h
}

/// The configurations whose output must not change, with their fingerprints
/// computed before the realism effects were added.
fn baseline_cases() -> Vec<(&'static str, SimConfig, u64)> {
    vec![
        ("paper", SimConfig::paper(), 0x10c7_7aad_a6e8_20f9),
        (
            "paper noise-free, fixed placements",
            SimConfig {
                noise: false,
                frames: 2,
                target_placements: Some(paper_placements()),
                ..SimConfig::paper()
            },
            0x9eb7_dbde_2bb7_31de,
        ),
        (
            "random rig 5, tilted",
            SimConfig {
                seed: 5,
                paper: false,
                tilted: true,
                frames: 3,
                placements: 2,
                ..SimConfig::paper()
            },
            0xac84_0fac_871e_e79a,
        ),
        (
            "random rig 2, no clutter",
            SimConfig {
                seed: 2,
                paper: false,
                clutter: false,
                frames: 4,
                placements: 2,
                ..SimConfig::paper()
            },
            0xe0ef_440d_a9cd_4de7,
        ),
    ]
}

#[test]
fn default_simulations_are_unchanged_bit_for_bit() {
    let mut failures = Vec::new();
    for (name, config, expected) in baseline_cases() {
        let got = fingerprint(&simulate(&config).unwrap());
        println!("{name}: {got:#018x}");
        if got != expected {
            failures.push(format!("{name}: {got:#018x} != {expected:#018x}"));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

mod realism {
    use std::process::Command;

    use dual_lidar_calib::refine::RefineMode;
    use dual_lidar_calib::sim::{
        bound_from_beams, cramer_rao_bound_with, effective_sigma_m, labelled_beams,
        paper_placements, read_truth, simulate, write_simulation, BoundOptions, Realism, SimConfig,
    };

    fn paper_fixed(realism: Realism, frames: usize, noise: bool) -> SimConfig {
        SimConfig {
            frames,
            noise,
            target_placements: Some(paper_placements()),
            realism,
            ..SimConfig::paper()
        }
    }

    #[test]
    fn truth_records_the_realism_and_old_files_still_read() {
        let realism = Realism {
            range_offset_m: [0.008, -0.012],
            range_scale: [0.0, 0.001],
            footprint: true,
            incidence_noise: true,
            positioning_tilt_rad: [0.001, -0.002],
            face_angle_error_rad: [0.0017, -0.0017, 0.0009],
        };
        let sim = simulate(&paper_fixed(realism, 2, true)).unwrap();
        let dir = tempfile::tempdir().unwrap();
        write_simulation(dir.path(), &sim).unwrap();
        let path = dir.path().join("truth.json");
        let truth = read_truth(&path).unwrap();
        assert_eq!(truth.realism, realism);
        assert_eq!(truth.beam_divergence_rad, [0.015, 0.010]);
        let d = truth.world_from_positioning.to_homogeneous()
            - sim.world_from_positioning.to_homogeneous();
        assert!(d.norm() < 1e-12);
        for (t, c) in truth.placements.iter().zip(&sim.captures) {
            let d = t.positioning_from_target.to_homogeneous()
                - c.positioning_from_target.to_homogeneous();
            assert!(d.norm() < 1e-12);
        }
        // A truth file from before the realism effects: all off, P level.
        let mut json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let top = json.as_object_mut().unwrap();
        top.remove("realism");
        top.remove("world_from_positioning");
        for p in top["placements"].as_array_mut().unwrap() {
            p.as_object_mut().unwrap().remove("positioning_from_target");
        }
        std::fs::write(&path, json.to_string()).unwrap();
        let old = read_truth(&path).unwrap();
        assert!(old.realism.is_off());
        assert_eq!(old.world_from_positioning, nalgebra::Isometry3::identity());
        for t in &old.placements {
            assert_eq!(t.positioning_from_target, t.world_from_target);
        }
        // The bundled sample's truth still reads.
        let sample = concat!(env!("CARGO_MANIFEST_DIR"), "/sample_scans/paper/truth.json");
        assert!(read_truth(std::path::Path::new(sample))
            .unwrap()
            .realism
            .is_off());
    }

    #[test]
    fn bound_without_offsets_is_the_refinements_and_offsets_widen_it() {
        let sim = simulate(&paper_fixed(Realism::default(), 1, false)).unwrap();
        let frames = 100;
        let beams: Vec<_> = sim
            .captures
            .iter()
            .map(|c| labelled_beams(&sim, c))
            .collect();
        let sigma = [
            effective_sigma_m(&sim.positioning),
            effective_sigma_m(&sim.acquisition),
        ];
        for mode in [RefineMode::Level] {
            let old = bound_from_beams(
                &sim.positioning_from_acquisition,
                &beams,
                sigma,
                frames,
                mode,
                false,
            )
            .unwrap();
            let plain = cramer_rao_bound_with(
                &sim,
                &BoundOptions {
                    range_offsets: false,
                    ..BoundOptions::new(frames, mode)
                },
            )
            .unwrap();
            assert!(plain.range_offset_sigma_m.is_none());
            for i in 0..6 {
                match (old.sigma[i], plain.extrinsic.sigma[i]) {
                    (Some(a), Some(b)) => {
                        assert!((a / b - 1.0).abs() < 1e-5, "axis {i}: {a} vs {b}")
                    }
                    (None, None) => {}
                    other => panic!("axis {i}: {other:?}"),
                }
            }
            let with = cramer_rao_bound_with(&sim, &BoundOptions::new(frames, mode)).unwrap();
            let [p, a] = with.range_offset_sigma_m.unwrap();
            println!(
                "level, 3 paper placements x {frames} frames: x {:.2} -> {:.2} mm, pitch {:.2} -> {:.2} mrad, offset P {:.2} mm, A {:.2} mm",
                plain.extrinsic.sigma[0].unwrap() * 1e3,
                with.extrinsic.sigma[0].unwrap() * 1e3,
                plain.extrinsic.sigma[4].unwrap() * 1e3,
                with.extrinsic.sigma[4].unwrap() * 1e3,
                p * 1e3,
                a * 1e3
            );
            for i in [0, 1, 3, 4, 5] {
                assert!(
                    with.extrinsic.sigma[i].unwrap()
                        >= plain.extrinsic.sigma[i].unwrap() * (1.0 - 1e-9)
                );
            }
            // Level placements observe the offsets weakly: x's bound grows.
            assert!(with.extrinsic.sigma[0].unwrap() > 1.5 * plain.extrinsic.sigma[0].unwrap());
            assert!(p > 0.0 && a > 0.0 && a < 0.05);
        }
    }

    #[test]
    fn tilted_placements_observe_the_offsets_better_than_level_ones() {
        let frames = 100;
        let level = simulate(&SimConfig {
            noise: false,
            frames: 1,
            placements: 3,
            ..SimConfig::paper()
        })
        .unwrap();
        let tilted = simulate(&SimConfig {
            noise: false,
            frames: 1,
            placements: 5,
            tilted: true,
            ..SimConfig::paper()
        })
        .unwrap();
        let l =
            cramer_rao_bound_with(&level, &BoundOptions::new(frames, RefineMode::Level)).unwrap();
        let t = cramer_rao_bound_with(&tilted, &BoundOptions::new(frames, RefineMode::Full6Dof))
            .unwrap();
        let show = |name: &str, b: &dual_lidar_calib::sim::OffsetBound| {
            let s = b.extrinsic.sigma.map(|v| v.map_or(f64::NAN, |v| v * 1e3));
            let [p, a] = b.range_offset_sigma_m.unwrap().map(|v| v * 1e3);
            println!(
                "{name}: x {:.2} y {:.2} z {:.2} mm, roll {:.2} pitch {:.2} yaw {:.2} mrad, offsets P {p:.2} A {a:.2} mm",
                s[0], s[1], s[2], s[3], s[4], s[5]
            );
        };
        show("level, 3 random placements x 100", &l);
        show("6-DoF, 5 tilted placements x 100", &t);
        let (lo, to) = (
            l.range_offset_sigma_m.unwrap(),
            t.range_offset_sigma_m.unwrap(),
        );
        assert!(to[0] < lo[0] && to[1] < lo[1]);
    }

    #[test]
    fn incidence_noise_widens_the_bound() {
        let frames = 100;
        let ideal = simulate(&paper_fixed(Realism::default(), 1, false)).unwrap();
        let noisy_angles = simulate(&paper_fixed(
            Realism {
                incidence_noise: true,
                ..Realism::default()
            },
            1,
            false,
        ))
        .unwrap();
        let options = BoundOptions::new(frames, RefineMode::Level);
        let a = cramer_rao_bound_with(&ideal, &options).unwrap();
        let b = cramer_rao_bound_with(&noisy_angles, &options).unwrap();
        let model = cramer_rao_bound_with(
            &noisy_angles,
            &BoundOptions {
                per_beam_sigma: false,
                ..options
            },
        )
        .unwrap();
        for i in [0, 1, 3, 4, 5] {
            let (sa, sb) = (a.extrinsic.sigma[i].unwrap(), b.extrinsic.sigma[i].unwrap());
            assert!(sb > 1.1 * sa, "axis {i}: {sa} vs {sb}");
            assert!((model.extrinsic.sigma[i].unwrap() / sa - 1.0).abs() < 1e-9);
        }
    }

    fn bin() -> Command {
        Command::new(env!("CARGO_BIN_EXE_dual-lidar-calib"))
    }

    #[test]
    fn cli_draws_or_takes_the_effects_and_says_so() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("realistic");
        let run = bin()
            .args([
                "simulate",
                "--paper",
                "--frames",
                "3",
                "--realistic",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&run.stdout);
        assert!(
            run.status.success(),
            "{text}{}",
            String::from_utf8_lossy(&run.stderr)
        );
        for needle in [
            "range offset",
            "tilt",
            "face-angle",
            "footprint",
            "incidence",
        ] {
            assert!(text.contains(needle), "{needle}: {text}");
        }
        let truth = read_truth(&out.join("truth.json")).unwrap();
        assert!(truth.realism.footprint && truth.realism.incidence_noise);
        assert!(truth
            .realism
            .range_offset_m
            .iter()
            .all(|o| o.abs() <= 0.010));
        assert!(truth.realism.range_offset_m.iter().any(|o| *o != 0.0));

        let out = dir.path().join("explicit");
        let run = bin()
            .args([
                "simulate",
                "--paper",
                "--frames",
                "2",
                "--range-offset-positioning",
                "-0.015",
                "--range-offset-acquisition",
                "0.02",
                "--positioning-tilt-deg",
                "-0.2,0.3",
                "--face-angle-error-deg",
                "0.1,-0.1,0.05",
                "--incidence-noise",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&run.stdout);
        assert!(
            run.status.success(),
            "{text}{}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert!(
            text.contains("-15.00 mm") && text.contains("+20.00 mm"),
            "{text}"
        );
        let r = read_truth(&out.join("truth.json")).unwrap().realism;
        assert_eq!(r.range_offset_m, [-0.015, 0.02]);
        assert!((r.positioning_tilt_rad[0] - (-0.2f64).to_radians()).abs() < 1e-15);
        assert!((r.face_angle_error_rad[1] - (-0.1f64).to_radians()).abs() < 1e-15);
        assert!(!r.footprint && r.incidence_noise);

        let plain = bin()
            .args(["simulate", "--paper", "--frames", "1", "--out"])
            .arg(dir.path().join("plain"))
            .output()
            .unwrap();
        assert!(String::from_utf8_lossy(&plain.stdout).contains("real-rig effects: none"));
        let out = dir.path().join("tilted");
        let run = bin()
            .args([
                "simulate",
                "--paper",
                "--tilted",
                "--no-assignments",
                "--placements",
                "1",
                "--frames",
                "1",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(run.status.success());
        assert!(!out.join("placement_1").join("assignment.json").exists());
        let bad = bin()
            .args(["simulate", "--positioning-tilt-deg", "1", "--out"])
            .arg(dir.path().join("bad"))
            .output()
            .unwrap();
        assert!(!bad.status.success());
    }
}
