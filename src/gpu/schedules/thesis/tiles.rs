//! Splitting a frame into tiles whose per-pixel stacks fit the device.

use super::walk::{thesis_walk, ThesisKernel};
use crate::constants::WORKGROUP_WIDTH;
use crate::gpu::layout::{Binding, Precision, PIXEL_BYTES};
use crate::gpu::schedule::tiles::{self, TileNeeds};
use crate::gpu::schedule::FramePlan;
use crate::vk::DeviceInfo;
use crate::Result;

/// Deepest tree the thesis schedule records: it launches `3 * 2^(d+1) - 2` kernels per
/// tile, so depth 12 already means 24 574 launches.
pub const MAX_THESIS_DEPTH: u32 = 12;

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

/// Bytes of the lists of live workgroups (glsl/thesis/live_groups.glsl) at `depth`: per
/// pixel of the tile, rounded up (two words per workgroup of the tile for each of the 2
/// `depth` lists), and for the whole tile (three words per node of the full tree, and a
/// workgroup's worth for the rounding of a tile that is not whole workgroups).
pub fn live_group_bytes(depth: u32) -> (u64, u64) {
    let (depth, group) = (u64::from(depth), u64::from(WORKGROUP_WIDTH));
    let nodes = (1u64 << (depth + 1)) - 1;
    let per_group = 4 * 2 * 2 * depth;
    (per_group.div_ceil(group), 4 * 3 * nodes + per_group)
}

/// The largest tiles whose stacks fit `maxStorageBufferRange` (and a texel view, where the
/// kernels read them as texels: `texel_reads`), the workgroup-count limit, and `budget`
/// bytes for all the per-tile buffers together (by default half the largest device-local
/// heap), with the lists of live workgroups where the walk keeps them (`live_groups`).
pub fn plan_tiles(
    device: &DeviceInfo,
    pixels: u64,
    depth: u32,
    precision: Precision,
    budget: Option<u64>,
    texel_reads: bool,
    live_groups: bool,
) -> Result<FramePlan> {
    let mut per_pixel = bytes_per_pixel(depth, precision).to_vec();
    let mut fixed = Vec::new();
    // A tree of depth 0 is its root, which is on no list.
    if live_groups && depth > 0 {
        let (each, whole) = live_group_bytes(depth);
        per_pixel.push((Binding::LiveGroups, each));
        fixed.push((Binding::LiveGroups, whole));
    }
    let what = format!("stacks (depth {depth})");
    let needs = TileNeeds {
        what: &what,
        per_pixel: &per_pixel,
        fixed: &fixed,
        most_pixels: u64::MAX,
        texel_reads,
    };
    let tiling = tiles::plan_tiles(device, pixels, budget, needs)?;
    let per_tile = launches_per_tile(depth);
    debug_assert_eq!(per_tile, thesis_walk(depth).len() as u64);
    Ok(FramePlan {
        launches: tiling.tiles * per_tile,
        queue_rays_per_pixel: 0,
        tile_pixels: tiling.tile_pixels,
        tiles: tiling.tiles,
        buffers: tiling.buffers,
    })
}

/// Kernel launches of one tile's walk at `depth`: `3 * 2^(d+1) - 2` (two per node of the
/// full tree, two per inner node, plus `prim_rays` and `final_color`).
pub fn launches_per_tile(depth: u32) -> u64 {
    ThesisKernel::ALL
        .iter()
        .map(|&k| super::walk::launches_per_tile(k, depth))
        .fold(0, u64::saturating_add)
}
