//! Recordings of the real simulator (`skyrelay run --save`).

use super::*;

#[test]
fn run_save_writes_a_recording_of_both_uavs_with_timelines_and_events() {
    let file = TempFile::new("run-save");
    save_run(&file);
    let decoded = decode(&file.0);
    assert_eq!(decoded.recording_ids.len(), 1);
    let found = entities(&decoded.chunks);
    for expected in [
        "world/bounds",
        "world/points/pickup",
        "world/points/drop",
        "world/handover_zones/handover1",
        "world/uavs/uav1",
        "world/uavs/uav2",
        "world/trails/uav1",
        "world/trails/uav2",
        "world/payload",
        "world/plans/uav1/leg0/trajectory",
        "world/plans/uav2/leg2/path",
        "plots/uav1/position",
        "plots/uav2/mass",
        "plots/links/latency",
        "plots/links/dropped",
        "events/mission",
        "events/uav1",
        "events/uav2",
    ] {
        assert!(
            found.contains(expected),
            "missing entity {expected}; found {found:#?}"
        );
    }
    // No tree without --record-tree.
    assert!(!found.iter().any(|e| e.ends_with("/tree")));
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
    let texts = event_texts(&decoded.chunks);
    assert!(
        texts["events/mission"]
            .iter()
            .any(|t| t.starts_with("mission completed:")),
        "{:?}",
        texts["events/mission"]
    );
    for uav in ["events/uav1", "events/uav2"] {
        assert!(
            texts[uav]
                .iter()
                .any(|t| t.starts_with("attached the payload")),
            "{uav}: {:?}",
            texts[uav]
        );
        assert!(
            texts[uav]
                .iter()
                .any(|t| t.starts_with("released the payload")),
            "{uav}: {:?}",
            texts[uav]
        );
    }
}

#[test]
fn two_saved_runs_of_the_same_seed_have_the_same_content() {
    let (a, b) = (TempFile::new("run-same-a"), TempFile::new("run-same-b"));
    save_run(&a);
    save_run(&b);
    let (ra, rb) = (
        canonical_rows(&decode(&a.0).chunks),
        canonical_rows(&decode(&b.0).chunks),
    );
    assert!(ra.len() > 1000, "{} rows", ra.len());
    assert!(ra == rb, "the two recordings differ");
}

