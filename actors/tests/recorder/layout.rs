//! The viewer layout a recording carries: plot ranges and legends, trails, the event tabs.

use super::*;

/// The event tabs' layout is built on a thread of its own once the last UAV has put the
/// payload down; a recorder dropped before `finish` (and before the next batch) still sends
/// it: the file's last layout has the event tabs.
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
    assert_eq!(
        decoded.blueprint_ids.len(),
        2,
        "the start's layout, then the tabs'"
    );
    assert_eq!(decoded.activations, 2);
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
    assert_eq!(decoded.blueprint_ids.len(), 2);
    assert_eq!(
        decoded.activations, 2,
        "the default layout at the start, the one with the event tabs at the end, each after \
         its properties"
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

/// A `--save` file carries a layout before its first frame, so a viewer that has not loaded
/// all of a large file shows it (not Rerun's automatic layout), and the one with the event tabs
/// after the frames.
#[test]
fn a_saved_file_carries_its_layout_before_its_frames_and_the_event_tabs_after() {
    let file = TempFile::new("early-layout");
    let options = RecorderOptions {
        flush_every_frames: 300,
        ..RecorderOptions::default()
    };
    record(&file.0, 60.0, options);
    let decoded = decode(&file.0);
    let before = &decoded.temporal_chunks_before_activation;
    assert_eq!(before.len(), 2, "{before:?}");
    assert_eq!(before[0], 0, "the first layout comes before any frame");
    assert!(
        before[1] > 0,
        "the tabs' layout comes after frames: {before:?}"
    );
}

/// `--open-on handover1`: the viewer opens on the handover's tab, the event's window marked on
/// the timeline (the time selection) and played in a loop (Rerun 0.36's blueprint cannot place
/// the time cursor, but a viewer playing a looped selection moves the cursor into it), and the
/// 3D camera framing the zone from outside it; without it, no time selection and the viewer
/// follows the newest data.
#[test]
fn opening_on_a_handover_marks_its_window_and_frames_its_zone() {
    use rerun::Loggable as _;
    use rerun::external::re_sdk_types::blueprint::archetypes::{EyeControls3D, TimePanelBlueprint};
    use rerun::external::re_sdk_types::blueprint::components::{
        AbsoluteTimeRange, LoopMode, PlayState,
    };
    use rerun::external::re_sdk_types::components::Position3D;
    use skyrelay_actors::recorder::{EventKind, OpenOn};

    let selection = |open_on| {
        let file = TempFile::new("open-on");
        let options = RecorderOptions {
            open_on,
            ..RecorderOptions::default()
        };
        let mission = record(&file.0, 60.0, options);
        let decoded = decode(&file.0);
        let ranges: Vec<_> = cells(
            &decoded.blueprint_chunks,
            TimePanelBlueprint::descriptor_time_selection().component,
        )
        .into_values()
        .flatten()
        .flat_map(|c| AbsoluteTimeRange::from_arrow(c.as_ref()).expect("range"))
        .map(|r| (r.0.min.0, r.0.max.0))
        .collect();
        let eyes: Vec<[f32; 3]> = cells(
            &decoded.blueprint_chunks,
            EyeControls3D::descriptor_position().component,
        )
        .into_values()
        .flatten()
        .flat_map(|c| Position3D::from_arrow(c.as_ref()).expect("position"))
        .map(|p| [p.x(), p.y(), p.z()])
        .collect();
        let play: Vec<PlayState> = cells(
            &decoded.blueprint_chunks,
            TimePanelBlueprint::descriptor_play_state().component,
        )
        .into_values()
        .flatten()
        .flat_map(|c| PlayState::from_arrow(c.as_ref()).expect("play state"))
        .collect();
        let looping: Vec<LoopMode> = cells(
            &decoded.blueprint_chunks,
            TimePanelBlueprint::descriptor_loop_mode().component,
        )
        .into_values()
        .flatten()
        .flat_map(|c| LoopMode::from_arrow(c.as_ref()).expect("loop mode"))
        .collect();
        (mission, ranges, eyes, play, looping)
    };

    let (mission, ranges, eyes, play, looping) = selection(OpenOn::Handover(1));
    assert!(
        !play.is_empty() && play.iter().all(|p| *p == PlayState::Playing),
        "{play:?}"
    );
    assert!(
        !looping.is_empty() && looping.iter().all(|l| *l == LoopMode::Selection),
        "{looping:?}"
    );
    // The handover's window: 3 s before uav1's release or uav2's attach, whichever is first,
    // to 10 s after the later.
    let events = mission.events();
    let time_of = |uav, kind| {
        events
            .iter()
            .find(|e| e.uav == Some(uav) && e.kind == kind)
            .map(|e| e.time_s)
            .expect("event")
    };
    let (release, attach) = (
        time_of(0, EventKind::Release),
        time_of(1, EventKind::Attach),
    );
    let ns = |s: f64| (s * 1e9).round() as i64;
    assert_eq!(
        ranges,
        [(
            ns(release.min(attach) - 3.0),
            ns(release.max(attach) + 10.0)
        )]
    );
    // The camera stands outside the zone, at least its radius away from it.
    let zone = &mission.scene.handover_zones[0];
    let centre = skyrelay::frames::ned_to_enu(zone.center_ned);
    assert_eq!(eyes.len(), 1, "{eyes:?}");
    let away = ((eyes[0][0] as f64 - centre.x).powi(2)
        + (eyes[0][1] as f64 - centre.y).powi(2)
        + (eyes[0][2] as f64 - centre.z).powi(2))
    .sqrt();
    assert!(
        away > 2.0 * zone.radius_m,
        "{away} m from the zone's centre"
    );

    let (_, ranges, _, play, looping) = selection(OpenOn::Overview);
    assert!(ranges.is_empty(), "{ranges:?}");
    assert!(
        !play.is_empty() && play.iter().all(|p| *p == PlayState::Following),
        "{play:?}"
    );
    assert!(looping.is_empty(), "{looping:?}");
}
