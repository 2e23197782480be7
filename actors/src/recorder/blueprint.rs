//! The default viewer layout: the 3D scene and the event log on the left, the report's time
//! series on the right.

use rerun::SeriesLines;
use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial3DView, Tabs,
    TextLogView, TimePanel, TimeSeriesView, Vertical,
};

use super::SIM_TIME;
use super::layout::{EVENTS, Layout, WORLD};
use super::records::SceneRecord;

/// A time-series view of whole entities.
fn series(name: impl Into<String>, paths: impl IntoIterator<Item = String>) -> ContainerLike {
    TimeSeriesView::new(name)
        .with_contents(paths.into_iter().map(|p| format!("/{p}")))
        .into()
}

/// A time-series view of the series `visible` of the entity `path` (the others are hidden in this
/// view only; several series share one entity so that each frame writes fewer chunks).
fn series_subset(name: impl Into<String>, path: &str, visible: &[bool]) -> ContainerLike {
    TimeSeriesView::new(name)
        .with_contents([format!("/{path}")])
        .with_override(
            format!("/{path}"),
            &SeriesLines::update_fields().with_visible_series(visible.iter().copied()),
        )
        .into()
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
    let layout = Layout::new(scene);
    let n = layout.uavs.len();
    let per_uav =
        |what: &str| -> Vec<String> { (0..n).map(|i| layout.uav_plot(i, what)).collect() };

    let tracking: Vec<ContainerLike> = (0..n)
        .map(|i| {
            series(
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
                series_subset(format!("{name}: position error (ENU)"), &path, &pick(0)),
                series_subset(format!("{name}: velocity error (ENU)"), &path, &pick(1)),
                series_subset(format!("{name}: attitude error"), &path, &pick(2)),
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
                series_subset(
                    format!("{name}: thrust u_T"),
                    &path,
                    &[true, false, false, false],
                ),
                series_subset(
                    format!("{name}: torques τ_b"),
                    &path,
                    &[false, true, true, true],
                ),
            ])
            .into()
        })
        .collect();

    let mut overview = tracking;
    overview.push(series("Mass: true vs estimated", per_uav("mass")));
    overview.push(series("Distance between UAVs", [layout.distance()]));

    let links: Vec<ContainerLike> = vec![
        series("Distance between UAVs", [layout.distance()]),
        series("Link latency", [layout.link_plot("latency")]),
        series("Dropped messages", [layout.link_plot("dropped")]),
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
