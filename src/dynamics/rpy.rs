//! Kinematic and inertial matrices of the RPY model: `R_b`, `Q`, `Q̇`, `M`, `C`.
//! OWNER: flight helper.
