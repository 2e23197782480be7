//! A payload's cable in the recording (`payload.attach = "cable"`): the cable as a line from
//! its holder to the load at every frame, and its tension and swing angle as plots (only while
//! a UAV holds the load on it); a team's cables, one line and one series each, while the team
//! is hooked. `layout.rs` has the paths.

use rerun::{Color, LineStrips3D, RecordingStream, TimeColumn};

use super::buffers::{Series, TimedRows, send_in_time_order};
use super::display::enu;
use super::error::RecorderError;
use super::layout::Layout;
use super::records::PayloadSample;
use super::style::uav_color;

/// A taut cable: dark, solid.
fn taut_color() -> Color {
    Color::from_rgb(60, 60, 60)
}

/// A slack one: light and thin.
fn slack_color() -> Color {
    Color::from_rgb(170, 170, 170)
}

/// The cable's buffers, from one flush to the next.
#[derive(Debug)]
pub(super) struct CableChannels {
    path: String,
    /// One strip per cable per frame (holder → load, ENU [m]) and whether it was taut; a
    /// frame without a hooked load draws a point at the load, so the last cable does not
    /// linger.
    line: TimedRows<Vec<([[f32; 3]; 2], bool)>>,
    /// Tension per cable [N], only at frames where the load hangs on all of them.
    tension: Series,
    /// Swing angle from the vertical per cable [deg], at the same frames.
    swing: Series,
    /// How many cables (1, or a team's members).
    cables: usize,
    /// A team's load error [m] and flown mass [kg], at frames where it is hooked.
    team: Option<(Series, Series)>,
}

impl CableChannels {
    /// Empty buffers for the cables `names` (`["cable"]`, or a team's members in seat order);
    /// sends the plots' styles.
    pub(super) fn new(
        rec: &RecordingStream,
        layout: &Layout,
        names: Vec<String>,
    ) -> Result<Self, RecorderError> {
        let n = names.len();
        let tension = Series::sparse(layout.cable_plot("tension"), n);
        let swing = Series::sparse(layout.cable_plot("swing"), n);
        if n == 1 {
            tension.style(rec, &["cable tension [N]".into()], &[taut_color()], &[1.5])?;
            swing.style(
                rec,
                &["swing angle [deg]".into()],
                &[Color::from_rgb(240, 150, 30)],
                &[1.5],
            )?;
        } else {
            // A team: each member's cable in its UAV's colour (seat i is the team's i-th).
            let colors: Vec<Color> = (0..n).map(uav_color).collect();
            let widths = vec![1.5; n];
            let label = |what: &str| -> Vec<String> {
                names.iter().map(|m| format!("{m} {what}")).collect()
            };
            tension.style(rec, &label("tension [N]"), &colors, &widths)?;
            swing.style(rec, &label("swing angle [deg]"), &colors, &widths)?;
        }
        let team = if n > 1 {
            let error = Series::sparse(layout.team_plot("load_error"), 1);
            error.style(
                rec,
                &["load from its path [m]".into()],
                &[taut_color()],
                &[1.5],
            )?;
            let mass = Series::sparse(layout.team_plot("load_mass"), 1);
            mass.style(
                rec,
                &["load mass flown [kg]".into()],
                &[Color::from_rgb(240, 150, 30)],
                &[1.5],
            )?;
            Some((error, mass))
        } else {
            None
        };
        Ok(Self {
            path: layout.payload_cable(),
            line: TimedRows::default(),
            tension,
            swing,
            cables: n,
            team,
        })
    }

    /// The frame at `(step, time_s)` with the payload as `payload` shows it.
    pub(super) fn push(&mut self, step: u64, time_s: f64, payload: &PayloadSample) {
        let load = enu(payload.position_ned);
        let cables = &payload.cables;
        if cables.len() == self.cables {
            let strips = cables
                .iter()
                .map(|c| ([enu(c.holder_ned), load], c.taut))
                .collect();
            self.line.push(step, time_s, strips);
            let tensions: Vec<f64> = cables.iter().map(|c| c.tension_n).collect();
            self.tension.push_at(step, time_s, &tensions);
            let swings: Vec<f64> = cables
                .iter()
                .map(|c| c.swing_deg(payload.position_ned))
                .collect();
            self.swing.push_at(step, time_s, &swings);
        } else {
            self.line.push(step, time_s, vec![([load, load], false)]);
        }
        if let (Some((error, mass)), Some(t)) = (self.team.as_mut(), payload.team) {
            error.push_at(step, time_s, &[t.load_error_m]);
            mass.push_at(step, time_s, &[t.flown_load_kg]);
        }
    }

    /// Sends what was buffered (`times`, `rows`: the frames' shared columns, which the sparse
    /// plots, on their own times, do not use).
    pub(super) fn send(
        &mut self,
        rec: &RecordingStream,
        times: &[TimeColumn; 2],
        rows: usize,
    ) -> Result<(), RecorderError> {
        if let Some((times, rows)) = self.line.take() {
            let lengths: Vec<usize> = rows.iter().map(Vec::len).collect();
            let all = rows.iter().flatten();
            let colors = all
                .clone()
                .map(|&(_, taut)| if taut { taut_color() } else { slack_color() });
            let radii = all
                .clone()
                .map(|&(_, taut)| rerun::Radius::new_ui_points(if taut { 2.0 } else { 1.0 }));
            let columns = LineStrips3D::new(all.map(|(strip, _)| *strip))
                .with_colors(colors)
                .with_radii(radii)
                .columns(lengths)?;
            send_in_time_order(rec, self.path.as_str(), times, columns)?;
        }
        self.tension.send(rec, times, rows)?;
        self.swing.send(rec, times, rows)?;
        if let Some((error, mass)) = self.team.as_mut() {
            error.send(rec, times, rows)?;
            mass.send(rec, times, rows)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use skyrelay::DVec3;

    use crate::recorder::records::CableSample;

    #[test]
    fn the_swing_angle_is_the_chord_from_the_vertical() {
        let cable = CableSample {
            holder_ned: DVec3::new(1.0, 2.0, -10.0),
            tension_n: 0.98,
            taut: true,
        };
        // Straight below (NED: +z is down): 0°.
        assert!(cable.swing_deg(DVec3::new(1.0, 2.0, -9.0)).abs() < 1e-12);
        // 1 m out level for 1 m down: 45°.
        let d = cable.swing_deg(DVec3::new(2.0, 2.0, -9.0));
        assert!((d - 45.0).abs() < 1e-12, "{d}");
        // Level: 90°; at the holder: 0.
        assert!((cable.swing_deg(DVec3::new(1.0, 3.0, -10.0)) - 90.0).abs() < 1e-12);
        assert_eq!(cable.swing_deg(cable.holder_ned), 0.0);
    }
}
