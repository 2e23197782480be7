//! The default viewer layout: the 3D scene and the event log on the left, the report's time
//! series on the right, one tab per pickup and per handover zoomed to it. The view properties
//! the blueprint API cannot set are kept beside it ([`Property`]); sending both is
//! [`blueprint_messages`](super::blueprint_messages)'.

use rerun::blueprint::components::{Corner2D, LoopMode, PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial3DView, Tabs,
    TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::datatypes::{TimeInt, TimeRange, TimeRangeBoundary, VisibleTimeRange};
use rerun::external::re_log_types;
use rerun::external::re_sdk_types::blueprint::archetypes::{
    PlotLegend, TextLogColumns, TimeAxis, VisibleTimeRanges,
};
use rerun::external::re_sdk_types::blueprint::datatypes::{TextLogColumn, TextLogColumnKind};
use rerun::{AsComponents, SeriesLines};

use super::camera::{event_eye, mission_eye};
use super::layout::{DETAILS, EVENTS, Layout, WORLD};
use super::options::{SIM_TIME, STEP};
use super::records::SceneRecord;

/// The x-axis range of every plot: the whole timeline, however long the run.
pub fn whole_run() -> TimeRange {
    TimeRange {
        start: TimeRangeBoundary::Infinite,
        end: TimeRangeBoundary::Infinite,
    }
}

/// The x-axis range `[start_s, end_s]` of simulated time.
pub fn window(start_s: f64, end_s: f64) -> TimeRange {
    let ns = |s: f64| TimeInt((s * 1e9).round() as i64);
    TimeRange {
        start: TimeRangeBoundary::Absolute(ns(start_s)),
        end: TimeRangeBoundary::Absolute(ns(end_s)),
    }
}

/// A tab zoomed on one event: which UAVs it involves and the time window [s].
#[derive(Debug, Clone, PartialEq)]
pub struct EventTab {
    /// Tab title, e.g. `Pickup (uav1, 12.3 s)`.
    pub name: String,
    /// UAV indices whose plots the tab shows.
    pub uavs: Vec<usize>,
    /// Start of the window [s].
    pub start_s: f64,
    /// End of the window [s].
    pub end_s: f64,
    /// Where the event happens, world NED [m] (the camera's target when the tab opens).
    pub focus_ned: Option<skyrelay::DVec3>,
    /// What the 3D camera keeps in view when the tab opens, world NED [m]: the zone's edge and
    /// the UAVs where they were at the event.
    pub frame_ned: Vec<skyrelay::DVec3>,
    /// The viewer opens on this tab, the 3D camera on the event (`focus_ned`, `frame_ned`).
    pub opens: bool,
}

/// A view property to send: `view/<id>/<name>` and its archetype.
pub(super) type Property = (String, Box<dyn AsComponents>);

/// Makes the views and keeps the properties each needs.
#[derive(Default)]
struct Views {
    /// Blueprint paths of the time-series views and their x-axis range.
    plots: Vec<(String, TimeRange)>,
    properties: Vec<Property>,
    /// x-axis range of the plots made now.
    range: Option<TimeRange>,
}

impl Views {
    fn keep(&mut self, view: TimeSeriesView) -> ContainerLike {
        let view: ContainerLike = view.into();
        if let Some(path) = path_of(&view) {
            let range = self.range.unwrap_or_else(whole_run);
            self.properties.push((
                format!("{path}/TimeAxis"),
                Box::new(TimeAxis::new().with_view_range(range)),
            ));
            // Bottom right: the runs end level and quiet, the interesting part is on the left.
            self.properties.push((
                format!("{path}/PlotLegend"),
                Box::new(PlotLegend::new().with_corner(Corner2D::RightBottom)),
            ));
            self.plots.push((path, range));
        }
        view
    }

    /// A time-series view of whole entities (and their event markers under `marks`).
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
    /// chunks), plus the entities `extra` (markers).
    fn subset(
        &mut self,
        name: impl Into<String>,
        path: &str,
        visible: &[bool],
        extra: impl IntoIterator<Item = String>,
    ) -> ContainerLike {
        let mut contents = vec![format!("/{path}")];
        contents.extend(extra.into_iter().map(|p| format!("/{p}")));
        self.keep(
            TimeSeriesView::new(name)
                .with_contents(contents)
                .with_override(
                    format!("/{path}"),
                    &SeriesLines::update_fields().with_visible_series(visible.iter().copied()),
                ),
        )
    }
}

/// The layout for `scene` and `tabs` (it names one panel per UAV and one tab per event).
///
/// ```text
/// ┌───────────────────────┬──────────────────────────────────────────────────────────────┐
/// │                       │ [Overview] Errors Thrust & torques Reference Yaw Links       │
/// │     3D: world         │            Pickup (uav1, 12.3 s)  Handover 1 (…)              │
/// │                       │   uav1 desired vs actual x, y, z [m]                          │
/// │                       │   uav2 desired vs actual x, y, z [m]                          │
/// ├───────────────────────┤   mass: true vs estimated [kg]                                │
/// │ [Events] Details      │   distance between UAVs [m]                                   │
/// └───────────────────────┴──────────────────────────────────────────────────────────────┘
/// ```
pub fn default_blueprint(scene: &SceneRecord, tabs: &[EventTab]) -> Blueprint {
    build(scene, tabs, &mut Views::default())
}

/// [`default_blueprint`] for `scene` and `tabs`, with the view properties it needs.
pub(super) fn default_blueprint_with_properties(
    scene: &SceneRecord,
    tabs: &[EventTab],
) -> (Blueprint, Vec<Property>) {
    let mut views = Views::default();
    let blueprint = build(scene, tabs, &mut views);
    (blueprint, views.properties)
}

/// The blueprint paths (`view/<id>`) of [`default_blueprint`]'s time-series views with their
/// x-axis ranges.
pub fn blueprint_plots(scene: &SceneRecord, tabs: &[EventTab]) -> Vec<(String, TimeRange)> {
    let mut views = Views::default();
    build(scene, tabs, &mut views);
    views.plots
}

/// A visible time range from the start of the run up to the time cursor, on both timelines
/// (a per-entity override in a 3D view draws every row logged so far, not only the latest).
fn up_to_cursor() -> VisibleTimeRanges {
    let range = TimeRange {
        start: TimeRangeBoundary::Infinite,
        end: TimeRangeBoundary::AT_CURSOR,
    };
    VisibleTimeRanges::new([SIM_TIME, STEP].map(|timeline| VisibleTimeRange {
        timeline: timeline.into(),
        range,
    }))
}

fn text_log(name: &str, origin: &str, views: &mut Views) -> ContainerLike {
    let view: ContainerLike = TextLogView::new(name)
        .with_origin(format!("/{origin}"))
        .into();
    let Some(path) = path_of(&view) else {
        return view;
    };
    // The source is the first word of each text; the entity column would be cut anyway.
    views.properties.push((
        format!("{path}/TextLogColumns"),
        Box::new(TextLogColumns::new().with_text_log_columns([
            TextLogColumn {
                visible: true.into(),
                kind: TextLogColumnKind::LogLevel,
            },
            TextLogColumn {
                visible: true.into(),
                kind: TextLogColumnKind::Body,
            },
            TextLogColumn {
                visible: false.into(),
                kind: TextLogColumnKind::EntityPath,
            },
        ])),
    ));
    view
}

/// The blueprint path (`view/<id>`) of a view.
fn path_of(view: &ContainerLike) -> Option<String> {
    match view {
        ContainerLike::View(v) => Some(v.blueprint_path().to_string()),
        _ => None,
    }
}

fn build(scene: &SceneRecord, tabs: &[EventTab], views: &mut Views) -> Blueprint {
    let layout = Layout::new(scene);
    let n = layout.uavs.len();
    let name = |i: usize| scene.uavs[i].name.clone();
    let marks = |i: usize, plot: &str| format!("{}/**", layout.marks(i, plot));

    let tracking = |views: &mut Views, i: usize| {
        views.series(
            format!("{}: desired vs actual position (ENU) [m]", name(i)),
            [layout.uav_plot(i, "position"), marks(i, "position")],
        )
    };
    let mass = |views: &mut Views, uavs: &[usize]| {
        views.series(
            "Mass: true vs estimated [kg]",
            uavs.iter()
                .flat_map(|&i| [layout.uav_plot(i, "mass"), marks(i, "mass")]),
        )
    };
    // `errors` holds e_p (3), e_v (3), e_η (3).
    let pick = |k: usize, of: usize, width: usize| -> Vec<bool> {
        (0..width).map(|j| j / of == k).collect()
    };
    let error = |views: &mut Views, i: usize, k: usize| {
        let (what, unit) = [
            ("position error (ENU)", "m"),
            ("velocity error (ENU)", "m/s"),
            ("attitude error", "rad"),
        ][k];
        let extra = (k == 0).then(|| marks(i, "errors"));
        views.subset(
            format!("{}: {what} [{unit}]", name(i)),
            &layout.uav_plot(i, "errors"),
            &pick(k, 3, 9),
            extra,
        )
    };
    let thrust = |views: &mut Views, i: usize| {
        views.subset(
            format!("{}: thrust u_T [N]", name(i)),
            &layout.uav_plot(i, "inputs"),
            &[true, false, false, false],
            [marks(i, "inputs")],
        )
    };
    let distance =
        |views: &mut Views| views.series("Distance between UAVs [m]", [layout.distance()]);

    let mut overview: Vec<ContainerLike> = (0..n).map(|i| tracking(views, i)).collect();
    overview.push(mass(views, &(0..n).collect::<Vec<_>>()));
    overview.push(distance(views));

    let errors: Vec<ContainerLike> = (0..n)
        .map(|i| Vertical::new((0..3).map(|k| error(views, i, k)).collect::<Vec<_>>()).into())
        .collect();

    let inputs: Vec<ContainerLike> = (0..n)
        .map(|i| {
            Vertical::new([
                thrust(views, i),
                views.subset(
                    format!("{}: torques τ_b [N m]", name(i)),
                    &layout.uav_plot(i, "inputs"),
                    &[false, true, true, true],
                    None::<String>,
                ),
            ])
            .into()
        })
        .collect();

    // The report's reference figures: v_d and a_d (7-10), the acceleration error (24).
    let reference: Vec<ContainerLike> = (0..n)
        .map(|i| {
            let v = layout.uav_plot(i, "velocity");
            let a = layout.uav_plot(i, "acceleration");
            Vertical::new([
                // All six of the entity's series: no override needed.
                views.series(
                    format!("{}: desired vs actual velocity (ENU) [m/s]", name(i)),
                    [v],
                ),
                views.subset(
                    format!("{}: desired vs actual acceleration (ENU) [m/s²]", name(i)),
                    &a,
                    &pick(0, 6, 9),
                    None::<String>,
                ),
                views.subset(
                    format!("{}: acceleration error a_d − a (ENU) [m/s²]", name(i)),
                    &a,
                    &pick(2, 3, 9),
                    None::<String>,
                ),
            ])
            .into()
        })
        .collect();

    // Yaw (25-27): ψ_d vs ψ, yaw-rate and yaw-acceleration errors, and the yaw torque they
    // explain.
    let yaw: Vec<ContainerLike> = (0..n)
        .map(|i| {
            let y = layout.uav_plot(i, "yaw");
            Vertical::new([
                views.subset(
                    format!("{}: yaw reference ψ_d vs ψ [rad]", name(i)),
                    &y,
                    &[true, true, false, false],
                    None::<String>,
                ),
                views.subset(
                    format!("{}: yaw-rate error ψ̇_d − ψ̇ [rad/s]", name(i)),
                    &y,
                    &[false, false, true, false],
                    None::<String>,
                ),
                views.subset(
                    format!("{}: yaw-acceleration error ψ̈_d − ψ̈ [rad/s²]", name(i)),
                    &y,
                    &[false, false, false, true],
                    None::<String>,
                ),
                views.subset(
                    format!("{}: yaw torque τ_b z [N m]", name(i)),
                    &layout.uav_plot(i, "inputs"),
                    &[false, false, false, true],
                    None::<String>,
                ),
            ])
            .into()
        })
        .collect();

    let links: Vec<ContainerLike> = vec![
        distance(views),
        views.series("Link latency [ms]", [layout.link_plot("latency")]),
        views.series("Dropped messages [-]", [layout.link_plot("dropped")]),
    ];

    let mut right: Vec<ContainerLike> = vec![
        Vertical::new(overview).with_name("Overview").into(),
        Horizontal::new(errors).with_name("Errors").into(),
        Horizontal::new(inputs).with_name("Thrust & torques").into(),
        Horizontal::new(reference).with_name("Reference").into(),
        Horizontal::new(yaw).with_name("Yaw").into(),
        Vertical::new(links).with_name("Links").into(),
    ];
    if scene.cable_length_m.is_some() {
        // A load on a cable: how hard it pulls and how far it swings, while a UAV holds it.
        let mut cable = vec![
            views.series("Cable tension [N]", [layout.cable_plot("tension")]),
            views.series(
                "Swing angle from the vertical [deg]",
                [layout.cable_plot("swing")],
            ),
        ];
        if !scene.team_members.is_empty() {
            // A team's load: how far it strays from its path, and the mass the team flies.
            cable.push(views.series(
                "Team: load from its path [m]",
                [layout.team_plot("load_error")],
            ));
            cable.push(views.series(
                "Team: load mass flown [kg]",
                [layout.team_plot("load_mass")],
            ));
        }
        right.push(Vertical::new(cable).with_name("Cable").into());
    }
    for tab in tabs {
        views.range = Some(window(tab.start_s, tab.end_s));
        let uavs: Vec<usize> = tab.uavs.iter().copied().filter(|&i| i < n).collect();
        let row = |views: &mut Views, f: &dyn Fn(&mut Views, usize) -> ContainerLike| {
            ContainerLike::from(Horizontal::new(
                uavs.iter().map(|&i| f(views, i)).collect::<Vec<_>>(),
            ))
        };
        let mut rows = vec![
            row(views, &|v, i| tracking(v, i)),
            row(views, &|v, i| error(v, i, 0)),
            mass(views, &uavs),
            row(views, &|v, i| thrust(v, i)),
        ];
        if n > 1 {
            rows.push(distance(views));
        }
        let tab_view: ContainerLike = Vertical::new(rows).with_name(tab.name.clone()).into();
        if tab.opens {
            // The viewer opens on the first tab.
            right.insert(0, tab_view);
        } else {
            right.push(tab_view);
        }
        views.range = None;
    }

    let mission: ContainerLike = Spatial3DView::new("Mission")
        .with_origin(format!("/{WORLD}"))
        .into();
    let focus = tabs
        .iter()
        .find(|t| t.opens)
        .and_then(|t| event_eye(scene, t.focus_ned, &t.frame_ned));
    if let (Some(eye), Some(path)) = (focus.or_else(|| mission_eye(scene)), path_of(&mission)) {
        views
            .properties
            .push((format!("{path}/EyeControls3D"), Box::new(eye)));
    }
    if let Some(path) = path_of(&mission) {
        // The trails are one piece per row: shown from the start up to the time cursor.
        let trails = (0..n)
            .map(|i| layout.trail(i))
            .chain(scene.payload_half_extents_m.map(|_| layout.payload_trail()));
        for trail in trails {
            views.properties.push((
                format!("{path}/ViewContents/overrides/{trail}/visualizers"),
                Box::new(up_to_cursor()),
            ));
        }
    }
    let logs = Tabs::new([
        text_log("Events", EVENTS, views),
        text_log("Details (debug)", DETAILS, views),
    ]);
    let left = Vertical::new([mission, logs.into()]).with_row_shares([3.0, 1.2]);

    Blueprint::new(
        Horizontal::new([left.into(), Tabs::new(right).into()]).with_column_shares([1.2, 1.0]),
    )
    .with_auto_views(false)
    // Room for the views; both panels are one click away.
    .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
    .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
    // Follow the newest data (a live viewer tracks the run), or play the event a recording
    // opens on in a loop: its tab's window is the time selection.
    .with_time_panel(time_panel(tabs.iter().find(|t| t.opens)))
}

/// The time panel: on `sim_time`, collapsed, following the newest data; or, with an event to
/// open on, its window as the time selection, played in a loop. Rerun 0.36's blueprint cannot
/// place the time cursor (a file would open at its end, the UAVs landed), but a viewer that
/// plays a looped selection moves the cursor into it: the event is what one sees first.
fn time_panel(opening: Option<&EventTab>) -> TimePanel {
    let panel = TimePanel::new()
        .with_timeline(SIM_TIME)
        .with_state(PanelState::Collapsed);
    match opening {
        Some(tab) => {
            let ns = |s: f64| re_log_types::TimeInt::new_temporal((s * 1e9).round() as i64);
            panel
                .with_time_selection(ns(tab.start_s)..=ns(tab.end_s))
                .with_play_state(PlayState::Playing)
                .with_loop_mode(LoopMode::Selection)
        }
        None => panel.with_play_state(PlayState::Following),
    }
}
