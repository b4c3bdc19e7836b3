// Not a renderer kernel: a tile's last step when its frame goes to a PNG
// (src/gpu/engine/rgb8.rs, through FrameRecording::copy_tile_to_readback). It turns the
// tile's pixels (linear RGB float32, three values a pixel) into the PNG's 8-bit RGB bytes,
// each value quantized exactly as the host's `image::quantize` does, so that a quarter of
// the bytes cross to the host; and it counts the values that are NaN or infinite, by bit
// pattern, for the host to refuse the frame as it refuses a float image with one.
// Reads: `frame` (the tile frame buffer). Writes: `bytes`, four values a word, the first
// in the lowest byte (the host's byte order on every little-endian machine Vulkan runs
// on); `non_finite`, added to.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/quantize.glsl"
layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Frame { float frame[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Bytes { uint bytes[]; };
layout(std430, set = 0, binding = 2) buffer NonFinite { uint non_finite; };
layout(push_constant) uniform Values {
    // The tile's channel values: three a pixel.
    uint count;
} values;

void main() {
    // Large tiles take rows of workgroups along y.
    uint word = gl_GlobalInvocationID.y * (gl_NumWorkGroups.x * gl_WorkGroupSize.x)
              + gl_GlobalInvocationID.x;
    uint first = 4u * word;
    if (first >= values.count) return;
    uint packed = 0u;
    uint bad = 0u;
    for (uint k = 0u; k < 4u; ++k) {
        if (first + k < values.count) {
            float v = frame[first + k];
            packed |= quantize(v) << (8u * k);
            bad += non_finite_bits(v) ? 1u : 0u;
        }
    }
    bytes[word] = packed;
    if (bad > 0u) atomicAdd(non_finite, bad);
}
