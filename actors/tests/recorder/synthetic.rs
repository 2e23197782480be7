//! What a recording of the synthetic mission holds, and that the same input gives the same
//! content.

use super::*;

/// A recording cut short (the recorder dropped without `finish`, as on an early error in the
/// runtime) still holds the frames so far and the default layout (no event tabs: the run did
/// not end).
#[test]
fn a_recording_cut_short_keeps_its_frames_and_the_default_layout() {
    let file = TempFile::new("cut-short");
    let mission = SyntheticMission::new(10.0, 50.0);
    let mut recorder = saving(&file.0, &mission, RecorderOptions::default());
    for k in 0..mission.frame_count() / 2 {
        recorder.record_frame(&mission.frame(k)).expect("frame");
    }
    drop(recorder);
    let decoded = decode(&file.0);
    assert_eq!(
        decoded.blueprint_ids.len(),
        1,
        "the default layout is in the file"
    );
    assert_eq!(decoded.activations, 1);
    let steps: usize = decoded
        .chunks
        .iter()
        .filter(|c| !c.is_static() && c.entity_path().to_string() == "/world/uavs/uav1")
        .map(|c| c.num_rows())
        .sum();
    assert_eq!(steps as u64, mission.frame_count() / 2, "the frames so far");
}

#[test]
fn a_saved_recording_holds_the_scene_the_series_and_the_events() {
    let file = TempFile::new("content");
    let options = RecorderOptions {
        record_tree: true,
        flush_every_frames: 300,
        ..RecorderOptions::default()
    };
    let mission = record(&file.0, 60.0, options);
    let decoded = decode(&file.0);

    assert_eq!(
        decoded.recording_ids,
        BTreeSet::from([recording_id("synthetic", 0, 0)])
    );
    assert_eq!(
        decoded.blueprint_ids.len(),
        2,
        "the default layout at the start, the one with the event tabs later"
    );

    let found = entities(&decoded.chunks);
    for expected in [
        "world",
        "world/bounds",
        "world/obstacles/block1",
        "world/obstacles/tower",
        "world/obstacles/wall",
        "world/movers/mover1",
        "world/movers/mover1/shape",
        "world/points/pickup",
        "world/points/handover",
        "world/points/drop",
        "world/points/home_uav1",
        "world/handover_zones/handover",
        "world/uavs/uav1",
        "world/uavs/uav1/body",
        "world/uavs/uav2/rotors",
        "world/trails/uav1",
        "world/trails/uav2",
        "world/payload",
        "world/payload/shape",
        "world/plans/uav1/leg0/path",
        "world/plans/uav1/leg0/trajectory",
        "world/plans/uav1/leg0/tree",
        "plots/uav1/position",
        "plots/uav2/position",
        "plots/uav1/errors",
        "plots/uav2/mass",
        "plots/uav1/inputs",
        "plots/distance",
        "plots/links/latency",
        "plots/links/dropped",
        "plots/uav1/velocity",
        "plots/uav2/acceleration",
        "plots/uav1/yaw",
        "plots/uav1/marks/position/attach",
        "plots/uav1/marks/mass/attach",
        "plots/uav2/marks/inputs/release",
        "world/uavs/uav1/clearance",
        "world/payload_trail",
        "events/mission",
        "events/coordinator",
        "events/uav1",
    ] {
        assert!(
            found.contains(expected),
            "missing entity {expected}; found {found:#?}"
        );
    }

    // Both timelines, and no wall clock anywhere.
    let temporal: Vec<&Chunk> = decoded.chunks.iter().filter(|c| !c.is_static()).collect();
    assert!(!temporal.is_empty());
    for chunk in &temporal {
        let names: BTreeSet<String> = chunk.timelines().keys().map(|n| n.to_string()).collect();
        assert_eq!(
            names,
            BTreeSet::from([SIM_TIME.to_owned(), STEP.to_owned()]),
            "{}",
            chunk.entity_path()
        );
    }
    for chunk in &decoded.chunks {
        assert!(!chunk.timelines().contains_key(&TimelineName::log_time()));
        assert!(!chunk.timelines().contains_key(&TimelineName::log_tick()));
    }

    // One position row per frame, at the frame's simulated time.
    let position: Vec<&&Chunk> = temporal
        .iter()
        .filter(|c| c.entity_path().to_string() == "/plots/uav1/position")
        .collect();
    let rows: usize = position.iter().map(|c| c.num_rows()).sum();
    assert_eq!(rows as u64, mission.frame_count());
    let mut sim_ns: Vec<i64> = position
        .iter()
        .flat_map(|c| {
            c.timelines()[&TimelineName::from_static_str(SIM_TIME)]
                .times_raw()
                .to_vec()
        })
        .collect();
    sim_ns.sort_unstable();
    assert_eq!(sim_ns.first(), Some(&0));
    assert_eq!(sim_ns.last(), Some(&60_000_000_000));

    // The values, in each entity's documented order: position desired and actual per ENU axis,
    // mass true and estimated, thrust then torques.
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let rows_of = |entity: &str| -> BTreeMap<i64, Vec<f64>> {
        let mut rows = BTreeMap::new();
        for chunk in temporal
            .iter()
            .filter(|c| c.entity_path().to_string() == entity)
        {
            let steps = chunk.timelines()[&TimelineName::from_static_str(STEP)].times_raw();
            let column = &chunk.components().get(scalars).expect("scalars").list_array;
            for (row, &step) in steps.iter().enumerate() {
                let cell = column.value(row);
                let v = cell.as_primitive::<rerun::external::arrow::datatypes::Float64Type>();
                rows.insert(step, v.values().to_vec());
            }
        }
        rows
    };
    let (positions, masses, inputs) = (
        rows_of("/plots/uav1/position"),
        rows_of("/plots/uav1/mass"),
        rows_of("/plots/uav1/inputs"),
    );
    let mut checked = 0;
    for step in (0..mission.frame_count()).step_by(97) {
        let u = &mission.frame(step).uavs[0];
        let key = step as i64;
        let (p, pd) = (u.position_ned, u.desired_position_ned);
        // ENU: x east = NED y, y north = NED x, z up = −NED z.
        let expected = [pd.y, p.y, pd.x, p.x, -pd.z, -p.z];
        assert_eq!(positions[&key], expected, "step {step}");
        assert_eq!(
            masses[&key],
            [u.true_mass_kg, u.estimated_mass_kg],
            "step {step}"
        );
        let t = u.torque_body_nm;
        assert_eq!(inputs[&key], [u.thrust_n, t.x, t.y, t.z], "step {step}");
        checked += 1;
    }
    assert!(checked >= 30, "{checked}");

    // The events, with the recorder's own phase-change events.
    let texts = event_texts(&decoded.chunks);
    let coordinator = &texts["events/coordinator"];
    assert!(
        coordinator
            .iter()
            .any(|t| t == "handover granted: uav2 within dsync")
    );
    assert!(coordinator.iter().any(|t| t == "handover confirmed"));
    assert!(
        texts["events/mission"]
            .iter()
            .any(|t| t.starts_with("outcome:"))
    );
    assert!(
        texts["events/uav1"]
            .iter()
            .any(|t| t == "phase idle -> to_pickup"),
        "{:?}",
        texts["events/uav1"]
    );
    assert!(
        texts["events/uav1"]
            .iter()
            .any(|t| t == "attached payload (0.50 kg)")
    );
}

