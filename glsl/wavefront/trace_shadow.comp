// Wavefront steps 2 and 3 side by side, per level L from FIRST_LEVEL_BESIDE_SHADOWS on, in
// the GPU shape (SHADOWS_BESIDE_TRACE): the first half of the workgroups trace level L's
// queued rays, as `trace` does, the second half level L - 1's shadow rays, as `shadow`
// does. Both queues were filled by the launch before, so the two halves of the work need
// nothing of each other: one launch keeps the GPU busy where two, with a barrier between
// them, would each leave it part idle at their tails (docs/gpu.md, "Shadow rays beside the
// next level's rays"). The halves, not alternate workgroups: a GPU starts a launch's
// workgroups in order, so most of its cores run one kernel's code at a time (alternate
// workgroups made the frame slower than the two kernels one after the other,
// docs/BENCHMARKS.md).
// Level L - 1's shadow rays lie in the other half of the shadow queue from the one level
// L's are queued into (shadow_slot), and the pixel sums are integers, so the picture has
// the same bits as from the two kernels one after the other.
// Reads: level `step.level`'s queue, level `step.level` - 1's shadow queue, QueueState,
// scene. Writes: the next level's queue, the shadow queue, QueueState, Accumulator, the
// ray counters.
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#define SUBGROUP_KERNEL
#include "../common/kernel.glsl"
#include "trace.glsl"
#include "shadow.glsl"

void main() {
    // The role is the workgroup's, so a subgroup never holds both (their queue blocks are
    // taken by whole subgroups).
    uint w = gl_WorkGroupID.x;
    uint half_groups = gl_NumWorkGroups.x / 2u;
    bool tracing = w < half_groups;
    uint i = (tracing ? w : w - half_groups) * WORKGROUP_WIDTH + gl_LocalInvocationID.x;
    if (tracing) {
        trace_queued_ray(i, step.level);
    } else {
        trace_shadow_ray(i, step.level - 1u);
    }
    check_loops();
}
