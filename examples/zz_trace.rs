use skyrelay::mission::{MissionParts, MissionPlanner, MissionSetup, UavEvent};
use skyrelay::scenario::Scenario;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seed = args[2].clone();
    let sc = Scenario::load_with_overrides(&args[1], &[("seed", seed.as_str())]).unwrap();
    let setup = MissionSetup::from_scenario(&sc);
    let plan = MissionPlanner::new(&setup).unwrap().plan_all().unwrap();
    let mut parts = MissionParts::new(&setup, plan).unwrap();
    let mut n = 0;
    parts.run_to_end(&mut |v| {
        for r in v.reports {
            for e in &r.events {
                if matches!(e, UavEvent::HoldStarted{..} | UavEvent::HoldEnded{..} | UavEvent::Replanned{..} | UavEvent::ReplanFailed{..} | UavEvent::PhaseChanged{..}) && n < 60 {
                    n += 1;
                    let p: Vec<String> = v.reports.iter().map(|q| format!("uav{} {:?} p=[{:.2},{:.2},{:.2}] hold={} gw={:?}", q.uav, q.phase, q.state.position_ned.x, q.state.position_ned.y, q.state.position_ned.z, q.holding, q.traffic.giving_way_to)).collect();
                    println!("t={:.2} uav{} {:?}\n    {}", r.time_s, r.uav, e, p.join("\n    "));
                }
            }
        }
    });
}
