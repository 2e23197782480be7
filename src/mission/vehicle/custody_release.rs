//! How a holder's letting go ends (custody, `custody.rs`): the last holder puts the payload
//! down at a put point within `attach_radius_m`, else drops it; a hook opening after the
//! lift-off puts a resting load down the same way, or drops a hanging one.

use glam::DVec3;

use super::{CustodyEvent, GripperAt, LoadBody};

impl LoadBody {
    /// A hook opened after the lift-off: a load resting within `attach_radius_m` (level) of a
    /// put point is put down there; one resting elsewhere, or hanging (it falls), is dropped.
    pub(super) fn unhook(&mut self, uav: usize, t_s: f64) {
        let p = self.payload.position_ned;
        match self.put_point_level_with(p) {
            Some(q) if self.sling_resting => self.put_down_at(uav, t_s, q, p),
            _ => {
                self.events.push(CustodyEvent::Dropped {
                    uav,
                    time_s: t_s,
                    from_ned: p,
                });
                if self.sling_resting {
                    self.payload.put_down(p);
                    self.events.push(CustodyEvent::Landed {
                        time_s: t_s,
                        position_ned: p,
                    });
                } else {
                    self.payload.drop_here();
                }
            }
        }
    }

    /// Nobody holds the payload any more: put down at a put point near, or dropped.
    pub(super) fn let_go(&mut self, uav: usize, t_s: f64, g: &GripperAt) {
        self.payload.position_ned = g.position_ned;
        self.payload.velocity_ned = g.velocity_ned;
        let near = self
            .put_points_ned
            .iter()
            .chain(std::iter::once(&self.drop_ned))
            .copied()
            .find(|q| q.distance(g.position_ned) <= self.attach_radius_m);
        match near {
            Some(q) => self.put_down_at(uav, t_s, q, g.position_ned),
            None => {
                self.payload.drop_here();
                self.events.push(CustodyEvent::Dropped {
                    uav,
                    time_s: t_s,
                    from_ned: g.position_ned,
                });
            }
        }
    }

    /// The put point (a handover point or the drop) within `attach_radius_m` of `p`, level:
    /// where a load resting at `p` is put down when its hook opens.
    pub(in crate::mission::vehicle) fn put_point_level_with(&self, p: DVec3) -> Option<DVec3> {
        let level = |q: &DVec3| (*q - p).truncate().length() <= self.attach_radius_m;
        let mut points = self.put_points_ned.iter().chain([&self.drop_ned]);
        points.find(|q| level(q)).copied()
    }

    /// `uav` puts the payload down at `p` at `t_s`, at put point `q` (delivered, if that is the
    /// drop and `uav` the final carrier).
    fn put_down_at(&mut self, uav: usize, t_s: f64, q: DVec3, p: DVec3) {
        self.payload.put_down(p);
        if q == self.drop_ned && Some(uav) == self.final_carrier {
            self.delivered = true;
        }
        self.events.push(CustodyEvent::PutDown {
            uav,
            time_s: t_s,
            point_ned: q,
            position_ned: p,
        });
    }
}
