// What the wavefront kernels share: the queue state's layout and the fixed-point pixel
// sums.
//
// Level 0 has no queue: its trace makes each pixel's primary ray itself, and sets the
// pixel's sums with its first contribution (no zeroing pass).
//
// Queue state (QueueState, zeroed by `generate` for each tile), for every tree level L
// (QUEUE_LEVEL_WORDS, 12, a level):
//   words 12L .. 12L+2     indirect dispatch size of `trace` at level L (x, y, z)
//   word  12L+3            rays in level L's queue
//   words 12L+4 .. 12L+6   indirect dispatch size of `shadow` at level L
//   word  12L+7            shadow rays queued at level L
//   words 12L+8 .. 12L+10  indirect dispatch size of `shadow_sorted` at level L
//   word  12L+11           level L's shadow rays listed in ShadowsToSort
// Every level has its own words, so no kernel resets a count that another reads: the
// kernels that fill a queue also raise its dispatch size (atomicMax), and nothing goes
// back to the host between levels. Ray queues of levels 1 and deeper alternate between two
// halves of RayQueues (level L uses half L % 2); the shadow queue is reused by every level,
// or has halves of its own where a launch traces a level's shadow rays beside the next
// level's rays (shadow_slot, shadows_beside). That launch (trace_shadow.comp, the GPU
// shape) is sized by level L's trace words, which then count two workgroups per block of
// 64 entries of either queue it drains: level L's rays and level L - 1's shadow rays.

#ifndef PAPRSEK_WAVEFRONT_GLSL
#define PAPRSEK_WAVEFRONT_GLSL

#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_ballot : require
#extension GL_KHR_shader_subgroup_arithmetic : require

// Where a level's words sit in the queue state (QUEUE_* on the host).
uint trace_args(uint level) { return QUEUE_LEVEL_WORDS * level + QUEUE_TRACE_ARGS; }
uint ray_count_word(uint level) { return QUEUE_LEVEL_WORDS * level + QUEUE_RAY_COUNT; }
uint shadow_args(uint level) { return QUEUE_LEVEL_WORDS * level + QUEUE_SHADOW_ARGS; }
uint shadow_count_word(uint level) { return QUEUE_LEVEL_WORDS * level + QUEUE_SHADOW_COUNT; }
uint sorted_args(uint level) { return QUEUE_LEVEL_WORDS * level + QUEUE_SORTED_ARGS; }
uint sorted_count_word(uint level) { return QUEUE_LEVEL_WORDS * level + QUEUE_SORTED_COUNT; }

// The queue entry `i` of level `level`'s ray queue.
uint queue_slot(uint level, uint i) { return (level % 2u) * step.queue_capacity + i; }

// Takes `total` consecutive free entries of the queue whose fill count is at `count_word`
// and whose dispatch size is at `args_word`, for the whole subgroup at once: one atomic per
// subgroup instead of one per entry, since thousands of invocations filling one queue
// would otherwise queue up on its counter. Returns the first of them, the same in every
// invocation; the caller writes those below `capacity`. An entry at or past `capacity`
// raises the overflow flag, so the host renders the frame again with larger queues. Every
// active invocation of the subgroup must call it together, with the same `total`.
// `roles`: the launch that drains the queue gives each of its workgroups one of that many
// roles in turn (trace_shadow.comp's two), so it needs that many workgroups per block of
// the queue's entries.
uint take_block(uint count_word, uint args_word, uint roles, uint capacity, uint total) {
    uint base = 0u;
    if (subgroupElect() && total > 0u) {
        base = atomicAdd(queue_state[count_word], total);
        uint end = min(base + total, capacity);
        if (base + total > capacity) raise_status(STATUS_QUEUE_OVERFLOW);
        if (end > 0u) {
            atomicMax(queue_state[args_word], roles * ((end - 1u) / WORKGROUP_WIDTH + 1u));
        }
    }
    return subgroupBroadcastFirst(base);
}

