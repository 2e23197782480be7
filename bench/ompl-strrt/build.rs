//! Compiles the C++ bridge against OMPL 2.0.1: `OMPL2_INCLUDE` names the folder holding
//! `ompl/` (the 2.0.1 tag's `src/`, with an `ompl/config.h`), `OMPL2_LIB` the folder holding the
//! wheel's `libompl.so` (README.md here says how to get both).
fn main() {
    println!("cargo:rerun-if-changed=strrt_bridge.cpp");
    println!("cargo:rerun-if-env-changed=OMPL2_INCLUDE");
    println!("cargo:rerun-if-env-changed=OMPL2_LIB");
    let include = std::env::var("OMPL2_INCLUDE")
        .expect("set OMPL2_INCLUDE to the folder that holds ompl/ (README.md)");
    let lib = std::env::var("OMPL2_LIB")
        .expect("set OMPL2_LIB to the folder that holds libompl.so (README.md)");
    cc::Build::new()
        .cpp(true)
        .file("strrt_bridge.cpp")
        .include(&include)
        .include("/usr/include/eigen3")
        .flag("-std=c++17")
        // The wheel (manylinux2014) is built with the old std::string ABI.
        .define("_GLIBCXX_USE_CXX11_ABI", "0")
        .opt_level(2)
        .warnings(false)
        .compile("strrt_bridge");
    println!("cargo:rustc-link-search=native={lib}");
    println!("cargo:rustc-link-lib=ompl");
    println!("cargo:rustc-link-arg=-Wl,-rpath,{lib}");
}
