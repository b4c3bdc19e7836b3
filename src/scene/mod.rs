//! The scene: its model, the thesis text format (parse and write), what effects it calls
//! for, and a generator of scenes for the thesis's measurement series.

pub mod builtin;
mod features;
pub mod generate;
mod mesh;
mod model;
mod numerics;
mod parse;
mod pov;
pub mod procedural;
pub mod robustness;
pub mod samples;
mod settings;
mod write;

pub use crate::diagnostic::{Diagnostic, SceneError};
pub use features::{
    check_cutoff, thesis_stack_bytes, traced_weight, Features, SceneEffects, DEFAULT_CUTOFF,
};
pub use mesh::{
    resolve_meshes, resolve_meshes_with, GroupLook, Mesh, MeshSite, Normals, DEFAULT_CREASE_DEGREES,
};
pub use model::{Camera, Light, Material, Scene, Screen, Sphere, Triangle, AMBIENT, BACKGROUND};
pub use numerics::{IntersectMethod, Numerics, OffsetMethod};
pub use parse::{
    parse_bytes, parse_file, parse_file_bytes, parse_file_shaded, parse_str, Parsed,
    CAMERA_COSINE_TOLERANCE,
};
pub use pov::{differs_at_total_reflection, write_pov};
pub use samples::{check_samples, pixel_sample, PixelSample, MAX_SAMPLES};
pub use settings::{Overrides, RenderSettings, View, MAX_DEPTH, MAX_PIXELS, MAX_SIDE};
pub use write::{replace_camera, write_scene};
