//! The default viewer layout: the 3D scene and the event log on the left, the report's time
//! series on the right; every plot's time axis spans the whole run.
//!
//! The Rust blueprint API of rerun 0.36 builds containers and views but has no setter for a
//! time-series view's properties (`TimeSeriesView::axis_x`, the `TimeAxis` archetype; its
//! `View::add_property` is crate-private). The viewer reads a view's property `P` from the
//! blueprint entity `view/<view id>/P`, so [`send_default_blueprint`] captures the blueprint's
//! messages, appends a `TimeAxis` with `view_range = [−∞, +∞]` ("as far as the recording goes")
//! for each time-series view, in the same blueprint store, and sends them all before the
//! activation command. Without it the 0.36 viewer opens a plot on a window of about 50 s around
//! the time cursor.

use rerun::SeriesLines;
use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel,
    Spatial3DView, Tabs, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::datatypes::{TimeRange, TimeRangeBoundary};
use rerun::external::re_sdk_types::blueprint::archetypes::TimeAxis;
use rerun::log::LogMsg;
use rerun::{RecordingStream, RecordingStreamBuilder, StoreKind};

use super::SIM_TIME;
use super::layout::{EVENTS, Layout, WORLD};
use super::records::SceneRecord;
use super::sink::{APPLICATION_ID, RecorderError};

/// Name of the property entity of a time-series view's x axis (`view/<id>/TimeAxis`).
const TIME_AXIS_PROPERTY: &str = "TimeAxis";

/// The x-axis range of every plot: the whole timeline, however long the run.
pub fn whole_run() -> TimeRange {
    TimeRange {
        start: TimeRangeBoundary::Infinite,
        end: TimeRangeBoundary::Infinite,
    }
}

/// Makes the time-series views and keeps their blueprint paths (`view/<id>`).
#[derive(Debug, Default)]
struct Plots(Vec<String>);

impl Plots {
    fn keep(&mut self, view: TimeSeriesView) -> ContainerLike {
        let view: ContainerLike = view.into();
        if let ContainerLike::View(v) = &view {
            self.0.push(v.blueprint_path().to_string());
        }
        view
    }

    /// A time-series view of whole entities.
    fn series(
        &mut self,
        name: impl Into<String>,
        paths: impl IntoIterator<Item = String>,
    ) -> ContainerLike {
        self.keep(
            TimeSeriesView::new(name).with_contents(paths.into_iter().map(|p| format!("/{p}"))),
        )
    }

    /// A time-series view of the series `visible` of the entity `path` (the others are hidden
    /// in this view only; several series share one entity so that each frame writes fewer
    /// chunks).
    fn subset(&mut self, name: impl Into<String>, path: &str, visible: &[bool]) -> ContainerLike {
        self.keep(
            TimeSeriesView::new(name)
                .with_contents([format!("/{path}")])
                .with_override(
                    format!("/{path}"),
                    &SeriesLines::update_fields().with_visible_series(visible.iter().copied()),
                ),
        )
    }
}

/// The layout for `scene` (it names one panel per UAV, so it depends on the scene).
///
/// ```text
/// ┌───────────────────────┬─────────────────────────────────────────────┐
/// │                       │ [Overview] Errors  Thrust & torques  Links  │
/// │     3D: world         │   uav1 desired vs actual x, y, z            │
/// │                       │   uav2 desired vs actual x, y, z            │
/// │                       │   mass: true vs estimated (all UAVs)        │
/// ├───────────────────────┤   distance between UAVs                     │
/// │   events (text log)   │                                             │
/// └───────────────────────┴─────────────────────────────────────────────┘
/// ```
///
/// Errors: one column per UAV with position, velocity and attitude errors; Thrust & torques:
/// one column per UAV; Links: distance, latency and dropped messages.
pub fn default_blueprint(scene: &SceneRecord) -> Blueprint {
    default_blueprint_and_plots(scene).0
}

/// The layout of [`default_blueprint`] and the blueprint paths (`view/<id>`) of its
/// time-series views.
pub fn default_blueprint_and_plots(scene: &SceneRecord) -> (Blueprint, Vec<String>) {
    let mut plots = Plots::default();
    let blueprint = build(scene, &mut plots);
    (blueprint, plots.0)
}

