//! Issue 31: the load a team is for is one that no single default UAV can carry. The relay
//! given it (each carrier alone under it) does not deliver it, rigid or on a cable, and says
//! why; the same relay with a load one UAV can carry delivers it.

use skyrelay::mission::{MissionSummary, OutcomeKind, run_plain};
use skyrelay::scenario::from_toml_with_overrides;

fn relay_with(overrides: &[(&str, &str)]) -> MissionSummary {
    let setup = from_toml_with_overrides("", "relay-heavy", overrides).expect("loads");
    run_plain(&setup).expect("runs")
}

#[test]
fn the_relay_given_a_kilogram_no_default_uav_can_lift_does_not_deliver_it_and_says_why() {
    // 10 N of thrust less 0.3 kg × 9.81 m/s²: 0.72 kg at most, hovering.
    for attach in ["rigid", "cable"] {
        let s = relay_with(&[("payload.mass_kg", "1.0"), ("payload.attach", attach)]);
        assert_eq!(s.outcome, OutcomeKind::Failed, "{attach}: {}", s.reason);
        for uav in ["uav1", "uav2"] {
            let why = format!(
                "the 1.000 kg payload is heavier than {uav} can lift: carrying it takes 12.75 N, its rotors give at most 10.00 N"
            );
            assert!(s.reason.contains(&why), "{attach}: {}", s.reason);
        }
    }
    // The same relay with 0.5 kg, within one UAV's thrust, delivers it.
    let s = relay_with(&[("payload.mass_kg", "0.5")]);
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
}
