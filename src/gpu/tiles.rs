//! Splitting a frame into tiles whose per-pixel stacks fit the device.

use super::layout::{COLOR_BYTES, NODE_BYTES, PIXEL_BYTES};
use crate::vk::DeviceInfo;
use crate::{Error, Result};

/// Deepest tree the thesis schedule records: it launches `2^(d+2)` kernels per tile, so
/// depth 12 already means about 16 000 launches.
pub const MAX_THESIS_DEPTH: u32 = 12;

/// Pixels handled by one invocation group; tiles are multiples of it.
const GROUP: u64 = 64;

/// How a frame is cut into tiles of consecutive pixels (row-major).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TilePlan {
    /// Pixels per tile (the last tile may have fewer).
    pub tile_pixels: u64,
    pub tiles: u64,
    /// Bytes of the hit stack, colour stack and tile frame buffer for one tile.
    pub hit_stack_bytes: u64,
    pub color_stack_bytes: u64,
    pub frame_buffer_bytes: u64,
}

impl TilePlan {
    pub fn stack_bytes(&self) -> u64 {
        self.hit_stack_bytes + self.color_stack_bytes
    }
}

/// The largest tiles whose stacks fit `maxStorageBufferRange`, the workgroup-count limit,
/// and `budget` bytes for all three per-tile buffers together (by default half the
/// largest device-local heap).
pub fn plan_tiles(
    device: &DeviceInfo,
    pixels: u64,
    depth: u32,
    budget: Option<u64>,
) -> Result<TilePlan> {
    let depth = u64::from(depth);
    let hit = (depth + 1) * NODE_BYTES;
    let color = (2 * depth + 1) * COLOR_BYTES;
    let range = u64::from(device.max_storage_buffer_range);
    let budget = budget.unwrap_or(device.device_local_bytes() / 2);
    let limit = [
        range / hit,
        range / color,
        range / PIXEL_BYTES,
        budget / (hit + color + PIXEL_BYTES),
        u64::from(device.max_workgroup_count_x) * GROUP,
    ]
    .into_iter()
    .min()
    .unwrap_or(0);
    let tile_pixels = if pixels <= limit {
        pixels
    } else {
        limit / GROUP * GROUP
    };
    if tile_pixels == 0 {
        return Err(Error::Gpu(format!(
            "the stacks of even {GROUP} pixels ({} bytes) exceed this device's limits or the \
             memory budget of {budget} bytes",
            GROUP * (hit + color + PIXEL_BYTES)
        )));
    }
    Ok(TilePlan {
        tile_pixels,
        tiles: pixels.div_ceil(tile_pixels),
        hit_stack_bytes: tile_pixels * hit,
        color_stack_bytes: tile_pixels * color,
        frame_buffer_bytes: tile_pixels * PIXEL_BYTES,
    })
}
