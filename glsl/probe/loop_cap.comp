// Not a renderer kernel: measures a driver's cap on an invocation's loop turns, and checks
// that the loop guard (common/loop_guard.glsl) sees it. One invocation takes up to
// `probe.turns` turns of a loop whose count no compiler can know, then the guard.
// Writes: result[0], the turns taken (fewer than asked where the driver cut the loop);
// result[1], 1 when the guard saw loops cut short; result[2], a value the loop computes, so
// that no compiler can drop it.
#version 450
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 1) in;
#include "../common/loop_guard.glsl"

layout(std430, set = 0, binding = 0) buffer Result { uint result[]; };
layout(push_constant) uniform LoopProbe {
    uint turns;
    uint guard_seed;  // LOOP_GUARD_SEED
} probe;

void main() {
    uint taken = 0u;
    uint mixed = 1u;
    for (; taken < probe.turns; ++taken) {
        mixed = mixed * 1664525u + 1013904223u;
    }
    result[0] = taken;
    result[1] = loops_were_cut(probe.guard_seed) ? 1u : 0u;
    result[2] = mixed;
}
