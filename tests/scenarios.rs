//! MissionSetup files: every shipped file loads and validates; malformed input gives the right
//! error (line and column for the parser's, the dotted path for the validator's).

use std::path::PathBuf;

use skyrelay::DVec3;
use skyrelay::estimate::EstimatorKind;
use skyrelay::frames::enu_to_ned;
use skyrelay::mission::MissionSetup;
use skyrelay::scenario::{HandoverMode, HandoverProtocol, ScenarioError};

fn scenario_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

fn shipped() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenario_dir())
        .expect("scenarios/ exists")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

fn load(name: &str) -> MissionSetup {
    skyrelay::scenario::load(scenario_dir().join(format!("{name}.toml")))
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The `Field` error of `text`, or a panic saying what came instead.
fn field_error(text: &str) -> (String, String) {
    match skyrelay::scenario::from_toml_str(text, "test") {
        Err(ScenarioError::Field { path, problem, .. }) => (path, problem),
        Err(other) => panic!("expected a field error, got {other}"),
        Ok(_) => panic!("expected a field error, the scenario validated:\n{text}"),
    }
}

fn assert_field(text: &str, want_path: &str, want_in_problem: &str) {
    let (path, problem) = field_error(text);
    assert_eq!(path, want_path, "problem was: {problem}");
    assert!(
        problem.contains(want_in_problem),
        "{path}: {problem} (wanted `{want_in_problem}`)"
    );
}

#[test]
fn every_shipped_scenario_loads_and_validates() {
    let files = shipped();
    let names: Vec<String> = files
        .iter()
        .map(|p| p.file_stem().expect("stem").to_string_lossy().into_owned())
        .collect();
    for required in [
        "paper-test1",
        "paper-test2",
        "paper-test3",
        "paper-test4",
        "paper-test5",
        "paper-delta3",
        "mid-air",
        "delay-500ms",
        "three-uav",
        "moving-obstacle",
        "mover-parks",
    ] {
        assert!(
            names.iter().any(|n| n == required),
            "scenarios/{required}.toml is missing"
        );
    }
    for file in &files {
        let s =
            skyrelay::scenario::load(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        assert!(
            !s.description.is_empty(),
            "{}: no description",
            file.display()
        );
        let text = std::fs::read_to_string(file).expect("read");
        assert!(
            text.starts_with('#'),
            "{}: must open with a comment saying what it reproduces",
            file.display()
        );
        assert!(
            text.contains("Reproduces"),
            "{}: the top comment says what it reproduces",
            file.display()
        );
        assert!(
            text.contains("Values"),
            "{}: the top comment says where values come from",
            file.display()
        );
    }
}

#[test]
fn every_scenario_is_documented_in_the_readme() {
    let readme =
        std::fs::read_to_string(scenario_dir().join("README.md")).expect("scenarios/README.md");
    for file in shipped() {
        let name = file
            .file_name()
            .expect("name")
            .to_string_lossy()
            .into_owned();
        assert!(readme.contains(&name), "README.md does not mention {name}");
    }
}

#[test]
fn paper_tests_differ_from_test1_only_where_the_report_says() {
    let t1 = load("paper-test1");
    let t2 = load("paper-test2");
    let t5 = load("paper-test5");
    let t3 = load("paper-test3");
    let t4 = load("paper-test4");
    let d3 = load("paper-delta3");
    assert_eq!(t1.planner.delta_m, 5.0);
    assert_eq!(d3.planner.delta_m, 3.0);
    assert_eq!(t1.payload_mass_kg, 0.1);
    assert_eq!(t3.payload_mass_kg, 0.15);
    assert_eq!(t1.trajectory.total_time_s, 180.0);
    assert_eq!(t4.trajectory.total_time_s, 120.0);
    assert_eq!(t1.uavs[0].estimator.kind, EstimatorKind::Momentum);
    assert_eq!(t1.uavs[0].estimator.order, 1);
    assert_eq!(t2.uavs[0].estimator.order, 3);
    assert_eq!(t5.uavs[0].estimator.kind, EstimatorKind::None);
    assert_eq!(t1.uavs[0].control, t2.uavs[0].control);
    assert!(t1.attach_radius_m < t5.no_estimator_sag_m(0));
    for other in [&t2, &t3, &t4, &t5, &d3] {
        assert_eq!(other.seed, t1.seed);
        let places = |s: &MissionSetup| -> Vec<(String, DVec3, DVec3, DVec3)> {
            s.uavs
                .iter()
                .enumerate()
                .map(|(i, u)| (u.name.clone(), u.home_ned, s.pickup_of(i), s.drop_of(i)))
                .collect()
        };
        assert_eq!(places(other), places(&t1));
        let vehicles =
            |s: &MissionSetup| s.uavs.iter().map(|u| u.vehicle.clone()).collect::<Vec<_>>();
        assert_eq!(vehicles(other), vehicles(&t1));
        assert_eq!(other.handover, t1.handover);
    }
    assert_eq!(t3.trajectory, t1.trajectory);
    assert_eq!(t5.planner, t1.planner);
    let payload = |s: &MissionSetup| {
        (
            s.payload_mass_kg,
            s.pickup_ned,
            s.drop_ned,
            s.attach_radius_m,
            s.lift_m,
        )
    };
    assert_eq!(payload(&t2), payload(&t1));
    assert_eq!(t4.planner, t1.planner);
}

#[test]
fn shipped_scenarios_set_what_their_names_say() {
    let mid = load("mid-air");
    assert_eq!(mid.handover.mode, HandoverMode::MidAir);
    assert_eq!(mid.handover.protocol, HandoverProtocol::TwoPhase);
    assert_eq!(mid.links[0].latency_s, 0.1);
    assert_eq!(mid.links[1].latency_s, 1.0);
    let delay = load("delay-500ms");
    assert!(delay.links.iter().all(|l| l.latency_s == 0.5));
    let three = load("three-uav");
    assert_eq!(three.uavs.len(), 3);
    assert_eq!(three.pickup_of(1), three.drop_of(0));
    assert_eq!(three.pickup_of(2), three.drop_of(1));
    assert_eq!(three.drop_of(2), three.drop_ned);
    let moving = load("moving-obstacle");
    assert_eq!(moving.world.moving().len(), 2);
}

#[test]
fn moving_obstacles_stay_clear_of_blocks_homes_and_platform_points() {
    for name in ["moving-obstacle", "mover-parks"] {
        movers_stay_clear(&load(name));
    }
}

fn movers_stay_clear(s: &MissionSetup) {
    // Static-only world with the same blocks, to test the movers' bounding spheres against.
    let statics =
        skyrelay::world::World::new(*s.world.bounds(), s.world.obstacles().to_vec(), Vec::new())
            .expect("world");
    let mut points: Vec<DVec3> = s
        .uavs
        .iter()
        .enumerate()
        .flat_map(|(i, u)| [u.home_ned, s.pickup_of(i), s.drop_of(i)])
        .collect();
    points.push(s.drop_ned);
    for m in s.world.moving() {
        let bounding_m = match m.shape {
            skyrelay::world::Shape::Cylinder {
                radius_m,
                half_height_m,
            } => radius_m.hypot(half_height_m),
            skyrelay::world::Shape::Cuboid { half_extents } => half_extents.length(),
        };
        for k in 0..=600 {
            let t = 0.5 * k as f64;
            let c = m.center_at(t);
            assert!(
                statics.is_point_free(c, bounding_m),
                "{} meets a block at t = {t} s ({c})",
                m.name
            );
            for p in &points {
                assert!(
                    c.distance(*p) > bounding_m + 1.0,
                    "{} passes within 1 m of {p} at t = {t}",
                    m.name
                );
            }
        }
    }
}

#[test]
fn an_empty_file_is_the_paper_mission_in_ned() {
    let s = skyrelay::scenario::from_toml_str("", "paper").expect("defaults");
    assert_eq!(s.uavs[0].home_ned, DVec3::new(0.0, 0.0, -0.5));
    assert_eq!(s.pickup_of(0), DVec3::new(10.0, 17.0, -14.5));
    assert_eq!(s.handover.points_ned, vec![DVec3::new(15.0, 10.0, -16.5)]);
    assert_eq!(s.drop_of(1), DVec3::new(3.0, 10.0, -12.5));
    assert_eq!(s.physics_rate_hz, 1000.0);
    let clock = s.tick_clock().expect("the default grid");
    assert_eq!(clock.control_every_steps, 1);
    assert_eq!(clock.record_every_steps, 20);
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let text = "seed = 3\n[planner]\ndelta_m = = 5\n";
    match skyrelay::scenario::from_toml_str(text, "bad.toml") {
        Err(ScenarioError::Parse {
            file,
            line,
            column,
            message,
        }) => {
            assert_eq!(file, "bad.toml");
            assert_eq!(line, 3, "{message}");
            assert_eq!(column, 11, "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
    let shown = skyrelay::scenario::from_toml_str(text, "bad.toml")
        .expect_err("error")
        .to_string();
    assert!(shown.starts_with("bad.toml:3:11:"), "{shown}");
}

#[test]
fn wrong_type_reports_line_and_column() {
    match skyrelay::scenario::from_toml_str("[sim]\nphysics_rate_hz = \"fast\"\n", "t.toml") {
        Err(ScenarioError::Parse { line, column, .. }) => assert_eq!((line, column), (2, 19)),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn unknown_key_is_rejected_with_its_name() {
    for (text, key, line) in [
        ("[planner]\ndelta = 3\n", "delta", 2),
        ("seeed = 3\n", "seeed", 1),
        (
            "[[uav]]\nhome = [0, 0, 0.5]\ncolour = \"red\"\n",
            "colour",
            3,
        ),
        ("[vehicle]\nmass = 0.3\n", "mass", 2),
        ("[trajectory]\ntotal_time = 100\n", "total_time", 2),
    ] {
        match skyrelay::scenario::from_toml_str(text, "t.toml") {
            Err(ScenarioError::Parse {
                line: l, message, ..
            }) => {
                assert!(message.contains(key), "message for `{key}`: {message}");
                assert_eq!(l, line, "{message}");
            }
            other => panic!("expected unknown `{key}` to be rejected, got {other:?}"),
        }
    }
}

#[test]
fn unknown_enum_value_is_rejected() {
    assert!(matches!(
        skyrelay::scenario::from_toml_str("[handover]\nmode = \"teleport\"\n", "t"),
        Err(ScenarioError::Parse { line: 2, .. })
    ));
}

// One test per validation rule.

#[test]
fn negative_payload_mass_is_rejected() {
    assert_field(
        "[payload]\nmass_kg = -0.1\n",
        "payload.mass_kg",
        "must be > 0",
    );
}

#[test]
fn negative_vehicle_mass_is_rejected() {
    assert_field("[vehicle]\nmass_kg = -1.0\n", "vehicle.mass_kg", "-1");
}

#[test]
fn per_uav_vehicle_override_is_merged_and_validated() {
    let text = "[vehicle]\nmass_kg = 0.4\n[[uav]]\nhome = [0, 0, 0.5]\n[uav.vehicle]\nmax_thrust_n = 12.0\n\
                [[uav]]\nhome = [0, 20, 0.5]\n";
    let s = skyrelay::scenario::from_toml_str(text, "t").expect("valid");
    assert_eq!(s.uavs[0].vehicle.mass_kg, 0.4, "global value kept");
    assert_eq!(s.uavs[0].vehicle.max_thrust_n, 12.0, "override applied");
    let global = skyrelay::dynamics::QuadrotorParams {
        mass_kg: 0.4,
        ..Default::default()
    };
    assert_eq!(s.uavs[1].vehicle, global, "the global section alone");
    let bad =
        "[[uav]]\nhome = [0, 0, 0.5]\n[uav.vehicle]\nmass_kg = 0.0\n[[uav]]\nhome = [0, 20, 0.5]\n";
    assert_field(bad, "uav[0].vehicle.mass_kg", "> 0");
}

#[test]
fn control_rate_must_divide_the_physics_rate() {
    assert_field(
        "[sim]\ncontrol_rate_hz = 300\n",
        "sim.control_rate_hz",
        "must divide sim.physics_rate_hz",
    );
    assert_field("[sim]\nrecord_rate_hz = 0\n", "sim.record_rate_hz", "> 0");
    assert_field("[sim]\nphysics_rate_hz = 0\n", "sim.physics_rate_hz", "> 0");
    assert_field("[sim]\ntime_limit_s = 0\n", "sim.time_limit_s", "> 0");
}

#[test]
fn loss_outside_zero_one_is_rejected() {
    assert_field("[comms]\nloss = 1.5\n", "comms.loss", "[0, 1]");
    assert_field(
        "[[comms.link]]\nuav = \"uav2\"\nloss = -0.1\n",
        "comms.link[0].loss",
        "[0, 1]",
    );
}

#[test]
fn negative_latency_and_jitter_are_rejected() {
    assert_field("[comms]\nlatency_s = -0.1\n", "comms.latency_s", ">= 0");
    assert_field("[comms]\njitter_s = -1\n", "comms.jitter_s", ">= 0");
}

#[test]
fn a_link_must_name_a_known_uav_once() {
    assert_field(
        "[[comms.link]]\nuav = \"uav9\"\n",
        "comms.link[0].uav",
        "no UAV is named \"uav9\"",
    );
    assert_field(
        "[[comms.link]]\nuav = \"uav1\"\n[[comms.link]]\nuav = \"uav1\"\n",
        "comms.link[1].uav",
        "already has a link",
    );
}

#[test]
fn per_link_values_override_the_defaults() {
    let s = skyrelay::scenario::from_toml_str(
        "[comms]\nlatency_s = 0.2\nloss = 0.1\n[[comms.link]]\nuav = \"uav2\"\nlatency_s = 1.0\n",
        "t",
    )
    .expect("valid");
    assert_eq!(s.links[0].latency_s, 0.2);
    assert_eq!(s.links[1].latency_s, 1.0);
    assert_eq!(s.links[1].loss, 0.1, "unset keys inherit [comms]");
}

#[test]
fn an_outage_must_end_after_it_starts() {
    assert_field(
        "[[comms.outage]]\nuav = \"uav1\"\nfrom_s = 10\nto_s = 5\n",
        "comms.outage[0].to_s",
        "after from_s",
    );
    let s = skyrelay::scenario::from_toml_str(
        "[[comms.outage]]\nuav = \"uav2\"\nfrom_s = 10\nto_s = 15\n",
        "t",
    )
    .expect("valid");
    // The outage is uav2's link's, and only its.
    assert_eq!(s.links[1].outages_s, vec![(10.0, 15.0)]);
    assert!(s.links[0].outages_s.is_empty());
}

#[test]
fn fewer_than_two_uavs_is_rejected() {
    assert_field("[[uav]]\nhome = [0, 0, 0.5]\n", "uav", "at least 2 UAVs");
}

#[test]
fn duplicate_uav_names_are_rejected() {
    assert_field(
        "[[uav]]\nname = \"a\"\nhome = [0, 0, 0.5]\n[[uav]]\nname = \"a\"\nhome = [0, 20, 0.5]\n",
        "uav[1].name",
        "already the name of uav[0]",
    );
}

#[test]
fn wrong_number_of_handover_points_is_rejected() {
    let three = "[[uav]]\nhome = [0, 0, 0.5]\n[[uav]]\nhome = [0, 20, 0.5]\n[[uav]]\nhome = [20, 20, 0.5]\n";
    assert_field(three, "handover.points", "3 UAVs need 2 handover points");
    assert_field(
        "[handover]\npoints = []\n",
        "handover.points",
        "need 1 handover points",
    );
}

#[test]
fn a_home_inside_an_obstacle_names_the_obstacle() {
    // Block 7 spans ENU x 14.5..19.5, y 7.5..12.5, altitude 9.1..14.
    let text = "[[uav]]\nhome = [0, 0, 0.5]\n[[uav]]\nhome = [17, 10, 12]\n";
    assert_field(
        text,
        "uav[1].home",
        "inside obstacle \"block7\" (clearance 0.4 m)",
    );
}

#[test]
fn points_out_of_bounds_or_too_low_are_rejected() {
    assert_field(
        "[payload]\ndrop = [30, 3, 12.5]\n",
        "payload.drop",
        "out of bounds",
    );
    assert_field(
        "[payload]\npickup = [5, 5, 0.2]\n",
        "payload.pickup",
        "clearance",
    );
    assert_field(
        "[handover]\npoints = [[10, 15, 25]]\n",
        "handover.points[0]",
        "out of bounds",
    );
}

#[test]
fn homes_must_be_apart() {
    assert_field(
        "[[uav]]\nhome = [0, 0, 0.5]\n[[uav]]\nhome = [0.3, 0, 0.5]\n",
        "uav[1].home",
        "apart",
    );
}

#[test]
fn planner_and_trajectory_values_are_checked_by_their_modules() {
    assert_field("[planner]\ndelta_m = -1\n", "planner.delta_m", "got -1");
    assert_field("[planner]\ngoal_bias = 2.0\n", "planner.goal_bias", "");
    assert_field(
        "[trajectory]\ntotal_time_s = -5\n",
        "trajectory.total_time_s",
        "> 0",
    );
    assert_field("[trajectory]\npause_s = -1\n", "trajectory.pause_s", ">= 0");
}

#[test]
fn attach_radius_and_dsync_must_be_positive() {
    assert_field(
        "[payload]\nattach_radius_m = 0\n",
        "payload.attach_radius_m",
        "> 0",
    );
    assert_field("[handover]\ndsync_m = -1\n", "handover.dsync_m", "> 0");
}

#[test]
fn world_shapes_are_checked_and_converted_to_ned() {
    assert_field(
        "[[world.boxes]]\ncenter = [5, 5, 5]\nhalf_extents = [1, -1, 1]\n",
        "world.boxes[0].half_extents",
        "> 0",
    );
    assert_field(
        "[[world.cylinders]]\ncenter = [5, 5, 5]\nradius = 0\nheight = 2\n",
        "world.cylinders[0].radius",
        "> 0",
    );
    assert_field(
        "[[world.walls]]\nfrom = [1, 1]\nto = [1, 1]\nheight = 3\nthickness = 0.2\n",
        "world.walls[0].to",
        "length",
    );
    assert_field(
        "[world]\nbounds_min = [0, 0, 0]\nbounds_max = [22, -1, 22]\n",
        "world.bounds_max",
        "exceed",
    );
    // A long thin box along ENU x (east) at north = 5: in NED it lies along y (east).
    let s = skyrelay::scenario::from_toml_str(
        "[world]\npreset = \"empty\"\n[[world.boxes]]\nname = \"bar\"\ncenter = [11, 5, 5]\nhalf_extents = [10, 0.5, 0.5]\n",
        "t",
    )
    .expect("valid");
    assert!(
        !s.world
            .is_point_free(enu_to_ned(DVec3::new(20.0, 5.0, 5.0)), 0.1)
    );
    assert!(
        s.world
            .is_point_free(enu_to_ned(DVec3::new(5.0, 20.0, 5.0)), 0.1)
    );
    // A wall from ENU (2, 8) to (20, 8), 1 m to 6 m up.
    let s = skyrelay::scenario::from_toml_str(
        "[world]\npreset = \"empty\"\n[[world.walls]]\nfrom = [2, 8]\nto = [20, 8]\nbase_z = 1\nheight = 5\nthickness = 0.3\n",
        "t",
    )
    .expect("valid");
    assert_eq!(s.world.obstacles()[0].name, "wall1");
    assert!(
        !s.world
            .is_point_free(enu_to_ned(DVec3::new(15.0, 8.0, 3.0)), 0.1)
    );
    assert!(
        s.world
            .is_point_free(enu_to_ned(DVec3::new(15.0, 8.0, 7.0)), 0.1),
        "above the wall"
    );
    assert!(
        s.world
            .is_point_free(enu_to_ned(DVec3::new(15.0, 9.0, 3.0)), 0.1),
        "beside the wall"
    );
}

#[test]
fn duplicate_obstacle_names_are_rejected() {
    assert_field(
        "[[world.boxes]]\nname = \"block3\"\ncenter = [20, 20, 20]\nhalf_extents = [0.5, 0.5, 0.5]\n",
        "world.boxes[0].name",
        "\"block3\" is already the name of an obstacle of world.preset",
    );
}

#[test]
fn moving_obstacles_need_the_fields_of_their_motion() {
    assert_field(
        "[[world.moving]]\nshape = \"cylinder\"\nradius = 0.5\nheight = 2\nmotion = \"linear\"\nstart = [5, 5, 5]\n",
        "world.moving[0].velocity",
        "required",
    );
    assert_field(
        "[[world.moving]]\nshape = \"box\"\nradius = 0.5\nmotion = \"linear\"\nstart = [5, 5, 5]\nvelocity = [1, 0, 0]\n",
        "world.moving[0].radius",
        "does not apply",
    );
    assert_field(
        "[[world.moving]]\nshape = \"cylinder\"\nradius = 0.5\nheight = 2\nmotion = \"waypoints\"\npoints = [[1, 1, 1]]\nspeed = 1\n",
        "world.moving[0].points",
        "must be >= 2 and <= 1000 (waypoints), got 1",
    );
    assert_field(
        "[[world.moving]]\nshape = \"cylinder\"\nradius = 0.5\nheight = 2\nmotion = \"circular\"\norbit_center = [5, 5, 5]\norbit_radius = 2\n",
        "world.moving[0].angular_speed_deg_s",
        "required",
    );
}

#[test]
fn circular_motion_turns_the_right_way_in_ned() {
    // ENU: starts east of the centre (phase 0) and turns counter-clockwise seen from above,
    // so a quarter turn later it is north of the centre.
    let s = skyrelay::scenario::from_toml_str(
        "[[world.moving]]\nshape = \"cylinder\"\nradius = 0.5\nheight = 2\nmotion = \"circular\"\n\
         orbit_center = [10, 10, 5]\norbit_radius = 2\nangular_speed_deg_s = 90\n",
        "t",
    )
    .expect("valid");
    let m = &s.world.moving()[0];
    let close = |a: DVec3, b: DVec3| a.distance(b) < 1e-9;
    assert!(
        close(m.center_at(0.0), enu_to_ned(DVec3::new(12.0, 10.0, 5.0))),
        "{}",
        m.center_at(0.0)
    );
    assert!(
        close(m.center_at(1.0), enu_to_ned(DVec3::new(10.0, 12.0, 5.0))),
        "{}",
        m.center_at(1.0)
    );
}

// Overrides.

#[test]
fn overrides_go_through_the_same_validation() {
    let text = std::fs::read_to_string(scenario_dir().join("paper-test1.toml")).expect("read");
    let s = skyrelay::scenario::from_toml_with_overrides(
        &text,
        "t1",
        &[("planner.delta_m", "3"), ("seed", "42")],
    )
    .expect("valid");
    assert_eq!(s.planner.delta_m, 3.0);
    assert_eq!(s.seed, 42);
    let s = skyrelay::scenario::from_toml_with_overrides(
        &text,
        "t1",
        &[("planner.kind", "rrt-connect")],
    )
    .expect("bare string");
    assert_eq!(s.planner.kind, skyrelay::plan::PlannerKind::RrtConnect);
    match skyrelay::scenario::from_toml_with_overrides(&text, "t1", &[("planner.delta_m", "-1")]) {
        Err(ScenarioError::Field { path, .. }) => assert_eq!(path, "planner.delta_m"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn overrides_create_sections_and_index_uavs() {
    let text = "[[uav]]\nhome = [0, 0, 0.5]\n[[uav]]\nhome = [0, 20, 0.5]\n";
    let s = skyrelay::scenario::from_toml_with_overrides(
        text,
        "t",
        &[("uav.1.home", "[2, 20, 0.5]"), ("comms.latency_s", "0.25")],
    )
    .expect("valid");
    assert_eq!(s.uavs[1].home_ned, enu_to_ned(DVec3::new(2.0, 20.0, 0.5)));
    assert!(s.links.iter().all(|l| l.latency_s == 0.25), "{:?}", s.links);
    // Appending a third UAV then needs a second handover point.
    let e =
        skyrelay::scenario::from_toml_with_overrides(text, "t", &[("uav.2.home", "[20, 20, 0.5]")])
            .expect_err("points");
    assert!(e.to_string().contains("handover.points"), "{e}");
}

#[test]
fn an_unknown_override_key_is_an_error_naming_it() {
    match skyrelay::scenario::from_toml_with_overrides("", "t", &[("planner.delt_m", "3")]) {
        Err(ScenarioError::Field { path, problem, .. }) => {
            assert_eq!(path, "planner.delt_m");
            assert!(problem.contains("delt_m"), "{problem}");
        }
        other => panic!("{other:?}"),
    }
    match skyrelay::scenario::from_toml_with_overrides("", "t", &[("uav.3.home", "[1, 1, 1]")]) {
        Err(ScenarioError::Field { path, problem, .. }) => {
            // A file without [[uav]] has no UAV 3 to set (index 0 would append one).
            assert_eq!(path, "uav.3.home");
            assert!(problem.contains("index 3 is out of range"), "{problem}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn estimator_values_are_checked_and_its_sample_time_fits_the_physics_step() {
    assert_field("[estimator]\norder = 2\n", "estimator.order", "1 or 3");
    assert_field(
        "[estimator]\nsample_time_s = 0.0505\n",
        "estimator.sample_time_s",
        "whole number",
    );
    let s = skyrelay::scenario::from_toml_str("[estimator]\nsample_time_s = 0.1\n", "t")
        .expect("valid");
    let clock = s.tick_clock().expect("0.1 s is two ticks");
    assert_eq!(clock.estimator_every_ticks, 2);
    // A whole number of physics steps but not of 50 ms ticks: `run` cannot schedule it, so
    // loading refuses it too (issue 14: one validation).
    assert_field(
        "[estimator]\nsample_time_s = 0.02\n",
        "estimator.sample_time_s",
        "tick grid",
    );
}

#[test]
fn control_gains_are_checked() {
    assert_field(
        "[control.gains]\nposition = [{ kp = 5, kd = 2 }, { kp = 4, kd = 3 }, { kp = -3, kd = 4 }]\n",
        "control.gains.position[2].kp",
        "",
    );
}

#[test]
fn per_uav_estimator_override_turns_one_estimator_off() {
    let text = "[[uav]]\nhome = [0, 0, 0.5]\n[[uav]]\nhome = [0, 20, 0.5]\n[uav.estimator]\nkind = \"none\"\n";
    let s = skyrelay::scenario::from_toml_str(text, "t").expect("valid");
    assert_eq!(s.uavs[0].estimator.kind, EstimatorKind::Momentum);
    assert_eq!(s.uavs[1].estimator.kind, EstimatorKind::None);
    assert_field(
        "[[uav]]\nhome = [0, 0, 0.5]\n[uav.estimator]\norder = 5\n[[uav]]\nhome = [0, 20, 0.5]\n",
        "uav[0].estimator.order",
        "1 or 3",
    );
}
