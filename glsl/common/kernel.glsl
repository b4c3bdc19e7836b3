// The prologue of every frame kernel, included right after its `#version` and the include
// extension: the layouts every kernel shares, and the workgroup width the host plans its
// tiles and dispatches in (WORKGROUP_WIDTH, src/constants.rs).

#ifndef PAPRSEK_KERNEL_GLSL
#define PAPRSEK_KERNEL_GLSL

#extension GL_EXT_control_flow_attributes : require
// Declared before anything else: glslang gives gl_WorkGroupSize the size declared so far,
// so a function above this line that used it would see (1, 1, 1), silently.
layout(local_size_x = WORKGROUP_WIDTH) in;
#include "layout.glsl"

#endif