#[test]
fn two_recordings_of_the_same_input_have_the_same_content() {
    let (a, b) = (TempFile::new("same-a"), TempFile::new("same-b"));
    record(&a.0, 20.0, RecorderOptions::default());
    record(&b.0, 20.0, RecorderOptions::default());
    let (rows_a, rows_b) = (
        canonical_rows(&decode(&a.0).chunks),
        canonical_rows(&decode(&b.0).chunks),
    );
    assert!(rows_a.len() > 1000, "only {} rows", rows_a.len());
    assert_eq!(rows_a.len(), rows_b.len());
    for (x, y) in rows_a.iter().zip(&rows_b) {
        assert_eq!(x, y);
    }
}

#[test]
fn a_different_input_gives_a_different_content() {
    // Guards the comparison above against comparing nothing.
    let (a, b) = (TempFile::new("diff-a"), TempFile::new("diff-b"));
    record(&a.0, 20.0, RecorderOptions::default());
    record(&b.0, 21.0, RecorderOptions::default());
    assert_ne!(
        canonical_rows(&decode(&a.0).chunks),
        canonical_rows(&decode(&b.0).chunks)
    );
}

#[test]
fn the_tree_is_recorded_only_on_request() {
    let file = TempFile::new("no-tree");
    record(&file.0, 10.0, RecorderOptions::default());
    let found = entities(&decode(&file.0).chunks);
    assert!(found.contains("world/plans/uav1/leg0/trajectory"));
    assert!(!found.iter().any(|e| e.ends_with("/tree")), "{found:#?}");
}

#[test]
fn no_sink_records_nothing_and_writes_no_file() {
    let file = TempFile::new("none");
    let mission = SyntheticMission::new(5.0, 50.0);
    let mut recorder = Recorder::start(
        &RecordSink::None,
        &mission.scene,
        RecorderOptions::default(),
    )
    .expect("start");
    assert!(!recorder.is_enabled());
    assert!(recorder.stream().is_none());
    recorder.record_frame(&mission.frame(0)).expect("no-op");
    recorder.finish().expect("no-op");
    assert!(!file.0.exists());
}

#[test]
fn a_frame_with_the_wrong_number_of_uavs_is_rejected_by_name() {
    let file = TempFile::new("bad-frame");
    let mission = SyntheticMission::new(5.0, 50.0);
    let mut recorder = saving(&file.0, &mission, RecorderOptions::default());
    let mut frame = mission.frame(0);
    frame.uavs.pop();
    let err = recorder.record_frame(&frame).expect_err("one UAV missing");
    assert!(
        matches!(
            err,
            RecorderError::Input {
                field: "frame.uavs",
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("scene has 2 UAVs"), "{err}");
}
