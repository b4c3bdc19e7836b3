// Not a renderer kernel: runs common/exact.glsl's arithmetic on the device, for
// tests/exact_arithmetic.rs to hold against exact answers.
// Reads and writes `values`: entry 2i is a case (f.xyz, r); the kernel writes into entry
// 2i + 1 squares_minus(f, r) and square_residue(f.x, f.x * f.x).
// variant f64: PRECISION_F64
#version 450
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;
#include "../common/exact.glsl"

layout(std430, set = 0, binding = 0) buffer Values { real4 values[]; };
layout(push_constant) uniform Cases {
    uint count;
} cases;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= cases.count) return;
    real4 c = values[2u * i];
    precise real square = c.x * c.x;
    values[2u * i + 1u] = real4(squares_minus(c.xyz, c.w), square_residue(c.x, square), 0.0, 0.0);
}
