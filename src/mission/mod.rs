//! The relay mission's logic.
//! OWNER: mission helper.
