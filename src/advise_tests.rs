//! Tests of the next-placement advice.

use super::*;
use crate::sim::{paper_placements, simulate, SimConfig};

#[test]
fn a_turned_placement_helps_a_single_level_one() {
    let sim = simulate(&SimConfig {
        frames: 1,
        noise: false,
        target_placements: Some(vec![paper_placements()[0]]),
        ..SimConfig::paper()
    })
    .unwrap();
    let setup = AdviceSetup::for_simulation(&sim, 20, false);
    let current: Vec<_> = sim.captures.iter().map(|c| c.world_from_target).collect();
    let advice = next_placement(
        &setup,
        &sim.positioning_from_acquisition,
        &current,
        RefineMode::Level,
    )
    .unwrap();
    assert!(!advice.is_empty());
    let best = &advice[0];
    let (_, before) = best.largest_before.unwrap();
    assert!(best.largest_after.1 < before, "{}", best.words);
    assert!(best.words.contains("largest bound"), "{}", best.words);
    for pair in advice.windows(2) {
        assert!(pair[0].largest_after.1 <= pair[1].largest_after.1);
    }
    // The bound before matches the simulator's own for the same placement.
    let b = current_bound(
        &setup,
        &sim.positioning_from_acquisition,
        &current,
        RefineMode::Level,
    )
    .unwrap();
    let own = crate::sim::cramer_rao_bound(&sim, 20, RefineMode::Level, false).unwrap();
    for i in [0, 1, 3, 4, 5] {
        let (x, y) = (b.sigma[i].unwrap(), own.sigma[i].unwrap());
        assert!((x / y - 1.0).abs() < 1e-9, "axis {i}: {x} vs {y}");
    }
}