// Whether level `level`'s shadow rays are traced beside the next level's rays, in that
// level's launch of trace_shadow.comp (SHADOWS_BESIDE_TRACE), from the level before
// FIRST_LEVEL_BESIDE_SHADOWS on; the last level's never are (there is no next level), nor
// any where a frame has no shadow rays. The host records the launches by the same rule
// (gpu::schedules::wavefront).
bool shadows_beside(uint level) {
    return SHADOWS_BESIDE_TRACE && SHADOWS && level + 1u >= FIRST_LEVEL_BESIDE_SHADOWS
        && level < frame.counts.y;
}

// The roles (take_block) of the launch that drains level `level`'s shadow rays and of the
// one that drains level `level` + 1's rays: one launch of trace_shadow.comp with its two
// roles where the shadow rays go beside those rays (shadows_beside), else one role each.
uint roles_beside(uint level) { return shadows_beside(level) ? 2u : 1u; }

// Where entry `i` of level `level`'s shadow queue lies. In the shape that traces shadow
// rays beside the next level's rays (SHADOWS_BESIDE_TRACE), the queue has a half per level
// parity at every level, so that such a launch reads one half while it fills the other;
// else every level reuses the one queue.
uint shadow_slot(uint level, uint i) {
    return SHADOWS_BESIDE_TRACE ? (level % 2u) * step.shadow_capacity + i : i;
}

// Where each of a subgroup's invocations puts one entry of a run it is adding to where
// `wants` holds, and the run's length: its entries lie side by side, in lane order, from
// `first`. Lanes that trace side by side walk alike when their rays are alike (the same
// light's shadow rays from neighbouring pixels, or their mirror rays), and a SIMD group
// walks as long as its longest ray.
uint run_entry(uint first, bool wants, out uint length) {
    uvec4 ballot = subgroupBallot(wants);
    length = subgroupBallotBitCount(ballot);
    return first + subgroupBallotExclusiveBitCount(ballot);
}

// Counts the subgroup's rays (`counted`, of kind `kind`) at `level` with one atomic per
// kind instead of one per ray: llvmpipe takes a vector's atomics one lane at a time, and
// the two cores' lanes all add to the same few words. Every invocation of the subgroup must
// call it together.
void count_subgroup_rays(bool counted, uint kind, uint level) {
    if (!COUNT_RAYS) return;
    [[unroll]] for (uint k = 0u; k < RAY_KINDS; ++k) {
        uint n = subgroupAdd(counted && kind == k ? 1u : 0u);
        if (subgroupElect()) count_rays(k, level, n);
    }
}

// Channel value v (0 or more) as a 64-bit fixed-point number, 32 integer and 32 fraction
// bits, in (low, high) words; NaN and values of 0 or less give 0.
void fixed_point(real v, out uint low, out uint high) {
    v = min(v, 2147483520.0);
    low = 0u;
    high = 0u;
    if (!(v > 0.0)) return;
    real whole = floor(v);
    high = uint(whole);
    low = uint((v - whole) * 4294967296.0);
}

// Adds colour c to the pixel's fixed-point sums, the carry taken by hand. Integer
// addition is associative, so the sum has the same bits in any order of adding.
void accumulate(uint pixel, real3 c) {
    for (uint ch = 0u; ch < 3u; ++ch) {
        uint low, high;
        fixed_point(c[ch], low, high);
        if (low == 0u && high == 0u) continue;
        uint base = ACCUMULATOR_PIXEL_WORDS * pixel + 2u * ch;
        uint before = atomicAdd(sums[base], low);
        uint carry = before > 0xFFFFFFFFu - low ? 1u : 0u;
        if (high + carry != 0u) atomicAdd(sums[base + 1u], high + carry);
    }
}

// Sets the pixel's sums to colour c: for the first contribution of a pixel, which only
// its primary ray makes (level 0's trace runs before anything else adds to the pixel).
void store_sums(uint pixel, real3 c) {
    for (uint ch = 0u; ch < 3u; ++ch) {
        uint low, high;
        fixed_point(c[ch], low, high);
        uint base = ACCUMULATOR_PIXEL_WORDS * pixel + 2u * ch;
        sums[base] = low;
        sums[base + 1u] = high;
    }
}

#endif
