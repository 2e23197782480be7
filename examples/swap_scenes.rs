//! Example: writes the swap benchmark's scenes (issue 33 item 4): `n` UAVs on a circle, each
//! flying a transit to its antipode, no payload, in an obstacle-free world. The scene and why
//! each key has its value: `examples/common/swap_scene.rs`.
//!
//! ```text
//! cargo run --release --example swap_scenes -- 4            # scenarios/swap-4.toml
//! cargo run --release --example swap_scenes -- 6 /tmp/s.toml
//! ```

#[path = "common/swap_scene.rs"]
mod swap_scene;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().unwrap_or_else(|| "4".into()).parse()?;
    anyhow::ensure!((2..=16).contains(&n), "n must be 2 to 16, got {n}");
    let out = args
        .next()
        .unwrap_or_else(|| format!("{}/scenarios/swap-{n}.toml", env!("CARGO_MANIFEST_DIR")));
    let text = swap_scene::scene(n);
    // The scene must be one the simulator accepts.
    skyrelay::scenario::from_toml_str(&text, &format!("swap-{n}"))?;
    std::fs::write(&out, text)?;
    println!("wrote {out}");
    Ok(())
}
