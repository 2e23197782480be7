//! Conversion from the simulator's own types (core `skyrelay::mission`, `skyrelay::world`) to
//! the plain input records of the Rerun writer ([`records`](super::records)), by when they
//! arise: [`setup`] before the first tick (scene, plans, start events), [`tick`] every tick
//! (frames, events), [`end`] at the end (contacts, the summary table).

mod end;
mod setup;
mod tick;

pub use end::{contact_event_record, contact_records, summary_event_record};
pub use setup::{
    PAYLOAD_DRAW_HALF_EXTENT_M, input_fingerprint, link_name, plan_records, scene_record,
    start_event_records,
};
pub use tick::{
    FrameContext, coordinator_event_record, event_record, fault_event_record, frame_record,
    link_event_record, outcome_record,
};