#[test]
fn rerun_rrd_compare_accepts_two_runs_of_one_seed_and_rejects_another_seed() {
    if rerun_cli().is_none() {
        eprintln!(
            "SKIPPED: no `rerun` {} CLI on PATH (install it with `{}`)",
            skyrelay_actors::recorder::RERUN_VERSION,
            skyrelay_actors::recorder::VIEWER_INSTALL_COMMAND
        );
        return;
    }
    let (a, b, c) = (
        TempFile::new("cmp-a"),
        TempFile::new("cmp-b"),
        TempFile::new("cmp-c"),
    );
    save_run(&a);
    save_run(&b);
    let path = c.0.display().to_string();
    let o = skyrelay(
        &["run", &paper_test1(), "--seed", "2", "--save", &path],
        None,
    );
    assert!(
        o.status.code().is_some_and(|c| c <= 1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );

    let same = rrd_compare(&a.0, &b.0).expect("rerun CLI");
    assert!(
        same.status.success(),
        "same seed: rerun rrd compare says\n{}{}",
        String::from_utf8_lossy(&same.stdout),
        String::from_utf8_lossy(&same.stderr)
    );
    let other = rrd_compare(&a.0, &c.0).expect("rerun CLI");
    assert!(
        !other.status.success(),
        "seed 1 vs seed 2 must differ for rerun rrd compare"
    );
}

#[test]
fn the_recording_id_follows_the_effective_input() {
    use skyrelay_actors::commands::load_setup;
    use skyrelay_actors::recorder::input_fingerprint;
    let path = PathBuf::from(paper_test1());
    let id = |seed: Option<u64>, set: &[(&str, &str)]| {
        let overrides: Vec<(String, String)> = set
            .iter()
            .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
            .collect();
        let setup = load_setup(&path, seed, &overrides).expect("paper-test1 loads");
        recording_id(&setup.name, setup.seed, input_fingerprint(&setup))
    };
    let base = id(None, &[]);
    assert_eq!(base, id(None, &[]), "same input, same id");
    assert_eq!(base, id(Some(1), &[]), "paper-test1's own seed is 1");
    assert_ne!(base, id(Some(2), &[]), "another seed");
    assert_ne!(base, id(None, &[("sim.lockstep_s", "0.01")]), "a --set");
    assert!(base.starts_with("paper-test1-seed1-"), "{base}");
}

#[test]
fn no_scalar_in_a_real_recording_is_nan() {
    let file = TempFile::new("run-finite");
    save_run(&file);
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let mut n = 0usize;
    for chunk in &decode(&file.0).chunks {
        let Some(column) = chunk.components().get(scalars) else {
            continue;
        };
        let values = column
            .list_array
            .values()
            .as_primitive::<rerun::external::arrow::datatypes::Float64Type>();
        for i in 0..values.len() {
            n += 1;
            assert!(
                values.value(i).is_finite(),
                "{}: row value {i} is {}",
                chunk.entity_path(),
                values.value(i)
            );
        }
    }
    assert!(n > 100_000, "only {n} scalars");
}

#[test]
fn a_slow_lossy_relay_with_an_outage_records_plans_decisions_drops_delays_and_the_fault() {
    let file = TempFile::new("run-events");
    let path = file.0.display().to_string();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/delay-500ms.toml")
        .display()
        .to_string();
    // delay-500ms: 0.5 s ± 0.05 s, 1 % loss, two-phase relay; plus an outage of uav1's radio.
    let o = skyrelay(
        &[
            "run",
            &scenario,
            "--set",
            r#"comms.outage=[{ uav = "uav1", from_s = 30.0, to_s = 31.5 }]"#,
            "--save",
            &path,
        ],
        None,
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows = event_rows(&decode(&file.0).chunks);
    let has = |entity: &str, level: &str, prefix: &str| {
        let found = rows_starting(&rows, entity, prefix);
        assert!(
            found.iter().any(|(l, _)| l == level),
            "{entity}: no {level} row starting {prefix:?} in {:#?}",
            rows.get(entity)
        );
    };

    // Plan results and the radio's settings, at the start.
    has("events/uav1", "INFO", "plan leg 0 (home -> pickup): rrt, ");
    has("events/uav2", "INFO", "plan leg 2 (drop -> home): rrt, ");
    has(
        "events/uav1-link",
        "INFO",
        "radio: latency 500 ms, jitter ±50 ms, loss 1.0 %, outage 30.00-31.50 s",
    );

    // The handover protocol: request, grant, confirm.
    has("events/coordinator", "INFO", "sends Depart (start at t = ");
    has(
        "details/coordinator",
        "DEBUG",
        "resends Depart (start at t = ",
    );
    has("events/coordinator", "INFO", "heard uav1 attached");
    has("events/coordinator", "INFO", "heard uav1 released");
    has("events/coordinator", "INFO", "sends PickupClear to uav2");
    has(
        "events/coordinator",
        "INFO",
        "sends InheritMass (handover 1, ",
    );
    has("events/coordinator", "INFO", "heard uav2 attached");
    has(
        "details/coordinator",
        "DEBUG",
        "PickupClear to uav2 took effect",
    );

    // The radio: random loss, the outage and its drops, delays beyond the nominal latency.
    has(
        "details/uav1-link",
        "DEBUG",
        "lost: telemetry uav1 -> coordinator",
    );
    has(
        "details/uav2-link",
        "DEBUG",
        "lost: telemetry uav2 -> coordinator",
    );
    has(
        "events/uav1-link",
        "WARN",
        "outage: the link drops every message from t = 30.00 s to 31.50 s",
    );
    has(
        "events/uav1-link",
        "INFO",
        "outage over: the link carries messages again from t = 31.50 s",
    );
    let blacked = rows_starting(
        &rows,
        "details/uav1-link",
        "dropped in an outage: telemetry uav1",
    );
    // uav1 sends telemetry every lockstep tick: one drop per tick of the outage.
    let tick_s = skyrelay::scenario::load(&scenario)
        .expect("scenario loads")
        .lockstep_s;
    let outage_ticks = (1.5 / tick_s).round() as usize;
    assert_eq!(
        blacked.len(),
        outage_ticks,
        "every tick of the 1.5 s outage"
    );
    let delayed = rows_starting(&rows, "details/uav2-link", "delayed: ");
    assert!(
        delayed
            .iter()
            .all(|(l, t)| l == "DEBUG" && !t.contains("telemetry")),
        "{delayed:?}"
    );
    assert!(
        !delayed.is_empty(),
        "the Depart resends cross the jittered link"
    );
    has("events/mission", "INFO", "mission completed:");
    has("events/mission", "INFO", "summary\n");
    // The story stays readable: nothing below info under events/, nothing above debug in
    // details/.
    for (entity, entity_rows) in &rows {
        for (level, text) in entity_rows {
            let debug = level == "DEBUG" || level == "TRACE";
            assert_eq!(
                entity.starts_with("details/"),
                debug,
                "{entity}: {level} {text}"
            );
        }
    }
}

/// Issue 30, item 4, on a real run: a `--save` file carries its layout at its start, its chunks
/// and its activation before the first frame, so a viewer that has not loaded all of a large
/// file shows it (not Rerun's automatic layout); the layout with the event tabs follows once the
/// last UAV has put the payload down, between the frames.
#[test]
fn a_saved_run_carries_its_layout_before_its_first_frame_and_the_event_tabs_later() {
    let file = TempFile::new("run-early-layout");
    save_run(&file);
    let reader = BufReader::new(File::open(&file.0).expect("open rrd"));
    // In file order: the recording's temporal chunks so far, the first blueprint chunk's place
    // among them, and each activation with the temporal and blueprint chunks before it.
    let (mut temporal, mut blueprint_chunks) = (0, 0);
    let mut first_blueprint_chunk_after = None;
    let mut activations = Vec::new();
    for msg in DecoderApp::decode_lazy(reader) {
        match msg.expect("decode message") {
            LogMsg::ArrowMsg(store_id, arrow_msg) => match store_id.kind() {
                StoreKind::Recording => {
                    let chunk = Chunk::from_arrow_msg(&arrow_msg).expect("chunk from arrow");
                    temporal += usize::from(!chunk.is_static());
                }
                StoreKind::Blueprint => {
                    blueprint_chunks += 1;
                    first_blueprint_chunk_after.get_or_insert(temporal);
                }
            },
            LogMsg::BlueprintActivationCommand(_) => activations.push((temporal, blueprint_chunks)),
            LogMsg::SetStoreInfo(_) => {}
        }
    }
    assert!(temporal > 100, "{temporal} temporal chunks");
    assert_eq!(
        first_blueprint_chunk_after,
        Some(0),
        "a layout chunk before any frame"
    );
    assert_eq!(activations.len(), 2, "{activations:?}");
    let (frames_before, layout_chunks_before) = activations[0];
    assert_eq!(
        frames_before, 0,
        "the first layout is active before any frame"
    );
    assert!(
        layout_chunks_before > 0,
        "its chunks come before its activation"
    );
    let (frames_before, _) = activations[1];
    assert!(
        frames_before > 0 && frames_before < temporal,
        "the tabs' layout between the frames: after {frames_before} of {temporal}"
    );
}

#[test]
fn a_cable_run_records_the_cable_its_tension_and_swing_with_the_load_below_its_holder() {
    // cable-relay up to 100 s: uav1 has lifted the load off its platform (about 80 s) and
    // carries it on the 1 m cable.
    let file = TempFile::new("run-cable");
    let path = file.0.display().to_string();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/cable-relay.toml")
        .display()
        .to_string();
    let o = skyrelay(
        &[
            "run",
            &scenario,
            "--set",
            "sim.time_limit_s=100",
            "--save",
            &path,
        ],
        None,
    );
    // The time limit fails the run (exit 1); the recording is whole.
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let decoded = decode(&file.0);
    let found = entities(&decoded.chunks);
    for expected in [
        "world/payload_cable",
        "plots/cable/tension",
        "plots/cable/swing",
    ] {
        assert!(found.contains(expected), "missing entity {expected}");
    }
    let scalars = |entity: &str| -> Vec<f64> {
        cells(
            &decoded.chunks,
            rerun::Scalars::descriptor_scalars().component,
        )
        .get(&format!("/{entity}"))
        .map(|rows| {
            rows.iter()
                .map(|a| {
                    a.as_primitive::<rerun::external::arrow::datatypes::Float64Type>()
                        .value(0)
                })
                .collect()
        })
        .unwrap_or_default()
    };
    let tension = scalars("plots/cable/tension");
    let swing = scalars("plots/cable/swing");
    assert!(tension.len() > 100, "{} tension rows", tension.len());
    assert_eq!(tension.len(), swing.len());
    // The load (0.1 kg) hangs in the air: the tension is about its weight m g = 0.98 N, more
    // while the holder accelerates it, and it swings a few degrees, never level.
    let max_tension = tension.iter().copied().fold(0.0, f64::max);
    assert!(
        (0.9..3.0).contains(&max_tension),
        "max tension {max_tension}"
    );
    let max_swing = swing.iter().copied().fold(0.0, f64::max);
    assert!((1.0..60.0).contains(&max_swing), "max swing {max_swing}°");
    // The cable's strips end at the load, a cable's length (1 m) below the holder when taut.
    let strips = cells(
        &decoded.chunks,
        rerun::LineStrips3D::descriptor_strips().component,
    );
    let longest = strips["/world/payload_cable"]
        .iter()
        .flat_map(|row| two_point_strip_lengths_m(row.as_ref()))
        .fold(0.0, f64::max);
    assert!(
        (0.95..=1.0005).contains(&longest),
        "longest strip {longest} m"
    );
}

#[test]
fn a_team_run_records_every_members_cable_and_each_ones_tension() {
    // team-lift up to 80 s: the team hooked the load at 42 s, lifted it at 51 s and carries
    // it on three 1 m cables.
    let file = TempFile::new("run-team");
    let path = file.0.display().to_string();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/team-lift.toml")
        .display()
        .to_string();
    let o = skyrelay(
        &[
            "run",
            &scenario,
            "--set",
            "sim.time_limit_s=80",
            "--save",
            &path,
        ],
        None,
    );
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let decoded = decode(&file.0);
    let scalars = cells(
        &decoded.chunks,
        rerun::Scalars::descriptor_scalars().component,
    );
    let rows = |entity: &str| -> Vec<Vec<f64>> {
        scalars[entity]
            .iter()
            .map(|a| {
                let p = a.as_primitive::<rerun::external::arrow::datatypes::Float64Type>();
                (0..p.len()).map(|i| p.value(i)).collect()
            })
            .collect()
    };
    let tension = rows("/plots/cable/tension");
    assert!(tension.len() > 100, "{} tension rows", tension.len());
    assert!(
        tension.iter().all(|r| r.len() == 3),
        "a row without three cables"
    );
    // Each cable holds about m g / (3 cos 30°) = 3.78 N while the load flies (3.36 to 4.20 N
    // over the whole carry on seed 1), nothing more.
    for member in 0..3 {
        let most = tension.iter().map(|r| r[member]).fold(0.0, f64::max);
        assert!(
            (3.6..4.4).contains(&most),
            "cable {member}: {most} N at most"
        );
    }
    // Each cable leans about 30° out while the load hangs.
    let swing = rows("/plots/cable/swing");
    assert_eq!(swing.len(), tension.len());
    let last = swing.last().expect("rows");
    assert!(last.iter().all(|d| (25.0..35.0).contains(d)), "{last:?}");
    // The load within centimetres of its path (6.7 cm at most on seed 1 over the whole
    // carry), flown with its known 1 kg.
    let error = rows("/plots/team/load_error");
    assert_eq!(error.len(), tension.len());
    let worst = error.iter().map(|r| r[0]).fold(0.0, f64::max);
    assert!(
        worst > 0.001 && worst < 0.1,
        "load {worst} m from its path at most"
    );
    let mass = rows("/plots/team/load_mass");
    assert!(mass.iter().all(|r| r == &[1.0]), "{:?}", mass.first());
    // Three strips a hooked frame, each ending at the load, 1 m long when taut.
    let strips = cells(
        &decoded.chunks,
        rerun::LineStrips3D::descriptor_strips().component,
    );
    let frames = &strips["/world/payload_cable"];
    let three = frames.iter().filter(|a| a.len() == 3).count();
    assert!(three > 100, "{three} frames with three cables");
    let longest = frames
        .iter()
        .flat_map(|row| two_point_strip_lengths_m(row.as_ref()))
        .fold(0.0, f64::max);
    assert!(
        (0.95..=1.0005).contains(&longest),
        "longest strip {longest} m"
    );
}

/// The length of each two-point strip in one row of a `LineStrips3D` column (a point, drawn
/// as a strip from the load to itself, has length 0) [m].
fn two_point_strip_lengths_m(row: &dyn rerun::external::arrow::array::Array) -> Vec<f64> {
    let strips = row.as_list::<i32>();
    (0..strips.len())
        .filter_map(|k| {
            let xyz = strips
                .value(k)
                .as_fixed_size_list()
                .values()
                .as_primitive::<rerun::external::arrow::datatypes::Float32Type>()
                .values()
                .to_vec();
            (xyz.len() == 6).then(|| {
                let d: Vec<f64> = (0..3).map(|j| f64::from(xyz[j + 3] - xyz[j])).collect();
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
            })
        })
        .collect()
}
