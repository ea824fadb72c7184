#version 460
// Hairlines: draws a positions buffer (the tessellator's output, or the overlay) directly
// as a vertex buffer, as line strips, one pixel wide. The paint of a vertex is that of the
// run it falls in (binary search over the runs' first vertices).
#extension GL_GOOGLE_include_directive : require
#include "render_interface.glsl"

// (x, y, z, t) per vertex, as the tessellator writes it.
layout(location = 0) in vec4 position;

layout(set = 0, binding = 0, std430) readonly buffer Paints { vec4 paints[]; };
layout(set = 0, binding = 1, std430) readonly buffer Runs { PaintRun runs[]; };

layout(push_constant) uniform Push { HairlineParams params; };

layout(location = 0) flat out vec4 colour;

void main() {
    gl_Position = params.world_to_clip * vec4(position.xyz, 1.0);
    uint v = uint(gl_VertexIndex) + params.vertex_base;
    uint lo = 0u;
    uint hi = params.run_count - 1u;
    while (lo < hi) {
        uint mid = (lo + hi + 1u) / 2u;
        if (runs[mid].first_vertex <= v) {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    colour = paints[runs[lo].paint];
}
