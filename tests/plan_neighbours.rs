//! The nearest-neighbour index changes how fast a plan is found, never the plan: the grid's
//! plans equal those of a scan of every node (`neighbours = "brute-force"`), and the paper
//! legs' plans equal those of the planner before the shell-searching grid (digests recorded
//! from that version, commit 187fa8c; those with shortcutting from the current shortcut pass).

use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use skyrelay::mission::MissionPlanner;
use skyrelay::plan::{NeighbourIndex, Plan, PlannerConfig, PlannerKind, plan, plan_to_length};
use skyrelay::world::{PaperMission, World};

fn config(kind: PlannerKind, shortcut: bool, neighbours: NeighbourIndex) -> PlannerConfig {
    PlannerConfig {
        kind,
        shortcut,
        neighbours,
        ..PlannerConfig::default()
    }
}

/// FNV-1a over the bits of every waypoint, the iteration count and the node count.
fn mix(h: &mut u64, v: u64) {
    *h ^= v;
    *h = h.wrapping_mul(0x100000001b3);
}

fn digest_plan(h: &mut u64, p: &Plan) {
    for w in &p.waypoints_ned {
        mix(h, w.x.to_bits());
        mix(h, w.y.to_bits());
        mix(h, w.z.to_bits());
    }
    mix(h, p.iterations as u64);
    mix(h, p.nodes as u64);
}

/// Digest of the paper legs planned with seeds `0..seeds`, one RNG per seed for all six legs.
fn paper_digest(c: &PlannerConfig, seeds: u64) -> u64 {
    let world = World::paper_scene();
    let mut h = 0xcbf29ce484222325u64;
    for seed in 0..seeds {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for leg in PaperMission::default().legs() {
            match plan(c, &world, leg.start_ned, leg.goal_ned, &mut rng) {
                Ok(p) => digest_plan(&mut h, &p),
                Err(_) => mix(&mut h, 7),
            }
        }
    }
    h
}

#[test]
fn paper_plans_are_those_of_the_planner_before_the_shell_grid() {
    // Without shortcutting: recorded at commit 187fa8c (old grid), 40 seeds, by the same
    // digest. With shortcutting: recorded when the shortcut pass became the vertex
    // subsequence + partial shortcuts + corner cutting of `src/plan/shortcut.rs` (the trees,
    // hence the paths it starts from, are those pinned by the rows without it).
    let expected = [
        (PlannerKind::Rrt, false, 0x70a4e45efdf6dc39u64),
        (PlannerKind::Rrt, true, 0x0cd41b6cea768c44u64),
        (PlannerKind::RrtConnect, false, 0xcd7b9933e3192a34u64),
        (PlannerKind::RrtConnect, true, 0x92e217368baa7c25u64),
        (PlannerKind::RrtStar, false, 0x7b8387813ebf126au64),
        (PlannerKind::RrtStar, true, 0x928a9617dbe7c211u64),
    ];
    for (kind, shortcut, digest) in expected {
        let seeds = if kind == PlannerKind::RrtStar { 4 } else { 40 };
        let got = paper_digest(&config(kind, shortcut, NeighbourIndex::Grid), seeds);
        assert_eq!(got, digest, "{kind} shortcut={shortcut}: {got:#018x}");
    }
}

#[test]
fn grid_and_brute_force_give_the_same_plans_on_the_paper_legs() {
    let world = World::paper_scene();
    for kind in PlannerKind::ALL {
        for seed in 0..4u64 {
            for leg in PaperMission::default().legs() {
                let mut a = ChaCha8Rng::seed_from_u64(seed);
                let mut b = ChaCha8Rng::seed_from_u64(seed);
                let grid = plan(
                    &config(kind, true, NeighbourIndex::Grid),
                    &world,
                    leg.start_ned,
                    leg.goal_ned,
                    &mut a,
                );
                let brute = plan(
                    &config(kind, true, NeighbourIndex::BruteForce),
                    &world,
                    leg.start_ned,
                    leg.goal_ned,
                    &mut b,
                );
                assert_eq!(grid, brute, "{kind} seed {seed} {} -> {}", leg.from, leg.to);
            }
        }
    }
}

#[test]
fn grid_and_brute_force_give_the_same_plans_on_every_scenarios_mission_legs() {
    let mut files: Vec<_> = std::fs::read_dir("scenarios")
        .expect("scenarios/")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5);
    for f in files {
        let setup = skyrelay::scenario::load(&f).expect("scenario");
        let planner = MissionPlanner::new(&setup).expect("planner");
        for id in planner.legs() {
            if planner.is_team_transport(id) {
                // Planned for the team's footprint in its own query (tests/team_lift.rs).
                continue;
            }
            let (world, start, goal) = planner.leg_query(id);
            let grid = PlannerConfig {
                neighbours: NeighbourIndex::Grid,
                ..setup.planner.clone()
            };
            let brute = PlannerConfig {
                neighbours: NeighbourIndex::BruteForce,
                ..setup.planner.clone()
            };
            let run = |c: &PlannerConfig| {
                let mut rng = ChaCha8Rng::seed_from_u64(setup.seed);
                rng.set_stream(planner.leg_stream(id));
                plan(c, &world, start, goal, &mut rng).expect("plan")
            };
            let p = run(&grid);
            assert_eq!(p, run(&brute), "{} {id:?}", f.display());
            // The query is the mission's: plan_leg plans the same path (plus its level moves).
            let leg = planner.plan_leg(id).expect("leg");
            let inner: Vec<DVec3> = leg
                .waypoints_ned
                .iter()
                .copied()
                .filter(|w| p.waypoints_ned.contains(w))
                .collect();
            assert_eq!(inner, p.waypoints_ned, "{} {id:?}", f.display());
            assert!(leg.waypoints_ned.len() <= p.waypoints_ned.len() + 1);
        }
    }
}

#[test]
fn plan_to_length_stops_once_rrt_star_is_that_short() {
    let world = World::paper_scene();
    let m = PaperMission::default();
    let c = config(PlannerKind::RrtStar, false, NeighbourIndex::Grid);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let full = plan(&c, &world, m.home1_ned, m.take_ned, &mut rng).expect("path");
    // A target between the first solution's length and the 1500-iteration result.
    let target = full.length_m() * 1.02;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let early =
        plan_to_length(&c, &world, m.home1_ned, m.take_ned, target, &mut rng).expect("path");
    assert!(
        early.length_m() <= target,
        "{} > {target}",
        early.length_m()
    );
    assert!(
        early.iterations < full.iterations,
        "{} vs {}",
        early.iterations,
        full.iterations
    );
    // Unreachable target: runs to max_iterations.
    let c = PlannerConfig {
        max_iterations: 3000,
        ..c
    };
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let never = plan_to_length(&c, &world, m.home1_ned, m.take_ned, 1.0, &mut rng).expect("path");
    assert_eq!(never.iterations, 3000);
}
