//! What a scenario says about one UAV's radio link, apart from the radio ([`super::link`]) so
//! that the mission's setup, which holds the profiles, does not depend on the radio itself.

/// The radio characteristics of one UAV's link (both directions, and its estimator's).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinkProfile {
    /// One-way latency [s].
    pub latency_s: f64,
    /// Half-width of the uniform jitter added to the latency [s].
    pub jitter_s: f64,
    /// Probability that a message is lost, in `[0, 1]`.
    pub loss: f64,
    /// Intervals `[start_s, end_s)` during which nothing sent on this link arrives.
    pub outages_s: Vec<(f64, f64)>,
}
