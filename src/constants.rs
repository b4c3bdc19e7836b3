//! Numbers the host and the kernels must agree on, in one place. `build.rs` includes this
//! file and defines each entry of [`GLSL_DEFINES`] as a macro for every kernel it
//! compiles, so GLSL never spells one of these numbers itself.

/// Tree levels the ray counters keep: the primary level and one per depth step up to
/// `scene::MAX_DEPTH` (64).
pub const RAY_LEVELS: u32 = 65;
/// Ray kinds the counters keep per level (`RayKind`).
pub const RAY_KINDS: u32 = 4;
/// Words of the counters buffer: a 64-bit count, as (low, high) u32 words, per level and
/// kind, then the status words.
pub const RAY_COUNT_WORDS: u32 = 2 * RAY_KINDS * RAY_LEVELS;
/// Index of the frame's status word, after the counts: flags the kernels raise.
pub const STATUS_WORD: u32 = RAY_COUNT_WORDS;
/// Status flag: a wavefront queue was too small for the rays spawned into it, and rays
/// were lost; the host renders the frame again with larger queues.
pub const STATUS_QUEUE_OVERFLOW: u32 = 1;
/// Status flag: the driver left an invocation's loops before they ended (llvmpipe's cap
/// on loop turns, docs/gpu.md "Loop turns"), so some rays were traced only in part; the
/// host renders the frame again with a schedule whose invocations do less, or refuses it.
pub const STATUS_LOOPS_CUT: u32 = 2;
/// The loop guard (`loops_were_cut` in glsl/common/loop_guard.glsl) steps `x -> x^2 + 1`
/// from this seed, which the kernels read from the frame, until `x` reaches
/// [`LOOP_GUARD_END`]: a loop whose turns no compiler can count, unroll or fold.
pub const LOOP_GUARD_SEED: u32 = 2;
/// Where the guard's `x` stops: 2 -> 5 -> 26.
pub const LOOP_GUARD_END: u32 = 26;
/// The guard's turns from its seed to its end: one turn fewer means the driver cut it.
pub const LOOP_GUARD_TURNS: u32 = 2;
/// Objects tested per loop turn with `FRUGAL_LOOPS`, by brute force and in a BVH leaf (an
/// unrolled inner loop): every turn counts against a driver's cap on loop turns, and these
/// are the longest loops a ray takes. The BVH's leaves hold at most `bvh::MAX_LEAF` (4)
/// objects, so a leaf takes no turn at all.
pub const OBJECTS_PER_TURN: u32 = 4;
/// Where the counters buffer keeps, as a 64-bit count (low, high words), the workgroups
/// the thesis schedule launched below the root from its lists of live workgroups
/// (`KernelShape::launches_live_groups`): at the tree's inner nodes, then at its leaves.
/// The host makes the launches' invocations of them.
pub const INNER_GROUPS_WORD: u32 = STATUS_WORD + 4;
pub const LEAF_GROUPS_WORD: u32 = INNER_GROUPS_WORD + 2;
/// Words of the counters buffer in all (the status word padded to 16 bytes, then the
/// counts of launched workgroups, padded).
pub const COUNTER_WORDS: u32 = RAY_COUNT_WORDS + 8;
/// Deepest tree the megakernel and the wavefront accept (their stacks and queues do not
/// grow with 2^depth): `scene::MAX_DEPTH`.
pub const MAX_STREAM_DEPTH: u32 = RAY_LEVELS - 1;

/// Invocations per workgroup of every frame kernel (`local_size_x`): tiles are multiples
/// of it.
pub const WORKGROUP_WIDTH: u32 = 64;

/// The kinds of ray the counters keep, as the kernels number them (`RayKind`).
pub const RAY_PRIMARY: u32 = 0;
pub const RAY_SHADOW: u32 = 1;
pub const RAY_REFLECTED: u32 = 2;
pub const RAY_REFRACTED: u32 = 3;

