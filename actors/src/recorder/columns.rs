//! The per-frame time series, buffered and sent in columns: each UAV's pose, plots (position,
//! errors, mass, inputs, velocity, acceleration, yaw), trail and label; the payload's pose, trail
//! and holder label; the movers' poses; the distance of every UAV pair; every link's latency and
//! dropped messages ([`Frames`]). The recorder sends them every
//! [`RecorderOptions::flush_every_frames`] frames, with the markers and the text log of
//! [`events`](super::events).

use rerun::{Boxes3D, Color, Points3D, RecordingStream, Transform3D};

use super::buffers::{Series, TimedRows, Trail, send_in_time_order, step_i64, time_columns};
use super::cable::CableChannels;
use super::display::{attitude_quaternion, enu, enu_f64};
use super::error::RecorderError;
use super::events::{EventLog, UavAtEvent};
use super::layout::{self, Layout};
use super::options::RecorderOptions;
use super::records::{EventKind, EventLevel, EventRecord, FrameRecord, SceneRecord, UavInfo};
use super::style::{UavSeries, style_distance, style_links, style_uav_series, uav_color};

/// Every per-frame buffer, from one flush to the next.
#[derive(Debug)]
pub(super) struct Frames {
    steps: Vec<i64>,
    times: Vec<f64>,
    uavs: Vec<UavChannels>,
    movers: Vec<Vec<[f32; 3]>>,
    /// Latency of every link [ms], one series per link.
    latency: Option<Series>,
    /// Dropped messages of every link, one series per link.
    dropped: Option<Series>,
    /// Distance of every UAV pair [m], one series per pair.
    distance: Option<Series>,
    payload: Option<PayloadChannels>,
}

/// Per-UAV buffers.
#[derive(Debug)]
struct UavChannels {
    name: String,
    pose_path: String,
    translations: Vec<[f32; 3]>,
    rotations: Vec<rerun::Quaternion>,
    /// Desired and actual x, y, z (ENU) [m].
    position: Series,
    /// Position [m], velocity [m/s] (ENU) and attitude [rad] errors.
    errors: Series,
    /// True and estimated total mass [kg].
    mass: Series,
    /// Thrust u_T [N] and body torques τ_b [N m].
    inputs: Series,
    /// Desired and actual velocity (ENU) [m/s].
    velocity: Series,
    /// Desired and actual acceleration and their difference (ENU) [m/s²]; sparse (the actual
    /// acceleration is the backward difference of the velocity between two frames).
    acceleration: Series,
    /// ψ_d, ψ [rad], yaw-rate error [rad/s], yaw-acceleration error [rad/s²]; sparse (ψ̈ is the
    /// backward difference of ψ̇ between two frames).
    yaw: Series,
    /// Time [s], velocity (ENU) [m/s] and yaw rate [rad/s] of the previous frame.
    previous: Option<(f64, [f64; 3], f64)>,
    /// The value each marked plot shows now: z up [m], e_p z [m], estimated mass [kg], u_T [N].
    mark_values: [f64; 4],
    /// Where it is now, world NED [m].
    position_ned: skyrelay::DVec3,
    trail: Trail,
    phase: Option<String>,
    holds_payload: Option<bool>,
    labels: TimedRows<String>,
}

/// The payload's buffers.
#[derive(Debug)]
struct PayloadChannels {
    translations: Vec<[f32; 3]>,
    /// Its cable, in a cable mission.
    cable: Option<CableChannels>,
    trail: Trail,
    holder: Option<Option<usize>>,
    labels: TimedRows<String>,
}

impl UavChannels {
    /// Empty buffers for UAV `i`.
    fn new(layout: &Layout, i: usize, info: &UavInfo) -> Self {
        Self {
            name: info.name.clone(),
            pose_path: layout.uav(i),
            translations: Vec::new(),
            rotations: Vec::new(),
            position: Series::new(layout.uav_plot(i, "position"), 6),
            errors: Series::new(layout.uav_plot(i, "errors"), 9),
            mass: Series::new(layout.uav_plot(i, "mass"), 2),
            inputs: Series::new(layout.uav_plot(i, "inputs"), 4),
            velocity: Series::new(layout.uav_plot(i, "velocity"), 6),
            acceleration: Series::sparse(layout.uav_plot(i, "acceleration"), 9),
            yaw: Series::sparse(layout.uav_plot(i, "yaw"), 4),
            previous: None,
            mark_values: [0.0; 4],
            position_ned: skyrelay::DVec3::ZERO,
            trail: Trail::new(layout.trail(i), uav_color(i), 2.5),
            phase: None,
            holds_payload: None,
            labels: TimedRows::default(),
        }
    }
}

