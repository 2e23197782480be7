//! # skyrelay: the pure core
//!
//! Everything a cooperative multi-UAV payload-transport simulation needs, as plain,
//! synchronous, deterministic library code: the same inputs give bit-identical outputs.
//! The actor runtime (`skyrelay-actors`) wraps these types in kameo actors; nothing here
//! knows about tokio, kameo or Rerun, and nothing here reads a clock.
//!
//! Frames and units (see [`frames`]): every position, velocity and force inside the core is
//! in the world **NED** frame (x north, y east, z down) in SI units. Scenario files use
//! **ENU** (x east, y north, z up, as the course report's mission points); the conversion
//! happens once, in [`scenario`].
//!
//! Module map, in the order a newcomer would read it:
//! - [`frames`]: NED/ENU conversions.
//! - [`dynamics`]: the RPY quadrotor rigid-body model (RK4) and the payload.
//! - [`physics`]: a body set of vehicles and point loads on unilateral cables, integrated
//!   together (not wired into the mission yet).
//! - [`team`]: several UAVs carrying one load on cables: the load force split among the team
//!   (not wired into the mission yet).
//! - [`control`]: the hierarchical controller (position PD, thrust/attitude, attitude PD
//!   with feedback linearization).
//! - [`estimate`]: online payload-mass estimators (momentum observer, EKF, none).
//! - [`world`]: bounds and obstacles, collision queries (parry3d).
//! - [`plan`]: RRT, RRT-Connect, RRT*, shortcutting.
//! - [`spacetime`]: is a point, a timed segment or a trajectory free of the movers and of
//!   other UAVs' committed motions at the times it is flown (planning in time).
//! - [`trajectory`]: time laws (seventh-order rest-to-rest, minimum snap) and sampling.
//! - [`scenario`]: the TOML scenario schema and its validation.
//! - [`fault`]: faults a scenario injects (radio, wind, thrust, sensors, gripper, silence).
//! - [`mission`]: the relay mission's logic (UAV unit, coordinator, radio link, outcome),
//!   stepped by a plain loop here and by actors in `skyrelay-actors`.

pub mod control;
pub mod dynamics;
pub mod estimate;
pub mod fault;
pub mod frames;
#[cfg(test)]
mod golden;
pub mod mission;
pub mod physics;
pub mod plan;
pub mod scenario;
pub mod spacetime;
mod sparse;
pub mod team;
pub mod trajectory;
pub mod world;

pub use glam::DVec3;
