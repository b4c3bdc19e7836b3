// What the wavefront kernels share: the queue state's layout and the fixed-point pixel
// sums.
//
// Queue state (QueueState, zeroed by `generate` for each tile), for every tree level L:
//   words 8L .. 8L+2   indirect dispatch size of `trace` at level L (x, y, z)
//   word  8L+3         rays in level L's queue
//   words 8L+4 .. 8L+6 indirect dispatch size of `shadow` at level L
//   word  8L+7         shadow rays queued at level L
// Every level has its own words, so no kernel resets a count that another reads: the
// kernels that fill a queue also raise its dispatch size (atomicMax), and nothing goes
// back to the host between levels. Ray queues alternate between two halves of RayQueues
// (level L uses half L % 2); the shadow queue is reused by every level.

#ifndef PAPRSEK_WAVEFRONT_GLSL
#define PAPRSEK_WAVEFRONT_GLSL

// Invocations per workgroup of every wavefront kernel; the dispatch sizes count in it.
#define WAVEFRONT_GROUP 64

uint trace_args(uint level) { return 8u * level; }
uint ray_count_word(uint level) { return 8u * level + 3u; }
uint shadow_args(uint level) { return 8u * level + 4u; }
uint shadow_count_word(uint level) { return 8u * level + 7u; }

// The queue entry `i` of level `level`'s ray queue.
uint queue_slot(uint level, uint i) { return (level % 2u) * step.queue_capacity + i; }

// Takes the next free entry of the queue whose fill count is at `count_word` and whose
// dispatch size is at `args_word`, growing that dispatch to cover it. Returns false (and
// raises the overflow flag, so the host renders the frame again with larger queues) when
// the queue is full.
bool take_entry(uint count_word, uint args_word, uint capacity, out uint entry) {
    entry = atomicAdd(queue_state[count_word], 1u);
    if (entry >= capacity) {
        raise_status(STATUS_QUEUE_OVERFLOW);
        return false;
    }
    atomicMax(queue_state[args_word], entry / uint(WAVEFRONT_GROUP) + 1u);
    return true;
}

// Adds colour c (every channel 0 or more) to the pixel's fixed-point sums: 32 integer and
// 32 fraction bits per channel in (low, high) words, the carry taken by hand. Integer
// addition is associative, so the sum has the same bits in any order of adding.
void accumulate(uint pixel, vec3 c) {
    for (uint ch = 0u; ch < 3u; ++ch) {
        float v = min(c[ch], 2147483520.0);
        if (!(v > 0.0)) continue;
        float whole = floor(v);
        uint high = uint(whole);
        uint low = uint((v - whole) * 4294967296.0);
        uint base = 8u * pixel + 2u * ch;
        uint before = atomicAdd(sums[base], low);
        uint carry = before > 0xFFFFFFFFu - low ? 1u : 0u;
        if (high + carry != 0u) atomicAdd(sums[base + 1u], high + carry);
    }
}

#endif
