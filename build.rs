//! Build script. The GLSL compute kernels under `glsl/` and their compilation to SPIR-V
//! with shaderc arrive with the Vulkan backend; until then the crate has no generated code,
//! and the script only tells cargo that nothing but itself can change its (empty) output.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
}
