//! The default viewer layout: the 3D scene and the event log on the left, the report's time
//! series on the right.

use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial3DView, Tabs, TextLogView, TimePanel,
    TimeSeriesView, Vertical,
};

use super::SIM_TIME;
use super::layout::{EVENTS, Layout, PLOTS, WORLD};
use super::records::SceneRecord;

fn series(name: impl Into<String>, contents: Vec<String>) -> ContainerLike {
    TimeSeriesView::new(name).with_contents(contents).into()
}

/// The layout for `scene` (it names one panel per UAV, so it depends on the scene).
///
/// ```text
/// ┌──────────────────────┬───────────────────────────────────────┐
/// │                      │ [Tracking] Errors  Mass & inputs Links│
/// │     3D: world        │  uav1 desired vs actual x, y, z       │
/// │                      │  uav2 desired vs actual x, y, z       │
/// │                      ├───────────────────────────────────────┤
/// ├──────────────────────┤  mass: true vs estimated (all UAVs)   │
/// │   events (text log)  │  distance between UAVs                │
/// └──────────────────────┴───────────────────────────────────────┘
/// ```
pub fn default_blueprint(scene: &SceneRecord) -> Blueprint {
    let layout = Layout::new(scene);
    let n = layout.uavs.len();
    let per_uav = |what: &str| -> Vec<String> {
        (0..n)
            .map(|i| format!("/{}", layout.uav_plot(i, what)))
            .collect()
    };

    let tracking: Vec<ContainerLike> = (0..n)
        .map(|i| {
            series(
                format!("{}: desired vs actual position (ENU)", scene.uavs[i].name),
                vec![format!("/{}", layout.uav_plot(i, "position"))],
            )
        })
        .collect();

    let mut errors: Vec<ContainerLike> = Vec::new();
    for i in 0..n {
        let name = &scene.uavs[i].name;
        errors.push(series(
            format!("{name}: position error"),
            vec![format!("/{}", layout.uav_plot(i, "position_error"))],
        ));
        errors.push(series(
            format!("{name}: velocity error"),
            vec![format!("/{}", layout.uav_plot(i, "velocity_error"))],
        ));
        errors.push(series(
            format!("{name}: attitude error"),
            vec![format!("/{}", layout.uav_plot(i, "attitude_error"))],
        ));
    }

    let inputs: Vec<ContainerLike> = vec![
        series("Mass: true vs estimated", per_uav("mass")),
        series("Thrust u_T", per_uav("thrust")),
        series("Torques τ_b", per_uav("torque")),
        series("Attitude", per_uav("attitude")),
    ];

    let links: Vec<ContainerLike> = vec![
        series(
            "Distance between UAVs",
            vec![format!("/{PLOTS}/distance/**")],
        ),
        series(
            "Link latency",
            (0..layout.links.len())
                .map(|i| format!("/{}", layout.link_plot(i, "latency")))
                .collect(),
        ),
        series(
            "Dropped messages",
            (0..layout.links.len())
                .map(|i| format!("/{}", layout.link_plot(i, "dropped")))
                .collect(),
        ),
    ];

    let summary = Vertical::new([
        series("Mass: true vs estimated", per_uav("mass")),
        series(
            "Distance between UAVs",
            vec![format!("/{PLOTS}/distance/**")],
        ),
    ]);

    let right = Vertical::new([
        Tabs::new([
            Vertical::new(tracking).with_name("Tracking").into(),
            Vertical::new(errors).with_name("Errors").into(),
            Vertical::new(inputs).with_name("Mass & inputs").into(),
            Vertical::new(links).with_name("Links").into(),
        ])
        .into(),
        summary.into(),
    ])
    .with_row_shares([3.0, 2.0]);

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
        .with_time_panel(TimePanel::new().with_timeline(SIM_TIME))
}
