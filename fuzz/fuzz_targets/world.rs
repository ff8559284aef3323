//! The world parser and validator on arbitrary text: never a panic; a world that parses
//! round-trips through its JSON form, and its steady state (within a digit budget) and a
//! small render keep the exact ledger.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tprf::line::steady::steady_state_within;
use tprf::{Budget, Exact};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(world) = tprf::io::parse_world(text) else {
        return;
    };
    let again = tprf::io::json::to_json(world.spec()).expect("a world serialises");
    assert_eq!(
        tprf::io::parse_world(&again).expect("a written world reads back"),
        world
    );
    if let Ok(s) = steady_state_within(&world, 200) {
        assert_eq!(s.ledger.emitted, s.ledger.absorbed() + s.ledger.escaped());
    }
    let budget = Budget::new()
        .with_max_bounces(6)
        .with_max_events(2_000)
        .with_max_terms(2_000);
    if let Ok(r) = tprf::line::render::<Exact>(&world, &budget) {
        assert!(num_traits::Zero::is_zero(&r.ledger.imbalance()));
        if let Ok(report) = tprf::io::RenderReport::new(world.name(), &budget, &r, None) {
            let _ = tprf::io::json::to_json(&report);
        }
    }
});
