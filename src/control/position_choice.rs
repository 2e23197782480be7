//! The choice among the position loops: the report's PD, the linear MPC or a user's own, as
//! one value the controller holds (apart from `position.rs`, which defines the seam that `mpc`
//! implements, so that the two do not import each other).

use glam::DVec3;

use super::mpc::MpcPosition;
use super::position::{
    CustomPosition, PdPosition, PositionFigures, PositionKind, PositionLoop, PreviewRequest,
    ReferencePreview, UserPosition,
};
use super::solve_timing::SolveClock;
use crate::dynamics::QuadState;

/// One of the position loops, chosen by configuration (or a user's own).
// One per UAV, stepped at the control rate: kept inline rather than boxed.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum PositionController {
    /// The report's PD.
    Pd(PdPosition),
    /// The linear MPC.
    Mpc(MpcPosition),
    /// A user's own (built in code, not by a scenario file).
    Custom(CustomPosition),
}

impl PositionController {
    /// A user's own position loop.
    pub fn custom(position: impl UserPosition + 'static) -> Self {
        Self::Custom(CustomPosition(Box::new(position)))
    }

    /// Which built-in loop this is (`None`: a user's own).
    pub fn kind(&self) -> Option<PositionKind> {
        match self {
            Self::Pd(_) => Some(PositionKind::Pd),
            Self::Mpc(_) => Some(PositionKind::Mpc),
            Self::Custom(_) => None,
        }
    }

    fn inner(&self) -> &dyn PositionLoop {
        match self {
            Self::Pd(p) => p,
            Self::Mpc(p) => p,
            Self::Custom(p) => p.0.as_ref(),
        }
    }

    fn inner_mut(&mut self) -> &mut dyn PositionLoop {
        match self {
            Self::Pd(p) => p,
            Self::Mpc(p) => p,
            Self::Custom(p) => p.0.as_mut(),
        }
    }
}

impl PositionLoop for PositionController {
    fn preview_request(&self) -> PreviewRequest {
        self.inner().preview_request()
    }
    fn acceleration(
        &mut self,
        preview: &ReferencePreview,
        state: &QuadState,
        mass_kg: f64,
        dt_s: f64,
    ) -> DVec3 {
        // The PD directly: the hot path of every default run.
        match self {
            Self::Pd(p) => p.acceleration(preview, state, mass_kg, dt_s),
            other => other
                .inner_mut()
                .acceleration(preview, state, mass_kg, dt_s),
        }
    }
    fn reset(&mut self, state: &QuadState) {
        self.inner_mut().reset(state);
    }
    fn set_disturbance_force(&mut self, force_ned: DVec3) {
        self.inner_mut().set_disturbance_force(force_ned);
    }
    fn figures(&self) -> PositionFigures {
        self.inner().figures()
    }
    fn set_solve_clock(&mut self, clock: Option<SolveClock>) {
        self.inner_mut().set_solve_clock(clock);
    }
    fn solve_times_us(&self) -> &[f32] {
        self.inner().solve_times_us()
    }
}