/// Floats of one frame-buffer pixel: linear RGB.
pub const PIXEL_FLOATS: u32 = 3;
/// Words of one pixel's wavefront accumulator: per channel of four (RGB and padding), a
/// 64-bit fixed-point sum as (low, high) words.
pub const ACCUMULATOR_PIXEL_WORDS: u32 = 8;

/// Words of one level's queue state: the indirect dispatch size (x, y, z) of its trace
/// kernel and the fill count of its ray queue, then the same for its shadow kernel and
/// queue, and for the sorted shadow kernel and its list of the shadow rays to sort
/// (glsl/wavefront/wavefront.glsl).
pub const QUEUE_LEVEL_WORDS: u32 = 12;
/// Offsets in a level's queue state words.
pub const QUEUE_TRACE_ARGS: u32 = 0;
pub const QUEUE_RAY_COUNT: u32 = 3;
pub const QUEUE_SHADOW_ARGS: u32 = 4;
pub const QUEUE_SHADOW_COUNT: u32 = 7;
pub const QUEUE_SORTED_ARGS: u32 = 8;
pub const QUEUE_SORTED_COUNT: u32 = 11;
/// Words of the wavefront's queue state (`QueueState`): every level's.
pub const QUEUE_STATE_WORDS: u32 = QUEUE_LEVEL_WORDS * RAY_LEVELS;

/// A ray stops this share of the distance short of where it starts or ends, as a divisor:
/// the thesis's offset along the normal, and the robust shadow ray's margin before its
/// light (`1 / 10 000` in both).
pub const OFFSET_DIVISOR: u32 = 10_000;

/// Entries of the BVH traversal stack, in the kernels and on the CPU (`bvh::STACK_SIZE`):
/// one per level below the root is enough, and the builder keeps every path shorter.
pub const BVH_STACK_SIZE: u32 = 64;
/// The bit of a BVH leaf's object count (`count_a`, `count_b` in the kernels' entries)
/// that says its objects are triangles; a leaf without it holds spheres (no leaf holds
/// both).
pub const LEAF_OF_TRIANGLES: u32 = 1 << 31;
/// Transparent crossings a shadow ray keeps in object order before it multiplies them
/// (glsl/common/bvh.glsl): up to this many, its product is the same bits as brute
/// force's; past it, later crossings are multiplied in the order the tree finds them.
pub const MAX_SORTED_CROSSINGS: u32 = 8;
// glsl/common/bvh.glsl sorts them with a network made for exactly 8.
const _: () = assert!(MAX_SORTED_CROSSINGS == 8);

/// The first level whose rays the wavefront traces beside the level before's shadow rays,
/// in one launch, where the frame calls for that (`gpu::FrameSpec::traces_shadows_beside`,
/// wavefront/trace_shadow.comp). The levels above it are the frame's largest launches,
/// where each kernel at its own occupancy beats the two sharing one and the barrier
/// between them costs little.
pub const FIRST_LEVEL_BESIDE_SHADOWS: u32 = 2;
/// The most pixels a frame may have for the wavefront to trace its shadow rays beside the
/// next level's rays (`gpu::FrameSpec::traces_shadows_beside`): 2^20, between the 700x700
/// frames it was measured to speed up and the 1920x1080 ones it slowed.
pub const SHADOWS_BESIDE_MOST_PIXELS: u64 = 1 << 20;

/// Bytes the materials' and the lights' uniform blocks are declared with in the kernels'
/// `uniform` variants (`gpu::SceneMemory::Uniform`), the most a scene may put in one: the
/// range lavapipe and most devices bind, though Vulkan promises only 16 KiB.
pub const UNIFORM_BLOCK_BYTES: u32 = 65_536;

