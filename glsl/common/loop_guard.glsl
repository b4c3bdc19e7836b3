// Knowing when a driver cut an invocation's loops short. llvmpipe (lavapipe's compiler)
// counts the loop turns of each SIMD vector of invocations, over all its loops together,
// and once the count reaches its cap (Mesa's LP_MAX_TGSI_LOOP_ITERATIONS, 65 535) it leaves
// every loop after the turn it is in, without a word. The picture is then silently wrong.
// After the cap every loop runs one turn only, so a loop that needs LOOP_GUARD_TURNS (2)
// turns stops short: that is the guard. docs/gpu.md, "Loop turns".
//
// The guard's loop must survive every compiler: its seed comes from the host (a uniform or
// push constant holding LOOP_GUARD_SEED), and it ends on x -> x^2 + 1 reaching
// LOOP_GUARD_END, so no compiler can count its turns (and unroll it), nor infer from how it
// ended how many it took (a check of the loop's own condition afterwards would be folded to
// false: in the language's semantics a loop always ends by its condition).

#ifndef PAPRSEK_LOOP_GUARD_GLSL
#define PAPRSEK_LOOP_GUARD_GLSL

// True when the loops before it were cut short (or, harmlessly, when they used all but one
// turn of the cap). `seed` must be LOOP_GUARD_SEED; whatever it is, the loop ends within
// four turns (x grows while below LOOP_GUARD_END).
bool loops_were_cut(uint seed) {
    uint x = seed;
    do {
        x = x * x + 1u;
    } while (x < LOOP_GUARD_END);
    // Not `x < LOOP_GUARD_END`, which the loop's condition implies is false, and not a count
    // of turns, whose final value compilers rebuild from the exit (llvmpipe gave 2 for a
    // loop it had cut after one turn): x itself, which only a finished loop brings to
    // LOOP_GUARD_END exactly.
    return x != LOOP_GUARD_END;
}

#endif
