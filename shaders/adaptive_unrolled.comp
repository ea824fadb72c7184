#version 460
// Adaptive tessellation of (rational) Bézier pieces of degree 1 to 3: the kernel of
// adaptive.comp (see there) written out for these degrees only, the same operations in
// the same order (its pipelines take lavapipe well under a second to create, the general
// kernel's a few seconds). The host routes every such piece here but polynomial
// cubics (adaptive_cubic.comp).
#extension GL_GOOGLE_include_directive : require
#define ADAPTIVE_CUBIC 0
#define ADAPTIVE_UNROLLED 1
#include "adaptive.glsl"
