// Not a renderer kernel: `paprsek view`'s last step (src/view/present.rs). It turns a frame
// left on the device (linear RGB float32, row 0 at the top) into swapchain texels: each
// channel to 8 bits exactly as the host's `image::quantize` does for a PNG, in the byte
// order of the swapchain's format, opaque. A transfer then copies them into the image.
// Reads: `frame`. Writes: `texels`, one 32-bit texel per pixel.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/quantize.glsl"
layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Frame { float frame[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Texels { uint texels[]; };
layout(push_constant) uniform Present {
    uint width;
    uint height;
    // 1: blue in the first byte (B8G8R8A8 formats); 0: red (R8G8B8A8).
    uint bgra;
    uint unused;
} present;

void main() {
    uint x = gl_GlobalInvocationID.x;
    uint y = gl_GlobalInvocationID.y;
    if (x >= present.width || y >= present.height) return;
    uint i = y * present.width + x;
    uint r = quantize(frame[3u * i]);
    uint g = quantize(frame[3u * i + 1u]);
    uint b = quantize(frame[3u * i + 2u]);
    uint first = present.bgra != 0u ? b : r;
    uint third = present.bgra != 0u ? r : b;
    texels[i] = first | (g << 8) | (third << 16) | (255u << 24);
}
