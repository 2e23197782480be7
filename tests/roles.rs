//! The mission as data: every part of a mission asks the roles (`MissionSetup::roles`) who
//! carries from where and who hands to whom, never the UAVs' index. Flying the paper's relay
//! with the file's two UAVs in the other order, and the roles saying which carries first,
//! must be the same relay: any "UAV i hands to i + 1" left in the planner, coordinator,
//! referee, UAV software, traffic rules or safety monitor would make the two runs differ.

use serde_json::Value;
use skyrelay::mission::{MissionSetup, OutcomeKind, Roles, run_plain};

/// `setup` with the UAV at index `k` moved to index `place[k]` (its radio profile with it)
/// and the roles following them: the carrying order is unchanged.
fn reordered(setup: &MissionSetup, place: &[usize]) -> MissionSetup {
    let mut s = setup.clone();
    for (k, &p) in place.iter().enumerate() {
        s.uavs[p] = setup.uavs[k].clone();
        s.links[p] = setup.links[k].clone();
    }
    s.roles = Roles::chain(place.to_vec()).expect("a permutation");
    s
}

/// The per-UAV lists of a reordered run's summary put back in the first run's order.
fn in_first_order(mut v: Value, place: &[usize]) -> Value {
    let uavs = v["uavs"].as_array().expect("a list");
    v["uavs"] = Value::Array(place.iter().map(|&p| uavs[p].clone()).collect());
    v
}

fn assert_same_relay(setup: &MissionSetup, place: &[usize]) {
    let first = run_plain(setup).expect("runs");
    let second = run_plain(&reordered(setup, place)).expect("runs");
    assert_eq!(first.outcome, OutcomeKind::Completed, "{}", first.reason);
    let a = serde_json::to_value(&first).expect("json");
    let b = in_first_order(serde_json::to_value(&second).expect("json"), place);
    for key in a.as_object().expect("an object").keys() {
        assert_eq!(a[key], b[key], "`{key}` differs with the UAVs reordered");
    }
}

#[test]
fn the_paper_relay_is_the_same_whichever_index_the_first_carrier_has() {
    assert_same_relay(&MissionSetup::paper(), &[1, 0]);
}

#[test]
fn a_mid_air_handover_is_the_same_whichever_index_the_first_carrier_has() {
    let setup =
        skyrelay::scenario::from_toml_str("[handover]\nmode = \"mid-air\"\n", "mid-air-reordered")
            .expect("valid");
    assert_same_relay(&setup, &[1, 0]);
}

#[test]
fn a_three_uav_relay_is_the_same_with_its_middle_carrier_first_in_the_file() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/three-uav.toml"
    ))
    .expect("three-uav.toml");
    let setup = skyrelay::scenario::from_toml_str(&text, "three-uav").expect("valid");
    assert_same_relay(&setup, &[2, 0, 1]);
}

#[test]
fn roles_for_another_number_of_uavs_are_refused_naming_the_key() {
    let mut setup = MissionSetup::paper();
    setup.roles = Roles::relay(3).expect("three");
    let err = setup.validate().expect_err("three roles, two UAVs");
    assert!(err.to_string().contains("uav"), "{err}");
    assert!(err.to_string().contains("roles are for 3 UAVs"), "{err}");
}

/// The file's key: the `[[uav]]` list in the other order and `handover.order` naming the
/// carriers as the paper has them is the paper's relay.
#[test]
fn handover_order_in_a_file_flies_the_relay_in_that_order() {
    let text = r#"
[[uav]]
name = "uav2"
home = [0, 20, 0.5]

[[uav]]
name = "uav1"
home = [0, 0, 0.5]

[handover]
order = ["uav1", "uav2"]
"#;
    let paper = MissionSetup::paper();
    let setup = skyrelay::scenario::from_toml_str(text, &paper.name).expect("valid");
    assert_eq!(setup.roles, Roles::chain(vec![1, 0]).expect("a chain"));
    let a = serde_json::to_value(run_plain(&paper).expect("runs")).expect("json");
    let b = in_first_order(
        serde_json::to_value(run_plain(&setup).expect("runs")).expect("json"),
        &[1, 0],
    );
    assert_eq!(a, b);
}
