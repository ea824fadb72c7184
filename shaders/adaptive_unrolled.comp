#version 460
// Adaptive tessellation of (rational) Bézier pieces of degree 1 to 3: the kernel of
// adaptive.comp (see there) with its private arrays unrolled into named variables, the
// same operations in the same order. The host routes every such piece here but polynomial
// cubics (adaptive_cubic.comp).
#extension GL_GOOGLE_include_directive : require
#define ADAPTIVE_CUBIC 0
#define ADAPTIVE_UNROLLED 1
#include "adaptive.glsl"
