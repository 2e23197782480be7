//! Benchmark of one physics + control + estimator step. OWNER: flight helper.
fn main() {}
