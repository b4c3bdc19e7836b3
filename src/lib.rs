//! paprsek: a Whitted ray tracer whose ground truth is an f64 CPU reference.
//!
//! The data takes one road: a scene file is parsed into a [`Scene`], a renderer turns the
//! scene and a [`RenderSettings`] into an [`Image`], and the image is written out. Every
//! renderer answers the one [`Renderer`] interface (the CPU reference
//! [`trace::CpuReference`], the GPU's [`gpu::GpuRenderer`]), so each can be held against
//! the CPU reference.

pub mod accuracy;
pub mod bench;
pub mod bvh;
pub mod compare;
pub mod constants;
pub mod deadline;
pub mod diagnostic;
pub mod error;
pub mod fnv;
pub mod gpu;
pub mod image;
pub mod profile;
pub mod regress;
pub mod render;
pub mod scene;
pub mod trace;
pub mod view;
pub mod vk;

pub use crate::error::{Error, Memory, Result, TimeLimit};
pub use crate::image::Image;
pub use crate::render::{Rendered, Renderer};
pub use crate::scene::{RenderSettings, Scene};
