#version 460
// Adaptive tessellation of polynomial cubic Bézier pieces: the kernel of adaptive.comp
// (see there) with the piece in named variables and the sub-curve bound in closed form
// (adaptive::Cubic), no private arrays. The host routes every polynomial cubic piece here.
#extension GL_GOOGLE_include_directive : require
#define ADAPTIVE_CUBIC 1
#define ADAPTIVE_UNROLLED 0
#include "adaptive.glsl"
