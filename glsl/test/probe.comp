// Not a renderer kernel: the vk layer's own tests (tests/vk_layer.rs) run it to see that
// specialization constants (the workgroup size among them), 3-D and indirect dispatch,
// buffer-range barriers, build-time variants and optional device features work.
// Reads and writes: `values`, one u32 per invocation of a width x height x depth grid:
// values[i] = values[i] * SCALE + push.add.
// variant f64: PROBE_F64
#version 450
// The f64 variant needs the device's shaderFloat64, enabled only when asked for.
// The workgroup width is specialization constant 0 (default 32).
layout(local_size_x = 32, local_size_x_id = 0) in;
layout(constant_id = 1) const uint SCALE = 1;

layout(std430, set = 0, binding = 0) buffer Values { uint values[]; };
layout(push_constant) uniform Probe {
    uint width;
    uint height;
    uint depth;
    uint add;
} probe;

void main() {
    uvec3 id = gl_GlobalInvocationID;
    if (id.x >= probe.width || id.y >= probe.height || id.z >= probe.depth) return;
    uint i = (id.z * probe.height + id.y) * probe.width + id.x;
#ifdef PROBE_F64
    // Exact in double for every value the tests use.
    double wide = double(values[i]) * double(SCALE) + double(probe.add);
    values[i] = uint(wide);
#else
    values[i] = values[i] * SCALE + probe.add;
#endif
}