/// Sends [`default_blueprint`] to `rec` (active and default), with every time-series view's
/// time axis set to [`whole_run`] (see the module docs for why this goes around the API).
pub fn send_default_blueprint(
    scene: &SceneRecord,
    rec: &RecordingStream,
) -> Result<(), RecorderError> {
    let (blueprint, plots) = default_blueprint_and_plots(scene);
    // The blueprint's own messages, through a throw-away in-memory recording.
    let (capture, storage) = RecordingStreamBuilder::new(APPLICATION_ID).memory()?;
    blueprint.send(
        &capture,
        BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )?;
    let mut messages = Vec::new();
    let mut activation = None;
    for msg in storage.take() {
        match msg {
            LogMsg::BlueprintActivationCommand(cmd) => activation = Some(cmd),
            m if m.store_id().kind() == StoreKind::Blueprint => messages.push(m),
            _ => {} // the capture recording's own store info
        }
    }
    let Some(activation) = activation else {
        return Err(RecorderError::Input {
            field: "blueprint",
            problem: "rerun produced no blueprint activation".to_owned(),
        });
    };
    // The time-axis properties, in the same blueprint store.
    let (props, prop_storage) = RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_id(activation.blueprint_id.recording_id().clone())
        .blueprint()
        .memory()?;
    props.set_time_sequence("blueprint", 0);
    let axis = TimeAxis::new().with_view_range(whole_run());
    for view in &plots {
        props.log(format!("{view}/{TIME_AXIS_PROPERTY}"), &axis)?;
    }
    messages.extend(
        prop_storage
            .take()
            .into_iter()
            .filter(|m| matches!(m, LogMsg::ArrowMsg(..))),
    );
    rec.send_blueprint(messages, activation);
    Ok(())
}

fn build(scene: &SceneRecord, plots: &mut Plots) -> Blueprint {
    let layout = Layout::new(scene);
    let n = layout.uavs.len();
    let per_uav =
        |what: &str| -> Vec<String> { (0..n).map(|i| layout.uav_plot(i, what)).collect() };

    let tracking: Vec<ContainerLike> = (0..n)
        .map(|i| {
            plots.series(
                format!("{}: desired vs actual position (ENU)", scene.uavs[i].name),
                [layout.uav_plot(i, "position")],
            )
        })
        .collect();

    // `errors` holds e_p (3), e_v (3), e_η (3); one column per UAV, tall enough for the legend
    // (it lists the series hidden in a panel too, greyed out).
    let pick = |k: usize| -> Vec<bool> { (0..9).map(|j| j / 3 == k).collect() };
    let errors: Vec<ContainerLike> = (0..n)
        .map(|i| {
            let name = &scene.uavs[i].name;
            let path = layout.uav_plot(i, "errors");
            Vertical::new([
                plots.subset(format!("{name}: position error (ENU)"), &path, &pick(0)),
                plots.subset(format!("{name}: velocity error (ENU)"), &path, &pick(1)),
                plots.subset(format!("{name}: attitude error"), &path, &pick(2)),
            ])
            .into()
        })
        .collect();

    // `inputs` holds u_T then τ_b (3).
    let inputs: Vec<ContainerLike> = (0..n)
        .map(|i| {
            let name = &scene.uavs[i].name;
            let path = layout.uav_plot(i, "inputs");
            Vertical::new([
                plots.subset(
                    format!("{name}: thrust u_T"),
                    &path,
                    &[true, false, false, false],
                ),
                plots.subset(
                    format!("{name}: torques τ_b"),
                    &path,
                    &[false, true, true, true],
                ),
            ])
            .into()
        })
        .collect();

    let mut overview = tracking;
    overview.push(plots.series("Mass: true vs estimated", per_uav("mass")));
    overview.push(plots.series("Distance between UAVs", [layout.distance()]));

    let links: Vec<ContainerLike> = vec![
        plots.series("Distance between UAVs", [layout.distance()]),
        plots.series("Link latency", [layout.link_plot("latency")]),
        plots.series("Dropped messages", [layout.link_plot("dropped")]),
    ];

    let right = Tabs::new([
        Vertical::new(overview).with_name("Overview").into(),
        Horizontal::new(errors).with_name("Errors").into(),
        Horizontal::new(inputs).with_name("Thrust & torques").into(),
        Vertical::new(links).with_name("Links").into(),
    ]);

    let left = Vertical::new([
        Spatial3DView::new("Mission")
            .with_origin(format!("/{WORLD}"))
            .into(),
        TextLogView::new("Events")
            .with_origin(format!("/{EVENTS}"))
            .into(),
    ])
    .with_row_shares([3.0, 1.0]);

    Blueprint::new(Horizontal::new([left.into(), right.into()]).with_column_shares([1.2, 1.0]))
        .with_auto_views(false)
        // Room for the views; both panels are one click away.
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        // Follow the newest data: a live viewer tracks the run, a file opens at its end.
        .with_time_panel(
            TimePanel::new()
                .with_timeline(SIM_TIME)
                .with_state(PanelState::Collapsed)
                .with_play_state(PlayState::Following),
        )
}
