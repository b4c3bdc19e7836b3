// Thesis step 1, kernel primRays: the primary ray of every pixel of the tile.
// Reads: frame (camera). Writes: hit-stack slot 0 (ray, weight 1).
#version 450
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;
#include "../common/layout.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= step.tile_pixels) return;
    uint pixel = step.tile_start + i;
    uint width = frame.size.x;
    uint height = frame.size.y;
    float dx = float(pixel % width) - float(width) / 2.0 + 0.5;
    float dy = float(height) / 2.0 - float(pixel / width) - 0.5;
    vec3 direction = normalize(frame.forward.xyz + frame.right.xyz * dx + frame.up.xyz * dy);
    nodes[node_index(0u, i)] = ray_node(frame.origin.xyz, direction, 1.0, NO_OBJECT);
}
