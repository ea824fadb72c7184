//! Build script: compiles, validates and reflects the shaders (see `build/mod.rs`).

#[path = "build/mod.rs"]
mod shader_build;
#[allow(dead_code)]
#[path = "src/shader_constants.rs"]
mod shader_constants;

fn main() {
    if let Err(message) = shader_build::run() {
        eprintln!("{message}");
        std::process::exit(1);
    }
}
