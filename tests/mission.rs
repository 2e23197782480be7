//! Behaviour tests of the relay mission, through the plain runner.

use skyrelay::mission::{MissionParts, MissionPlanner, MissionSetup, MissionSummary, run_plain};
use skyrelay::scenario::Scenario;

fn scenario(name: &str, overrides: &[(&str, &str)]) -> Scenario {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::load_with_overrides(&path, overrides).expect("scenario loads")
}

fn show(s: &MissionSummary) {
    let mut v = serde_json::to_value(s).expect("json");
    let n = v["safety"]["collisions"].as_array().map_or(0, |a| a.len());
    v["safety"]["collisions"] = serde_json::json!(n);
    println!("{}", serde_json::to_string_pretty(&v).expect("json"));
}

fn debug_scenario() -> Scenario {
    let which = std::env::var("WHICH").unwrap_or_else(|_| "paper-test1".into());
    let sets = std::env::var("SETS").unwrap_or_default();
    let pairs: Vec<(String, String)> = sets
        .split(';')
        .filter(|s| !s.is_empty())
        .filter_map(|kv| {
            kv.split_once('=')
                .map(|(k, v)| (k.to_string(), v.to_string()))
        })
        .collect();
    let refs: Vec<(&str, &str)> = pairs
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    scenario(&which, &refs)
}

#[test]
#[ignore]
fn debug_print() {
    show(&run_plain(&debug_scenario()).expect("runs"));
}

#[test]
#[ignore]
fn debug_trace() {
    let setup = MissionSetup::from_scenario(&debug_scenario());
    let planner = MissionPlanner::new(&setup).expect("planner");
    let plan = planner.plan_all().expect("plan");
    let mut parts = MissionParts::new(&setup, plan).expect("parts");
    parts.run_to_end(&mut |k, reports| {
        if k % 100 == 0 {
            for r in reports {
                println!(
                    "t={:.1} uav{} {:?} pos {:.2?} ref {:.2?} err {:.2} est {:.3} att {} grip {}",
                    r.time_s,
                    r.uav,
                    r.phase,
                    r.state.position_ned,
                    r.reference.position_ned,
                    r.position_error_m,
                    r.payload_estimate_kg,
                    r.attached,
                    r.gripper_closed
                );
            }
        }
        for r in reports {
            for e in &r.events {
                println!("EVENT uav{} {:?}", r.uav, e);
            }
        }
    });
}