/// The variants a render kernel is compiled in besides itself (variant "", float32 with the
/// scene in storage buffers), by name, with the macros each defines: its file says
/// `// variants: render`, and `build.rs` compiles it once more for each entry.
/// `gpu::layout::kernel_variant` names the one a frame takes: PRECISION_F64 for
/// `Precision::F64`, SCENE_IN_UNIFORMS for `SceneMemory::Uniform`, FRUGAL_SEARCHES for the
/// searches that spend as few loop turns as they can.
pub const RENDER_VARIANTS: [(&str, &[&str]); 7] = [
    ("f64", &["PRECISION_F64"]),
    ("uniform", &["SCENE_IN_UNIFORMS"]),
    ("f64_uniform", &["PRECISION_F64", "SCENE_IN_UNIFORMS"]),
    ("frugal", &["FRUGAL_SEARCHES"]),
    ("f64_frugal", &["PRECISION_F64", "FRUGAL_SEARCHES"]),
    ("uniform_frugal", &["SCENE_IN_UNIFORMS", "FRUGAL_SEARCHES"]),
    (
        "f64_uniform_frugal",
        &["PRECISION_F64", "SCENE_IN_UNIFORMS", "FRUGAL_SEARCHES"],
    ),
];

/// The macros every kernel is compiled with: name and value.
pub const GLSL_DEFINES: [(&str, u32); 32] = [
    ("WORKGROUP_WIDTH", WORKGROUP_WIDTH),
    ("RAY_PRIMARY", RAY_PRIMARY),
    ("RAY_SHADOW", RAY_SHADOW),
    ("RAY_REFLECTED", RAY_REFLECTED),
    ("RAY_REFRACTED", RAY_REFRACTED),
    ("PIXEL_FLOATS", PIXEL_FLOATS),
    ("ACCUMULATOR_PIXEL_WORDS", ACCUMULATOR_PIXEL_WORDS),
    ("QUEUE_LEVEL_WORDS", QUEUE_LEVEL_WORDS),
    ("QUEUE_TRACE_ARGS", QUEUE_TRACE_ARGS),
    ("QUEUE_RAY_COUNT", QUEUE_RAY_COUNT),
    ("QUEUE_SHADOW_ARGS", QUEUE_SHADOW_ARGS),
    ("QUEUE_SHADOW_COUNT", QUEUE_SHADOW_COUNT),
    ("QUEUE_SORTED_ARGS", QUEUE_SORTED_ARGS),
    ("QUEUE_SORTED_COUNT", QUEUE_SORTED_COUNT),
    ("OFFSET_DIVISOR", OFFSET_DIVISOR),
    ("BVH_STACK_SIZE", BVH_STACK_SIZE),
    ("MAX_SORTED_CROSSINGS", MAX_SORTED_CROSSINGS),
    ("LEAF_OF_TRIANGLES", LEAF_OF_TRIANGLES),
    ("QUEUE_STATE_WORDS", QUEUE_STATE_WORDS),
    ("RAY_LEVELS", RAY_LEVELS),
    ("RAY_KINDS", RAY_KINDS),
    ("COUNTER_WORDS", COUNTER_WORDS),
    ("STATUS_WORD", STATUS_WORD),
    ("INNER_GROUPS_WORD", INNER_GROUPS_WORD),
    ("LEAF_GROUPS_WORD", LEAF_GROUPS_WORD),
    ("STATUS_QUEUE_OVERFLOW", STATUS_QUEUE_OVERFLOW),
    ("STATUS_LOOPS_CUT", STATUS_LOOPS_CUT),
    ("OBJECTS_PER_TURN", OBJECTS_PER_TURN),
    ("LOOP_GUARD_END", LOOP_GUARD_END),
    ("MAX_STREAM_DEPTH", MAX_STREAM_DEPTH),
    ("FIRST_LEVEL_BESIDE_SHADOWS", FIRST_LEVEL_BESIDE_SHADOWS),
    ("UNIFORM_BLOCK_BYTES", UNIFORM_BLOCK_BYTES),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_loop_guard_takes_its_turns_from_its_seed_to_its_end() {
        let (mut x, mut turns) = (LOOP_GUARD_SEED, 0);
        while x < LOOP_GUARD_END {
            x = x * x + 1;
            turns += 1;
        }
        assert_eq!((x, turns), (LOOP_GUARD_END, LOOP_GUARD_TURNS));
    }
}
