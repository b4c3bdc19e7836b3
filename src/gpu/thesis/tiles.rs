//! Splitting a frame into tiles whose per-pixel stacks fit the device.

use super::walk::{thesis_walk, ThesisKernel};
use crate::gpu::layout::{Binding, Precision, PIXEL_BYTES};
use crate::gpu::schedule::{
    default_tile_budget, no_tile_fits, tile_pixels, FramePlan, PlannedBuffer,
};
use crate::vk::DeviceInfo;
use crate::Result;

/// Deepest tree the thesis schedule records: it launches `3 * 2^(d+1) - 2` kernels per
/// tile, so depth 12 already means 24 574 launches.
pub const MAX_THESIS_DEPTH: u32 = 12;

/// Pixels handled by one invocation group; tiles are multiples of it.
const GROUP: u64 = 64;

/// Bytes of the hit stack, colour stack and tile frame buffer for one pixel at `depth`,
/// with the kernels computing in `precision`.
pub fn bytes_per_pixel(depth: u32, precision: Precision) -> [(Binding, u64); 3] {
    let depth = u64::from(depth);
    [
        (Binding::HitStack, (depth + 1) * precision.node_bytes()),
        (
            Binding::ColorStack,
            (2 * depth + 1) * precision.color_bytes(),
        ),
        (Binding::FrameBuffer, PIXEL_BYTES),
    ]
}

/// The largest tiles whose stacks fit `maxStorageBufferRange`, the workgroup-count limit,
/// and `budget` bytes for all three per-tile buffers together (by default half the
/// largest device-local heap).
pub fn plan_tiles(
    device: &DeviceInfo,
    pixels: u64,
    depth: u32,
    precision: Precision,
    budget: Option<u64>,
) -> Result<FramePlan> {
    let per_pixel = bytes_per_pixel(depth, precision);
    let all: u64 = per_pixel.iter().map(|(_, b)| b).sum();
    let range = u64::from(device.max_storage_buffer_range);
    let budget = budget.unwrap_or_else(|| default_tile_budget(device));
    let limit = per_pixel
        .iter()
        .map(|(_, b)| range / b)
        .chain([
            budget / all,
            u64::from(device.max_workgroup_count_x) * GROUP,
        ])
        .min()
        .unwrap_or(0);
    let tile_pixels = tile_pixels(pixels, limit, GROUP);
    if tile_pixels == 0 {
        return Err(no_tile_fits(
            device,
            &format!("stacks (depth {depth})"),
            &per_pixel,
            GROUP,
            budget,
        ));
    }
    let tiles = pixels.div_ceil(tile_pixels);
    let per_tile = launches_per_tile(depth);
    debug_assert_eq!(per_tile, thesis_walk(depth).len() as u64);
    Ok(FramePlan {
        tile_pixels,
        tiles,
        buffers: per_pixel
            .iter()
            .map(|&(binding, bytes)| PlannedBuffer {
                binding,
                bytes: tile_pixels * bytes,
            })
            .collect(),
        launches: tiles * per_tile,
        queue_rays_per_pixel: 0,
    })
}

/// Kernel launches of one tile's walk at `depth`: `3 * 2^(d+1) - 2` (two per node of the
/// full tree, two per inner node, plus `prim_rays` and `final_color`).
pub fn launches_per_tile(depth: u32) -> u64 {
    ThesisKernel::ALL
        .iter()
        .map(|&k| super::walk::launches_per_tile(k, depth))
        .sum()
}
