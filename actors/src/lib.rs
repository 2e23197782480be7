//! # skyrelay-actors
//!
//! The actor runtime (kameo on tokio) around the pure `skyrelay` core, the Rerun recorder,
//! and the `skyrelay` command line. OWNER: mission helper.

pub mod logging;
pub mod recorder;
