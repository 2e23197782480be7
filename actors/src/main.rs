//! The `skyrelay` command line. OWNER: mission helper.
fn main() {}