impl UavChannels {
    /// Its plotted series, for their styles.
    fn series(&self) -> UavSeries<'_> {
        UavSeries {
            name: &self.name,
            position: &self.position,
            errors: &self.errors,
            mass: &self.mass,
            inputs: &self.inputs,
            velocity: &self.velocity,
            acceleration: &self.acceleration,
            yaw: &self.yaw,
        }
    }
}

impl PayloadChannels {
    /// Empty buffers for the payload (and its cables, one per name of `cables`).
    fn new(
        rec: &RecordingStream,
        layout: &Layout,
        cables: Option<Vec<String>>,
    ) -> Result<Self, RecorderError> {
        Ok(Self {
            translations: Vec::new(),
            cable: cables
                .map(|names| CableChannels::new(rec, layout, names))
                .transpose()?,
            trail: Trail::new(layout.payload_trail(), Color::from_rgb(240, 150, 30), 1.5),
            holder: None,
            labels: TimedRows::default(),
        })
    }
}

/// The distance of every UAV pair, one series per pair; `None` without pairs.
fn pair_distance_series(layout: &Layout) -> Option<Series> {
    if layout.pairs.is_empty() {
        None
    } else {
        Some(Series::new(layout.distance(), layout.pairs.len()))
    }
}

/// Every link's latency (sparse) and dropped messages, one series per link; `None` without
/// links.
fn link_series(scene: &SceneRecord, layout: &Layout) -> Option<(Series, Series)> {
    if scene.links.is_empty() {
        None
    } else {
        let n = scene.links.len();
        let latency = Series::sparse(layout.link_plot("latency"), n);
        let dropped = Series::new(layout.link_plot("dropped"), n);
        Some((latency, dropped))
    }
}

impl Frames {
    /// Empty buffers for `scene`; sends the series' styles (names, colours, widths).
    pub(super) fn new(
        rec: &RecordingStream,
        scene: &SceneRecord,
        layout: &Layout,
    ) -> Result<Self, RecorderError> {
        let mut uavs = Vec::with_capacity(scene.uavs.len());
        for (i, info) in scene.uavs.iter().enumerate() {
            let ch = UavChannels::new(layout, i, info);
            style_uav_series(rec, &ch.series(), i)?;
            uavs.push(ch);
        }

        let distance = pair_distance_series(layout);
        if let Some(series) = &distance {
            style_distance(rec, series, scene, layout)?;
        }

        let (latency, dropped) = match link_series(scene, layout) {
            Some((latency, dropped)) => {
                style_links(rec, &latency, &dropped, scene)?;
                (Some(latency), Some(dropped))
            }
            None => (None, None),
        };

        let payload = scene
            .payload_half_extents_m
            .map(|_| PayloadChannels::new(rec, layout, cable_names(scene)))
            .transpose()?;
        Ok(Self {
            steps: Vec::new(),
            times: Vec::new(),
            uavs,
            movers: vec![Vec::new(); scene.moving_obstacles.len()],
            latency,
            dropped,
            distance,
            payload,
        })
    }

    /// Frames buffered since the last [`Frames::send`].
    pub(super) fn buffered(&self) -> usize {
        self.steps.len()
    }

    /// What UAV `uav`'s marked plots show now (where an event's markers go) and where it is.
    pub(super) fn uav_now(&self, uav: usize) -> Option<UavAtEvent> {
        self.uavs.get(uav).map(|ch| UavAtEvent {
            marks: ch.mark_values,
            position_ned: ch.position_ned,
        })
    }

    fn check_frame(&self, frame: &FrameRecord) -> Result<(), RecorderError> {
        let mismatch = |field, got: usize, want: usize, what: &str| {
            Err(RecorderError::Input {
                field,
                problem: format!(
                    "step {}: {got} entries, but the scene has {want} {what}",
                    frame.step
                ),
            })
        };
        if frame.uavs.len() != self.uavs.len() {
            return mismatch("frame.uavs", frame.uavs.len(), self.uavs.len(), "UAVs");
        }
        if frame.moving_obstacles_ned.len() != self.movers.len() {
            return mismatch(
                "frame.moving_obstacles_ned",
                frame.moving_obstacles_ned.len(),
                self.movers.len(),
                "moving obstacles",
            );
        }
        let links = self.latency.as_ref().map_or(0, |s| s.width);
        if frame.links.len() != links {
            return mismatch("frame.links", frame.links.len(), links, "links");
        }
        if frame.payload.is_some() != self.payload.is_some() {
            return Err(RecorderError::Input {
                field: "frame.payload",
                problem: format!(
                    "step {}: payload {} but the scene {}",
                    frame.step,
                    if frame.payload.is_some() {
                        "given"
                    } else {
                        "missing"
                    },
                    if self.payload.is_some() {
                        "has one"
                    } else {
                        "has none"
                    },
                ),
            });
        }
        if !frame.time_s.is_finite() {
            return Err(RecorderError::Input {
                field: "frame.time_s",
                problem: format!("step {}: not finite ({})", frame.step, frame.time_s),
            });
        }
        Ok(())
    }

