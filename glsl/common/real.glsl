#ifndef PAPRSEK_REAL_GLSL
#define PAPRSEK_REAL_GLSL

// The arithmetic precision of geometry and shading: float32, or float64 in the `f64`
// variant of every kernel (PRECISION_F64, the host's `Precision::F64`; the device needs
// shaderFloat64). `real` is that type. A literal like 1e-4 is a float32 constant, rounded
// before it is widened: constants that are not exact in float32 are written as quotients
// of exact ones, which round once, in `real` (THESIS_OFFSET, SHADOW_EPSILON). Path weights stay float32 in both:
// they decide the cutoff, exactly as every renderer decides it (traced_weight). The frame
// buffer stays float32: it is the image.
#ifdef PRECISION_F64
#define real double
#define real2 dvec2
#define real3 dvec3
#define real4 dvec4
#else
#define real float
#define real2 vec2
#define real3 vec3
#define real4 vec4
#endif

#endif
