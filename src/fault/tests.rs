//! The fault windows and the fault streams' seeding.

use super::*;
use rand::Rng;

#[test]
fn a_window_is_half_open_and_its_progress_ramps() {
    let w = Window {
        start_s: 10.0,
        end_s: 12.0,
    };
    assert!(!w.contains(9.999) && w.contains(10.0) && w.contains(11.999));
    assert!(!w.contains(12.0));
    assert_eq!(w.progress(11.0), 0.5);
    assert_eq!(w.progress(20.0), 1.0);
}

#[test]
fn fault_streams_differ_from_each_other_and_repeat_for_the_same_seed() {
    let draw = |i, lane| fault_rng(7, i, lane).random::<u64>();
    assert_eq!(draw(0, 0), draw(0, 0));
    assert_ne!(draw(0, 0), draw(1, 0));
    assert_ne!(draw(0, 0), draw(0, 1));
    let mut radio = ChaCha8Rng::seed_from_u64(7);
    radio.set_stream(1);
    assert_ne!(draw(0, 0), radio.random::<u64>(), "not the radio's stream");
}
