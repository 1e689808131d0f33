//! Automatic assignment of tilted placements (issue 7, section 5): in
//! tilted mode (`AssignParams::tilted()`) the positioning corner need not
//! be square and no face need be vertical or horizontal; the three
//! acquisition cuts are checked against the face planes fitted through the
//! positioning cuts under the rough pose. On the simulator's tilted
//! placements (paper rig and random rigs, 6 placements each) every capture
//! must be assigned right; level placements too, in tilted mode.

mod assign_robust_common;

use assign_robust_common::{run_rig, Tally};
use dual_lidar_calib::assign::AssignParams;
use dual_lidar_calib::segment::SegmentParams;
use dual_lidar_calib::sim::SimConfig;

fn tilted_corpus(seeds: std::ops::Range<u64>, params: &AssignParams, tilted: bool) -> Tally {
    let mut tally = Tally::default();
    for seed in seeds {
        let config = SimConfig {
            seed,
            frames: [20, 60][(seed % 2) as usize],
            placements: 6,
            paper: seed.is_multiple_of(3),
            tilted,
            ..SimConfig::paper()
        };
        tally.merge(&run_rig(
            &format!("rig {seed} (tilted {tilted})"),
            config,
            &SegmentParams::default(),
            params,
        ));
    }
    tally
}

fn assert_all_right(name: &str, t: &Tally) {
    println!("{}", t.line(name));
    for n in &t.notes {
        println!("  {n}");
    }
    assert_eq!(t.wrong, 0, "{name}: wrong assignments returned");
    assert_eq!(t.refused, 0, "{name}: in-view captures refused");
    assert!(
        t.in_view >= 60,
        "{name}: only {} captures in view",
        t.in_view
    );
}

#[test]
fn tilted_placements_are_assigned_right_in_tilted_mode() {
    let t = tilted_corpus(0..12, &AssignParams::tilted(), true);
    assert_all_right("tilted placements, tilted mode", &t);
}

#[test]
fn level_placements_are_assigned_right_in_tilted_mode_too() {
    let t = tilted_corpus(100..110, &AssignParams::tilted(), false);
    assert_all_right("level placements, tilted mode", &t);
}

/// 40 rigs × 6 tilted placements (`-- --ignored`): the figure quoted in the report.
#[test]
#[ignore]
fn many_tilted_placements_are_assigned_right_in_tilted_mode() {
    let t = tilted_corpus(1000..1040, &AssignParams::tilted(), true);
    println!("{}", t.line("40 rigs of tilted placements, tilted mode"));
    for n in &t.notes {
        println!("  {n}");
    }
    assert_eq!(t.wrong, 0);
    assert!(t.rate() >= 0.99, "{:.1} %", 100.0 * t.rate());
}

#[test]
fn level_mode_never_assigns_a_tilted_placement_wrong() {
    let t = tilted_corpus(200..210, &AssignParams::default(), true);
    println!("{}", t.line("tilted placements, level mode"));
    for n in &t.notes {
        println!("  {n}");
    }
    assert_eq!(t.wrong, 0, "level mode assigned a tilted placement wrong");
}
