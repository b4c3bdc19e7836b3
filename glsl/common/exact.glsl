// Exact arithmetic in `real` that needs no fused multiply-add: GLSL's fma() is fused only
// where the driver makes it so, and llvmpipe (Mesa 22.3) computes fma(a, b, c) as a
// rounded product plus c, which made fma(a, a, -a*a) zero and left the sphere test's
// |f|^2 - r^2 with the cancellation it was written to avoid. Every operation is `precise`
// so that no compiler contracts it into an fma of its own. Tested on the device by
// tests/exact_arithmetic.rs through glsl/test/exact.comp.

#ifndef PAPRSEK_EXACT_GLSL
#define PAPRSEK_EXACT_GLSL

#include "real.glsl"

// The unit roundoff of `real`: 2^-24 in float32, 2^-53 in float64.
#ifdef PRECISION_F64
const double UNIT_ROUNDOFF = 1.1102230246251565404236316680908203125e-16LF;
#else
const float UNIT_ROUNDOFF = 5.9604644775390625e-08;
#endif

// The bound on the relative error of n roundings, gamma(n) = n u / (1 - n u) (Higham;
// pbrt-v4's `gamma`).
real gamma_bound(real n) {
    return n * UNIT_ROUNDOFF / (1.0 - n * UNIT_ROUNDOFF);
}

// Veltkamp's splitter, 2^s + 1 for half of real's significand (s = 12 in float32, 27 in
// float64).
#ifdef PRECISION_F64
const double SPLITTER = 134217729.0LF;
#else
const float SPLITTER = 4097.0;
#endif

// x * x - fl(x * x) exactly (Dekker's product, Veltkamp's split): x = high + low, each
// with half of x's significand, so that every product of the halves is exact, and so is
// each step of the sum. The same bits as a fused fma(x, x, -square) wherever the square
// neither overflows nor leaves the normal range.
real square_residue(real x, real square) {
    precise real scaled = SPLITTER * x;
    precise real high = scaled - (scaled - x);
    precise real low = x - high;
    precise real residue = ((high * high - square) + 2.0 * high * low) + low * low;
    return residue;
}

// |f|^2 - r^2 without the cancellation of two large squares: each square split into its
// rounded value and its exact rounding error (square_residue), the large parts summed and
// differenced first. For an eye 1 unit above a sphere of radius 1e5 this is the difference
// between t off by 0.16% and t to float32 accuracy (hard case 2).
real squares_minus(real3 f, real r) {
    precise real3 squares = f * f;
    precise real3 errors = real3(square_residue(f.x, squares.x), square_residue(f.y, squares.y),
                                 square_residue(f.z, squares.z));
    precise real rr = r * r;
    precise real err_r = square_residue(r, rr);
    // The largest square first: the sum of the other two and the difference with r^2
    // lose least.
    precise real largest = max(squares.x, max(squares.y, squares.z));
    precise real rest = squares.x + squares.y + squares.z - largest;
    precise real head = (largest - rr) + rest;
    return head + ((errors.x + errors.y + errors.z) - err_r);
}

#endif