    /// Buffers one frame; a UAV's phase change becomes an event of that UAV in `log`.
    pub(super) fn push(
        &mut self,
        frame: &FrameRecord,
        options: &RecorderOptions,
        layout: &Layout,
        log: &mut EventLog,
    ) -> Result<(), RecorderError> {
        self.check_frame(frame)?;
        let (step, t) = (frame.step, frame.time_s);
        self.steps.push(step_i64(step));
        self.times.push(t);

        for (ch, s) in self.uavs.iter_mut().zip(&frame.uavs) {
            let p = enu(s.position_ned);
            ch.translations.push(p);
            ch.rotations.push(attitude_quaternion(s.attitude_rpy_rad));
            let [x, y, z] = enu_f64(s.position_ned);
            let [xd, yd, zd] = enu_f64(s.desired_position_ned);
            ch.position.push(&[xd, x, yd, y, zd, z]);
            let [epx, epy, epz] = enu_f64(s.position_error_ned);
            let [evx, evy, evz] = enu_f64(s.velocity_error_ned);
            let [er, ep, ey] = s.attitude_error_rpy_rad.to_array();
            ch.errors.push(&[epx, epy, epz, evx, evy, evz, er, ep, ey]);
            ch.mass.push(&[s.true_mass_kg, s.estimated_mass_kg]);
            let [tx, ty, tz] = s.torque_body_nm.to_array();
            ch.inputs.push(&[s.thrust_n, tx, ty, tz]);
            let v = enu_f64(s.velocity_ned);
            let vd = enu_f64(s.desired_velocity_ned);
            ch.velocity.push(&[vd[0], vd[1], vd[2], v[0], v[1], v[2]]);
            let [psi_d, psi_dot_d, psi_ddot_d] = s.yaw_reference.to_array();
            let [psi, psi_dot] = s.yaw_and_rate;
            if let Some((t_prev, v_prev, psi_dot_prev)) = ch.previous
                && t > t_prev
            {
                let dt = t - t_prev;
                let ad = enu_f64(s.desired_acceleration_ned);
                let a: [f64; 3] = std::array::from_fn(|k| (v[k] - v_prev[k]) / dt);
                let ea: [f64; 3] = std::array::from_fn(|k| ad[k] - a[k]);
                ch.acceleration.push_at(
                    step,
                    t,
                    &[ad[0], ad[1], ad[2], a[0], a[1], a[2], ea[0], ea[1], ea[2]],
                );
                let psi_ddot = (psi_dot - psi_dot_prev) / dt;
                ch.yaw.push_at(
                    step,
                    t,
                    &[psi_d, psi, psi_dot_d - psi_dot, psi_ddot_d - psi_ddot],
                );
            }
            ch.previous = Some((t, v, psi_dot));
            ch.mark_values = [z, epz, s.estimated_mass_kg, s.thrust_n];
            ch.position_ned = s.position_ned;
            ch.trail.sample(step, t, p, options);

            if ch.holds_payload != Some(s.holds_payload) {
                ch.holds_payload = Some(s.holds_payload);
                let label = if s.holds_payload {
                    format!("{} + payload", ch.name)
                } else {
                    ch.name.clone()
                };
                ch.labels.push(step, t, label);
            }
        }

        // Phase changes become events of that UAV.
        for i in 0..self.uavs.len() {
            let phase = &frame.uavs[i].phase;
            if self.uavs[i].phase.as_deref() != Some(&**phase) {
                let text = match &self.uavs[i].phase {
                    Some(old) => format!("phase {old} -> {phase}"),
                    None => format!("phase {phase}"),
                };
                self.uavs[i].phase = Some(phase.to_string());
                let event = EventRecord {
                    step,
                    time_s: t,
                    level: EventLevel::Info,
                    source: Some(self.uavs[i].name.clone()),
                    text,
                    kind: EventKind::Other,
                    uav: Some(i),
                };
                log.record(&event, layout, self.uav_now(i));
            }
        }

        if let Some(series) = self.distance.as_mut() {
            for &(a, b) in &layout.pairs {
                let d = frame.uavs[a]
                    .position_ned
                    .distance(frame.uavs[b].position_ned);
                series.values.push(d);
            }
        }
        for (buf, &p) in self.movers.iter_mut().zip(&frame.moving_obstacles_ned) {
            buf.push(enu(p));
        }
        if let (Some(latency), Some(dropped)) = (self.latency.as_mut(), self.dropped.as_mut()) {
            // A latency exists once a link has carried a message; rows start when all have.
            if frame.links.iter().all(|l| l.latency_s.is_finite()) {
                let row: Vec<f64> = frame.links.iter().map(|l| l.latency_s * 1e3).collect();
                latency.push_at(step, t, &row);
            }
            for l in &frame.links {
                dropped.values.push(l.dropped_total as f64);
            }
        }
        if let (Some(ch), Some(p)) = (self.payload.as_mut(), frame.payload.as_ref()) {
            ch.translations.push(enu(p.position_ned));
            ch.trail.sample(step, t, enu(p.position_ned), options);
            if let Some(cable) = ch.cable.as_mut() {
                cable.push(step, t, p);
            }
            if ch.holder != Some(p.holder) {
                ch.holder = Some(p.holder);
                let label = match p.holder {
                    Some(h) => match self.uavs.get(h) {
                        Some(u) => format!("payload (held by {})", u.name),
                        None => format!("payload (held by #{h})"),
                    },
                    None => "payload".to_owned(),
                };
                ch.labels.push(step, t, label);
            }
        }
        Ok(())
    }

