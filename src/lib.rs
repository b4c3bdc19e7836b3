//! paprsek: a Whitted ray tracer whose ground truth is an f64 CPU reference.
//!
//! The data takes one road: a scene file is parsed into a [`Scene`], a renderer turns the
//! scene and a [`RenderSettings`] into an [`Image`], and the image is written out. Every
//! renderer takes the same `Scene` and gives the same `Image`, so each can be held against
//! the CPU reference in [`trace`].

pub mod bench;
pub mod compare;
pub mod error;
pub mod gpu;
pub mod image;
pub mod profile;
pub mod scene;
pub mod trace;
pub mod vk;

pub use crate::error::{Error, Result};
pub use crate::image::Image;
pub use crate::scene::{RenderSettings, Scene};
