//! The scenario schema (TOML) and its validation.
//! OWNER: trajectory/scenario helper.