    /// Sends every buffer as columns.
    pub(super) fn send(
        &mut self,
        rec: &RecordingStream,
        layout: &Layout,
    ) -> Result<(), RecorderError> {
        let rows = self.steps.len();
        let times = time_columns(&self.steps, &self.times);
        self.steps.clear();
        self.times.clear();

        for ch in &mut self.uavs {
            if rows > 0 {
                let columns = Transform3D::update_fields()
                    .with_many_translation(ch.translations.drain(..))
                    .with_many_quaternion(ch.rotations.drain(..))
                    .columns_of_unit_batches()?;
                send_in_time_order(rec, ch.pose_path.as_str(), times.clone(), columns)?;
            }
            for series in [
                &mut ch.position,
                &mut ch.errors,
                &mut ch.mass,
                &mut ch.inputs,
                &mut ch.velocity,
                &mut ch.acceleration,
                &mut ch.yaw,
            ] {
                series.send(rec, &times, rows)?;
            }
            ch.trail.send(rec)?;
            if let Some((label_times, labels)) = ch.labels.take() {
                let n = labels.len();
                let columns = Points3D::update_fields()
                    .with_labels(labels)
                    .columns(std::iter::repeat_n(1, n))?;
                send_in_time_order(rec, format!("{}/label", ch.pose_path), label_times, columns)?;
            }
        }
        for series in [&mut self.distance, &mut self.latency, &mut self.dropped]
            .into_iter()
            .flatten()
        {
            series.send(rec, &times, rows)?;
        }
        for (i, buf) in self.movers.iter_mut().enumerate() {
            if rows > 0 {
                let columns = Transform3D::update_fields()
                    .with_many_translation(buf.drain(..))
                    .columns_of_unit_batches()?;
                send_in_time_order(rec, layout.mover(i), times.clone(), columns)?;
            }
        }
        if let Some(ch) = self.payload.as_mut() {
            ch.trail.send(rec)?;
            if let Some(cable) = ch.cable.as_mut() {
                cable.send(rec, &times, rows)?;
            }
            if rows > 0 {
                let columns = Transform3D::update_fields()
                    .with_many_translation(ch.translations.drain(..))
                    .columns_of_unit_batches()?;
                send_in_time_order(
                    rec,
                    format!("{}/payload", layout::WORLD),
                    times.clone(),
                    columns,
                )?;
            }
            if let Some((label_times, labels)) = ch.labels.take() {
                let n = labels.len();
                let columns = Boxes3D::update_fields()
                    .with_labels(labels)
                    .columns(std::iter::repeat_n(1, n))?;
                send_in_time_order(
                    rec,
                    format!("{}/payload/shape", layout::WORLD),
                    label_times,
                    columns,
                )?;
            }
        }
        Ok(())
    }
}

/// The payload's cables, one name per plotted series: `cable` for a load on one cable, the
/// members' names for a team's; `None` without a cable.
fn cable_names(scene: &SceneRecord) -> Option<Vec<String>> {
    scene.cable_length_m?;
    if scene.team_members.is_empty() {
        return Some(vec!["cable".to_owned()]);
    }
    Some(
        scene
            .team_members
            .iter()
            .map(|&m| {
                scene
                    .uavs
                    .get(m)
                    .map_or_else(|| format!("#{m}"), |u| u.name.clone())
            })
            .collect(),
    )
}
