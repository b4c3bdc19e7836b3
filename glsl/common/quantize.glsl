// A linear channel value to 8 bits exactly as the host's `image::quantize` does for a PNG:
// clamped to [0, 1], times 255, rounded half away from zero (Rust's `round`). The fraction
// y - floor(y) is exact below 2^23, so the tie is decided exactly; NaN gives 0, as the
// host's `as u8` does. Shared by every kernel that writes 8-bit pixels.

#ifndef PAPRSEK_QUANTIZE_GLSL
#define PAPRSEK_QUANTIZE_GLSL

uint quantize(float v) {
    if (!(v > 0.0)) return 0u;
    if (v >= 1.0) return 255u;
    float y = v * 255.0;
    float q = floor(y);
    return uint(q) + (y - q >= 0.5 ? 1u : 0u);
}

// NaN or an infinity, read from the bit pattern (all 8 exponent bits set), as the host's
// `image::is_non_finite_bits`: no float comparison can hide one.
bool non_finite_bits(float v) {
    return (floatBitsToUint(v) & 0x7F800000u) == 0x7F800000u;
}

#endif
