//! Behaviour tests of the Rerun recorder: a synthetic recording is written to a `.rrd` file and
//! read back with rerun's own decoder (`re_log_encoding::DecoderApp`, reached through
//! `rerun::external` with the `sdk` feature).

use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use rerun::external::arrow::array::{Array as _, AsArray as _};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{StoreKind, TimelineName};
use skyrelay_actors::recorder::synthetic::SyntheticMission;
use skyrelay_actors::recorder::{
    RecordSink, Recorder, RecorderError, RecorderOptions, SIM_TIME, STEP, recording_id,
};

/// A fresh path in the system temp directory (removed by [`TempFile`]'s drop).
struct TempFile(PathBuf);

impl TempFile {
    fn new(tag: &str) -> Self {
        let name = format!("skyrelay-recorder-{tag}-{}.rrd", std::process::id());
        let path = std::env::temp_dir().join(name);
        let _ = std::fs::remove_file(&path);
        Self(path)
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// A recorder saving `mission`'s scene to `path`.
fn saving(path: &Path, mission: &SyntheticMission, options: RecorderOptions) -> Recorder {
    Recorder::start(&RecordSink::Save(path.to_owned()), &mission.scene, options)
        .expect("start recorder")
}

/// Records the synthetic mission (`duration_s` at 50 Hz) into `path`.
fn record(path: &Path, duration_s: f64, options: RecorderOptions) -> SyntheticMission {
    let mission = SyntheticMission::new(duration_s, 50.0);
    let mut recorder = saving(path, &mission, options);
    assert!(recorder.is_enabled());
    for plan in &mission.plans {
        recorder.record_plan(plan).expect("plan");
    }
    let events = mission.events();
    let mut next = 0;
    for k in 0..mission.frame_count() {
        let frame = mission.frame(k);
        while next < events.len() && events[next].step <= frame.step {
            recorder.record_event(&events[next]).expect("event");
            next += 1;
        }
        recorder.record_frame(&frame).expect("frame");
    }
    for event in &events[next..] {
        recorder.record_event(event).expect("event");
    }
    recorder.finish().expect("finish");
    mission
}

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

/// The event tabs' layout is built on a thread of its own once the last UAV has put the
/// payload down; a recorder dropped before `finish` (and before the next batch) still sends
/// it: the file holds one layout, with the event tabs.
#[test]
fn a_recorder_dropped_after_the_last_release_still_sends_the_layout_with_the_event_tabs() {
    use rerun::Loggable as _;
    use rerun::external::re_sdk_types::blueprint::archetypes::ContainerBlueprint;
    use rerun::external::re_sdk_types::components::Name;

    let file = TempFile::new("dropped-tabs");
    let mission = SyntheticMission::new(10.0, 50.0);
    let mut recorder = saving(&file.0, &mission, RecorderOptions::default());
    for event in mission.events() {
        recorder.record_event(&event).expect("event");
    }
    for k in 0..mission.frame_count() {
        recorder.record_frame(&mission.frame(k)).expect("frame");
    }
    drop(recorder);

    let decoded = decode(&file.0);
    assert_eq!(decoded.blueprint_ids.len(), 1, "one layout");
    assert_eq!(decoded.activations, 1);
    let names: Vec<String> = cells(
        &decoded.blueprint_chunks,
        ContainerBlueprint::descriptor_display_name().component,
    )
    .values()
    .flatten()
    .flat_map(|c| Name::from_arrow(c.as_ref()).expect("name"))
    .map(|n| n.as_str().to_owned())
    .collect();
    assert!(
        names.iter().any(|n| n.starts_with("Pickup"))
            && names.iter().any(|n| n.starts_with("Handover")),
        "{names:?}"
    );
}

/// What a decoded file holds.
struct Decoded {
    recording_ids: BTreeSet<String>,
    blueprint_ids: BTreeSet<String>,
    chunks: Vec<Chunk>,
    blueprint_chunks: Vec<Chunk>,
    activations: usize,
}

fn decode(path: &Path) -> Decoded {
    let reader = BufReader::new(File::open(path).expect("open rrd"));
    let mut out = Decoded {
        recording_ids: BTreeSet::new(),
        blueprint_ids: BTreeSet::new(),
        chunks: Vec::new(),
        blueprint_chunks: Vec::new(),
        activations: 0,
    };
    for msg in DecoderApp::decode_lazy(reader) {
        match msg.expect("decode message") {
            LogMsg::SetStoreInfo(info) => match info.info.store_id.kind() {
                StoreKind::Recording => {
                    out.recording_ids
                        .insert(info.info.store_id.recording_id().to_string());
                }
                StoreKind::Blueprint => {
                    // Only the newest blueprint counts (the end's, with the event tabs).
                    if out
                        .blueprint_ids
                        .insert(info.info.store_id.recording_id().to_string())
                    {
                        out.blueprint_chunks.clear();
                    }
                }
            },
            LogMsg::ArrowMsg(store_id, arrow_msg) => {
                let chunk = Chunk::from_arrow_msg(&arrow_msg).expect("chunk from arrow");
                match store_id.kind() {
                    StoreKind::Recording => out.chunks.push(chunk),
                    StoreKind::Blueprint => out.blueprint_chunks.push(chunk),
                }
            }
            LogMsg::BlueprintActivationCommand(_) => out.activations += 1,
        }
    }
    out
}

fn entities(chunks: &[Chunk]) -> BTreeSet<String> {
    chunks
        .iter()
        .map(|c| {
            c.entity_path()
                .to_string()
                .trim_start_matches('/')
                .to_owned()
        })
        .collect()
}

/// `text` without the `"<source>: "` the recorder puts in front (the source is the entity's last
/// path part); panics if it is missing.
fn without_source(entity: &str, text: &str) -> String {
    let part = entity.rsplit('/').next().unwrap_or(entity);
    match text.split_once(": ") {
        Some((source, rest)) if skyrelay_actors::recorder::layout::sanitize(source) == part => {
            rest.to_owned()
        }
        _ => panic!("{entity}: {text:?} does not start with its source"),
    }
}

/// All texts of the `TextLog` rows, per entity, without the source in front.
fn event_texts(chunks: &[Chunk]) -> BTreeMap<String, Vec<String>> {
    let text = rerun::TextLog::descriptor_text().component;
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for chunk in chunks {
        let Some(column) = chunk.components().get(text) else {
            continue;
        };
        let strings = column.list_array.values().as_string::<i32>();
        let entry = out
            .entry(
                chunk
                    .entity_path()
                    .to_string()
                    .trim_start_matches('/')
                    .to_owned(),
            )
            .or_default();
        for i in 0..strings.len() {
            entry.push(without_source(
                chunk.entity_path().to_string().as_str(),
                strings.value(i),
            ));
        }
    }
    out
}

/// `(level, text)` of every `TextLog` row, per entity, without the source in front.
fn event_rows(chunks: &[Chunk]) -> BTreeMap<String, Vec<(String, String)>> {
    let text = rerun::TextLog::descriptor_text().component;
    let level = rerun::TextLog::descriptor_level().component;
    let mut out: BTreeMap<String, Vec<(String, String)>> = BTreeMap::new();
    for chunk in chunks {
        let (Some(texts), Some(levels)) =
            (chunk.components().get(text), chunk.components().get(level))
        else {
            continue;
        };
        let texts = texts.list_array.values().as_string::<i32>();
        let levels = levels.list_array.values().as_string::<i32>();
        assert_eq!(texts.len(), levels.len(), "one level per text");
        let entry = out
            .entry(
                chunk
                    .entity_path()
                    .to_string()
                    .trim_start_matches('/')
                    .to_owned(),
            )
            .or_default();
        for i in 0..texts.len() {
            entry.push((
                levels.value(i).to_owned(),
                without_source(chunk.entity_path().to_string().as_str(), texts.value(i)),
            ));
        }
    }
    out
}

/// A description of every row, independent of chunk boundaries, chunk ids and row ids: entity,
/// static or not, each timeline's value, and each component's cell.
fn canonical_rows(chunks: &[Chunk]) -> Vec<String> {
    let mut rows = Vec::new();
    for chunk in chunks {
        let timelines: BTreeMap<String, Vec<i64>> = chunk
            .timelines()
            .iter()
            .map(|(name, col)| (name.to_string(), col.times_raw().to_vec()))
            .collect();
        let components: BTreeMap<String, _> = chunk
            .components()
            .iter()
            .map(|(id, col)| (id.to_string(), col.list_array.clone()))
            .collect();
        for i in 0..chunk.num_rows() {
            let mut row = format!("{} static={}", chunk.entity_path(), chunk.is_static());
            for (name, times) in &timelines {
                row.push_str(&format!(" {name}={}", times[i]));
            }
            for (id, array) in &components {
                if array.is_valid(i) {
                    row.push_str(&format!(" {id}={:?}", array.value(i)));
                }
            }
            rows.push(row);
        }
    }
    rows.sort();
    rows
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
        1,
        "a file alone gets the layout once, with the event tabs, at the end"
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

/// The cells of component `component` per entity of `chunks`, each as the list array's value.
fn cells(
    chunks: &[Chunk],
    component: rerun::ComponentIdentifier,
) -> BTreeMap<String, Vec<std::sync::Arc<dyn rerun::external::arrow::array::Array>>> {
    let mut out: BTreeMap<String, Vec<_>> = BTreeMap::new();
    for chunk in chunks {
        if let Some(column) = chunk.components().get(component) {
            for i in 0..column.list_array.len() {
                if column.list_array.is_valid(i) {
                    out.entry(chunk.entity_path().to_string())
                        .or_default()
                        .push(column.list_array.value(i));
                }
            }
        }
    }
    out
}

#[test]
fn every_plot_spans_the_whole_run_or_its_event_window_with_the_legend_off_the_start() {
    use rerun::Loggable as _;
    use rerun::external::re_sdk_types::blueprint::archetypes::{
        PlotLegend, TimeAxis, ViewBlueprint,
    };
    use rerun::external::re_sdk_types::blueprint::components::{TimeRange, ViewClass};
    use rerun::external::re_sdk_types::datatypes::TimeRangeBoundary;

    let file = TempFile::new("blueprint");
    record(&file.0, 5.0, RecorderOptions::default());
    let decoded = decode(&file.0);
    assert_eq!(decoded.blueprint_ids.len(), 1);
    assert_eq!(
        decoded.activations, 1,
        "a file alone: the blueprint with the event tabs at the end, after its properties"
    );

    // The time-series views, by their class.
    let classes = cells(
        &decoded.blueprint_chunks,
        ViewBlueprint::descriptor_class_identifier().component,
    );
    let plots: BTreeSet<String> = classes
        .iter()
        .filter(|(_, cells)| {
            cells.iter().any(|c| {
                ViewClass::from_arrow(c.as_ref())
                    .expect("view class")
                    .iter()
                    .any(|v| v.as_str() == "TimeSeries")
            })
        })
        .map(|(path, _)| path.clone())
        .collect();
    // Overview (2 tracking, mass, distance), Errors (3 × 2), Thrust & torques (2 × 2),
    // Reference (3 × 2), Yaw (4 × 2), Links (3): 31 over the whole run; the pickup tab (its
    // UAV's position, error, thrust, the mass, the distance: 5) and the handover tab (2 UAVs:
    // 2 + 2 + 1 + 2 + 1 = 8) on their windows.
    let (whole, windows) = (4 + 6 + 4 + 6 + 8 + 3, 5 + 8);
    assert_eq!(plots.len(), whole + windows, "{classes:#?}");

    // Each has a TimeAxis property: the whole timeline, or a window around its event.
    let ranges = cells(
        &decoded.blueprint_chunks,
        TimeAxis::descriptor_view_range().component,
    );
    let with_range: BTreeSet<String> = ranges
        .keys()
        .map(|p| {
            p.strip_suffix("/TimeAxis")
                .unwrap_or_else(|| panic!("a view range outside a TimeAxis property: {p}"))
                .to_owned()
        })
        .collect();
    assert_eq!(with_range, plots);
    let (mut n_whole, mut n_windows) = (0, 0);
    for (path, cells) in &ranges {
        for c in cells {
            let r = TimeRange::from_arrow(c.as_ref()).expect("time range");
            let r = &r[0].0;
            if *r == skyrelay_actors::recorder::whole_run() {
                n_whole += 1;
            } else if let (TimeRangeBoundary::Absolute(a), TimeRangeBoundary::Absolute(b)) =
                (&r.start, &r.end)
            {
                assert!(a.0 < b.0 && b.0 - a.0 <= 30_000_000_000, "{path}: {r:?}");
                n_windows += 1;
            } else {
                panic!("{path}: {r:?}");
            }
        }
    }
    assert_eq!((n_whole, n_windows), (whole, windows));

    // And a legend corner away from the start of the run.
    let corners = cells(
        &decoded.blueprint_chunks,
        PlotLegend::descriptor_corner().component,
    );
    let with_legend: BTreeSet<String> = corners
        .keys()
        .filter_map(|p| p.strip_suffix("/PlotLegend").map(str::to_owned))
        .collect();
    assert_eq!(with_legend, plots);
}

#[test]
fn a_trail_is_one_piece_per_sample_and_the_3d_view_shows_it_from_the_start_to_the_cursor() {
    use rerun::Loggable as _;
    use rerun::components::LineStrip3D;
    use rerun::external::re_sdk_types::blueprint::archetypes::VisibleTimeRanges;
    use rerun::external::re_sdk_types::blueprint::components::VisibleTimeRange;
    use rerun::external::re_sdk_types::datatypes::TimeRangeBoundary;

    let file = TempFile::new("trail");
    let options = RecorderOptions::default();
    let mission = record(&file.0, 5.0, options.clone());
    let decoded = decode(&file.0);

    // The pieces: two points each, every one starting where the one before ended, a trail
    // sample period apart on the simulated clock, one fewer than the samples.
    let strips = cells(
        &decoded.chunks,
        rerun::LineStrips3D::descriptor_strips().component,
    );
    for trail in [
        "world/trails/uav1",
        "world/trails/uav2",
        "world/payload_trail",
    ] {
        let pieces: Vec<Vec<[f32; 3]>> = strips[&format!("/{trail}")]
            .iter()
            .map(|c| {
                let s = LineStrip3D::from_arrow(c.as_ref()).expect("strips");
                assert_eq!(s.len(), 1, "{trail}: one strip per row");
                s[0].0.iter().map(|v| v.0).collect()
            })
            .collect();
        let samples = (mission.frame_count() as f64 / 50.0 / options.trail_sample_period_s).ceil();
        assert_eq!(pieces.len(), samples as usize - 1, "{trail}");
        for (k, piece) in pieces.iter().enumerate() {
            assert_eq!(piece.len(), 2, "{trail} piece {k}");
            if k > 0 {
                assert_eq!(
                    piece[0],
                    pieces[k - 1][1],
                    "{trail} piece {k} is not joined"
                );
            }
        }
        assert!(
            pieces.iter().any(|p| p[0] != p[1]),
            "{trail}: the trail does not move"
        );
        let times: Vec<i64> = decoded
            .chunks
            .iter()
            .filter(|c| c.entity_path().to_string() == format!("/{trail}"))
            .flat_map(|c| {
                c.timelines()[&TimelineName::from_static_str(SIM_TIME)]
                    .times_raw()
                    .to_vec()
            })
            .collect();
        assert_eq!(times.len(), pieces.len());
        for w in times.windows(2) {
            assert!(w[1] - w[0] >= 199_999_999, "{trail}: {w:?}");
        }
    }

    // The 3D view draws each trail over (-inf, cursor] on both timelines, not only its
    // latest piece.
    let overrides = cells(
        &decoded.blueprint_chunks,
        VisibleTimeRanges::descriptor_ranges().component,
    );
    let paths: BTreeSet<String> = overrides
        .keys()
        .map(|p| {
            let (_, entity) = p
                .split_once("/ViewContents/overrides/")
                .expect("an override");
            entity
                .strip_suffix("/visualizers")
                .expect("visualizers")
                .to_owned()
        })
        .collect();
    assert_eq!(
        paths,
        BTreeSet::from(
            [
                "world/payload_trail",
                "world/trails/uav1",
                "world/trails/uav2"
            ]
            .map(String::from)
        )
    );
    for (path, cells) in &overrides {
        let ranges = VisibleTimeRange::from_arrow(cells[0].as_ref()).expect("ranges");
        let timelines: BTreeSet<String> = ranges.iter().map(|r| r.0.timeline.to_string()).collect();
        assert_eq!(
            timelines,
            BTreeSet::from([SIM_TIME.to_owned(), STEP.to_owned()]),
            "{path}"
        );
        for r in &ranges {
            assert_eq!(r.0.range.start, TimeRangeBoundary::Infinite, "{path}");
            assert_eq!(r.0.range.end, TimeRangeBoundary::AT_CURSOR, "{path}");
        }
    }

    // The layout is on the blueprint timeline alone: no wall clock in the file.
    for chunk in &decoded.blueprint_chunks {
        let names: BTreeSet<String> = chunk.timelines().keys().map(|n| n.to_string()).collect();
        assert_eq!(
            names,
            BTreeSet::from(["blueprint".to_owned()]),
            "{}",
            chunk.entity_path()
        );
    }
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

// ---- `skyrelay run --save`: the real simulator's recording --------------------------------

fn skyrelay(args: &[&str], path_env: Option<&str>) -> std::process::Output {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_skyrelay"));
    cmd.args(args).env("RUST_LOG", "warn");
    if let Some(p) = path_env {
        cmd.env("PATH", p);
    }
    cmd.output().expect("the skyrelay binary runs")
}

fn paper_test1() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/paper-test1.toml")
        .display()
        .to_string()
}

fn save_run(file: &TempFile) {
    let path = file.0.display().to_string();
    let o = skyrelay(&["run", &paper_test1(), "--save", &path], None);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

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

/// The `rerun` CLI on PATH, if it is the pinned version (`pip install rerun-sdk==0.36.3`).
fn rerun_cli() -> Option<std::process::Command> {
    let out = std::process::Command::new("rerun")
        .arg("--version")
        .output()
        .ok()?;
    let version = String::from_utf8_lossy(&out.stdout).into_owned();
    if !version.contains(skyrelay_actors::recorder::RERUN_VERSION) {
        eprintln!(
            "SKIPPED: `rerun --version` says {version:?}, not {}",
            skyrelay_actors::recorder::RERUN_VERSION
        );
        return None;
    }
    Some(std::process::Command::new("rerun"))
}

/// `rerun rrd compare A B`: its exit status and output.
fn rrd_compare(a: &Path, b: &Path) -> Option<std::process::Output> {
    let mut cmd = rerun_cli()?;
    Some(
        cmd.args(["rrd", "compare"])
            .arg(a)
            .arg(b)
            .output()
            .expect("rerun rrd compare runs"),
    )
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
    use skyrelay_actors::recording::input_fingerprint;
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
fn run_spawn_without_a_display_fails_at_once_and_says_so() {
    // A `rerun` on PATH that would never open a window (and never exit on its own).
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fake-rerun");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let exe = dir.join("rerun");
    std::fs::write(&exe, "#!/bin/sh\nsleep 600\n").expect("write");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    }
    let t0 = std::time::Instant::now();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_skyrelay"))
        .args(["run", &paper_test1(), "--spawn"])
        .env("RUST_LOG", "warn")
        .env("PATH", format!("{}:/usr/bin:/bin", dir.display()))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("skyrelay runs");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no display"), "{err}");
    assert!(t0.elapsed().as_secs() < 30, "took {:?}", t0.elapsed());
}

#[test]
fn save_goes_with_connect_or_spawn_but_spawn_not_with_connect() {
    use clap::Parser as _;
    use skyrelay_actors::cli::{Cli, Command};
    use skyrelay_actors::commands::record_sink;
    let sink = |args: &[&str]| {
        let mut all = vec!["skyrelay", "run", "x.toml"];
        all.extend_from_slice(args);
        let cli = Cli::try_parse_from(all).expect("flags parse");
        let Command::Run(run) = cli.command else {
            panic!("run")
        };
        record_sink(&run.recording)
    };
    assert_eq!(
        sink(&["--connect", "--save", "a.rrd"]).expect("ok"),
        RecordSink::Connect {
            url: skyrelay_actors::recorder::DEFAULT_CONNECT_URL.to_owned(),
            save: Some("a.rrd".into())
        }
    );
    assert_eq!(
        sink(&["--spawn", "--save", "a.rrd"]).expect("ok"),
        RecordSink::Spawn {
            save: Some("a.rrd".into())
        }
    );
    assert_eq!(
        sink(&["--save", "a.rrd"]).expect("ok"),
        RecordSink::Save("a.rrd".into())
    );
    let err = sink(&["--spawn", "--connect"]).expect_err("two viewers");
    assert!(
        err.to_string().contains("only one of --spawn, --connect"),
        "{err}"
    );
}

/// A headless Rerun gRPC server on a free port, killed on drop.
struct GrpcServer {
    child: std::process::Child,
    port: u16,
}

impl GrpcServer {
    fn start() -> Option<Self> {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .ok()?
            .port();
        let mut cmd = rerun_cli()?;
        // Its own process group: `rerun` from pip is a wrapper that starts the server as a
        // child, and both must go.
        #[cfg(unix)]
        std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
        let child = cmd
            .args(["--serve-grpc", "--port", &port.to_string()])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .ok()?;
        let server = Self { child, port };
        for _ in 0..100 {
            if std::net::TcpStream::connect(("127.0.0.1", port)).is_ok() {
                return Some(server);
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        None
    }
}

impl GrpcServer {
    /// Kills the server's process group (the wrapper and the server it started).
    fn kill(&mut self) {
        let _ = std::process::Command::new("kill")
            .args(["-9", "--", &format!("-{}", self.child.id())])
            .stderr(std::process::Stdio::null())
            .status();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for GrpcServer {
    fn drop(&mut self) {
        self.kill();
    }
}

#[test]
fn a_viewer_that_goes_away_mid_run_costs_the_live_view_only() {
    let Some(mut server) = GrpcServer::start() else {
        eprintln!(
            "SKIPPED: no `rerun` {} CLI to serve gRPC",
            skyrelay_actors::recorder::RERUN_VERSION
        );
        return;
    };
    let file = TempFile::new("run-viewer-gone");
    let path = file.0.display().to_string();
    let url = format!("--connect=rerun+http://127.0.0.1:{}/proxy", server.port);
    // Paced at 40× real time (about 5.5 s for the 220 s mission); the viewer dies after 2 s.
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_skyrelay"))
        .args([
            "run",
            &paper_test1(),
            &url,
            "--save",
            &path,
            "--realtime=40",
        ])
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("skyrelay runs");
    std::thread::sleep(std::time::Duration::from_secs(2));
    server.kill();
    let o = run.wait_with_output().expect("skyrelay finishes");
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
    assert!(out.contains("completed"), "the summary is there: {out}");
    assert!(err.contains("the Rerun viewer went away"), "{err}");
    assert!(err.contains("is complete"), "{err}");
    // The file has the whole run.
    let texts = event_texts(&decode(&file.0).chunks);
    assert!(
        texts["events/mission"]
            .iter()
            .any(|t| t.starts_with("mission completed:")),
        "{:?}",
        texts["events/mission"]
    );
}

/// The rows of `entity` whose text starts with `prefix`, as `(level, text)`.
fn rows_starting<'a>(
    rows: &'a BTreeMap<String, Vec<(String, String)>>,
    entity: &str,
    prefix: &str,
) -> Vec<&'a (String, String)> {
    rows.get(entity)
        .map(|r| r.iter().filter(|(_, t)| t.starts_with(prefix)).collect())
        .unwrap_or_default()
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
    let tick_s = skyrelay::scenario::Scenario::load(&scenario)
        .expect("scenario loads")
        .sim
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

#[test]
fn run_spawn_without_a_viewer_on_path_exits_2_and_says_how_to_install_it() {
    let empty = Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-rerun-here");
    std::fs::create_dir_all(&empty).expect("mkdir");
    let o = skyrelay(
        &["run", &paper_test1(), "--spawn"],
        Some(&empty.display().to_string()),
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no `rerun` executable on PATH"), "{err}");
    assert!(err.contains("pip install rerun-sdk==0.36.3"), "{err}");
}

#[test]
fn run_connect_with_no_viewer_listening_exits_2_at_once_and_says_so() {
    // A port that was free a moment ago.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port();
    let url = format!("--connect=rerun+http://127.0.0.1:{port}/proxy");
    let o = skyrelay(&["run", &paper_test1(), &url], None);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("nothing listens there"), "{err}");
    assert!(err.contains(&format!("127.0.0.1:{port}")), "{err}");
}

#[test]
fn record_tree_without_a_recording_is_refused() {
    let o = skyrelay(&["run", &paper_test1(), "--record-tree"], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--record-tree needs a recording"));
}
