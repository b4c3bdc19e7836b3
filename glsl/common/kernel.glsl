// The prologue of every frame kernel, included right after its `#version` and the include
// extension: the layouts every kernel shares, and the workgroup width the host plans its
// tiles and dispatches in (WORKGROUP_WIDTH, src/constants.rs).

#ifndef PAPRSEK_KERNEL_GLSL
#define PAPRSEK_KERNEL_GLSL

#extension GL_EXT_control_flow_attributes : require
#include "layout.glsl"
layout(local_size_x = WORKGROUP_WIDTH) in;

#endif
