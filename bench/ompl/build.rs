//! Compiles the C++ bridge against Debian's OMPL 1.5 (`apt-get install libompl-dev`).
fn main() {
    println!("cargo:rerun-if-changed=ompl_bridge.cpp");
    cc::Build::new()
        .cpp(true)
        .file("ompl_bridge.cpp")
        .include("/usr/include/ompl-1.5")
        .include("/usr/include/eigen3")
        .flag("-std=c++17")
        .opt_level(2)
        .warnings(false)
        .compile("ompl_bridge");
    println!("cargo:rustc-link-lib=ompl");
}
