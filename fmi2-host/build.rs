//! Compiles the C logger callback (C variadics cannot be defined in stable Rust).
fn main() {
    println!("cargo:rerun-if-changed=src/logger.c");
    cc::Build::new()
        .file("src/logger.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("fmi2_host_logger");
}
