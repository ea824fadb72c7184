#version 460
// The paint of a fill's cover pass (premultiplied; the stencil pass writes no colour).
#extension GL_GOOGLE_include_directive : require
#include "render_interface.glsl"

layout(push_constant) uniform Push { FillParams params; };

layout(location = 0) out vec4 frag;

void main() {
    frag = params.colour;
}
