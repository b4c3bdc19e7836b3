//! The one tile planner: every schedule cuts its frames into tiles whose buffers fit the
//! device, by the bytes each pixel of a tile needs in each buffer.

use crate::constants::WORKGROUP_WIDTH;
use crate::gpu::layout::Binding;
use crate::vk::{DeviceInfo, TEXEL_BUFFER_BYTES};
use crate::{Error, Result};

use super::PlannedBuffer;

/// What a schedule's tiles need: bytes per pixel of the tile in each of its buffers,
/// bytes that do not grow with the tile (in a buffer of their own or added to a per-pixel
/// one of the same binding), and a limit of its own on a tile's pixels.
#[derive(Debug, Clone, Copy)]
pub struct TileNeeds<'a> {
    /// What the per-pixel buffers hold, for the refusal of a frame no tile fits.
    pub what: &'a str,
    pub per_pixel: &'a [(Binding, u64)],
    pub fixed: &'a [(Binding, u64)],
    /// The most pixels a tile may have for reasons of the schedule's own.
    pub most_pixels: u64,
    /// Whether the frame's kernels read the buffers that have texel views
    /// (`Binding::read_as_texels`) through them too (the `uniform` variant): such a buffer
    /// must also fit a view, `maxTexelBufferElements` texels.
    pub texel_reads: bool,
}

/// A frame cut into tiles.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Tiling {
    /// Pixels per tile (the last tile may have fewer), in row-major order.
    pub tile_pixels: u64,
    pub tiles: u64,
    /// The per-tile buffers, sized for a whole tile.
    pub buffers: Vec<PlannedBuffer>,
}

/// The largest tiles of a frame of `pixels` whose buffers each fit the device's largest
/// storage buffer, whose workgroups fit its workgroup count, and whose buffers together
/// fit `budget` bytes (by default [`default_tile_budget`]); tiles are multiples of the
/// kernels' workgroup width. An error, with the numbers, when not even one workgroup's
/// pixels fit.
pub fn plan_tiles(
    device: &DeviceInfo,
    pixels: u64,
    budget: Option<u64>,
    needs: TileNeeds<'_>,
) -> Result<Tiling> {
    let group = u64::from(WORKGROUP_WIDTH);
    let all: u64 = needs.per_pixel.iter().map(|(_, b)| b).sum();
    let fixed: u64 = needs.fixed.iter().map(|(_, b)| b).sum();
    let range = u64::from(device.max_storage_buffer_range);
    let texels = u64::from(device.max_texel_buffer_elements) * TEXEL_BUFFER_BYTES;
    let range_of = |binding: Binding| {
        if needs.texel_reads && binding.read_as_texels() {
            range.min(texels)
        } else {
            range
        }
    };
    let budget = budget.unwrap_or_else(|| default_tile_budget(device));
    let limit = needs
        .per_pixel
        .iter()
        .filter(|&&(_, b)| b > 0)
        .map(|&(binding, b)| {
            let fixed_here: u64 = needs
                .fixed
                .iter()
                .filter(|(f, _)| *f == binding)
                .map(|(_, bytes)| bytes)
                .sum();
            range_of(binding).saturating_sub(fixed_here) / b
        })
        .chain([
            budget.saturating_sub(fixed) / all.max(1),
            u64::from(device.max_workgroup_count_x) * group,
            needs.most_pixels,
        ])
        .min()
        .unwrap_or(0);
    let tile_pixels = tile_pixels(pixels, limit, group);
    if tile_pixels == 0 {
        return Err(no_tile_fits(
            device,
            needs.what,
            needs.per_pixel,
            group,
            budget,
        ));
    }
    // A binding may need bytes per pixel and bytes per tile both: one buffer holds them.
    let mut buffers: Vec<PlannedBuffer> = Vec::new();
    let sized = needs
        .per_pixel
        .iter()
        .map(|&(binding, bytes)| (binding, tile_pixels * bytes))
        .chain(needs.fixed.iter().copied());
    for (binding, bytes) in sized {
        match buffers.iter_mut().find(|b| b.binding == binding) {
            Some(b) => b.bytes += bytes,
            None => buffers.push(PlannedBuffer { binding, bytes }),
        }
    }
    Ok(Tiling {
        tile_pixels,
        tiles: pixels.div_ceil(tile_pixels),
        buffers,
    })
}

/// Pixels per tile for a frame of `pixels` whose tiles may hold at most `limit`: the whole
/// frame when it fits, else the largest multiple of `group` (the kernels' workgroup width)
/// within the limit; 0 when not even one group fits.
fn tile_pixels(pixels: u64, limit: u64, group: u64) -> u64 {
    if pixels <= limit {
        pixels
    } else {
        limit / group * group
    }
}

/// The bytes of per-tile buffers a frame may use when the caller sets no budget: half of
/// what the device may use (its reported memory budget, else its largest device-local
/// heap), which leaves the rest to the scene, the frame's readback and other programs.
pub fn default_tile_budget(device: &DeviceInfo) -> u64 {
    device.usable_bytes() / 2
}

/// The refusal of a frame whose smallest tile (`group` pixels, each with `per_pixel`
/// bytes in each of the tile's buffers, of `what`) fits neither `budget` nor the device's
/// largest storage buffer: the request is too large for this device, whatever the tiling,
/// and says so with numbers.
fn no_tile_fits(
    device: &DeviceInfo,
    what: &str,
    per_pixel: &[(Binding, u64)],
    group: u64,
    budget: u64,
) -> Error {
    let all: u64 = per_pixel.iter().map(|(_, b)| b).sum();
    let largest = per_pixel.iter().map(|(_, b)| *b).max().unwrap_or(0);
    let smallest = group * all;
    let range = u64::from(device.max_storage_buffer_range);
    let why = if smallest > budget {
        format!("the memory budget of {budget} bytes")
    } else {
        format!(
            "the largest storage buffer of {} ({range} bytes; one of its buffers takes {} \
             bytes)",
            device.name,
            group * largest
        )
    };
    Error::TooLarge(format!(
        "one pixel's {what} take {all} bytes, and the smallest tile ({group} pixels) \
         {smallest} bytes, more than {why}; lower the depth (or the lights, for queues), raise \
         --tile-budget, or use another device"
    ))
}
