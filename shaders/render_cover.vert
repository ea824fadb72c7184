#version 460
// Cover pass of a fill: the rectangle params.rect (pixels) as a four-vertex triangle
// strip; the stencil test keeps the covered samples and resets them to zero.
#extension GL_GOOGLE_include_directive : require
#include "render_interface.glsl"

layout(push_constant) uniform Push { FillParams params; };

void main() {
    vec2 corner = vec2(float(gl_VertexIndex & 1), float((gl_VertexIndex >> 1) & 1));
    vec2 xy = mix(params.rect.xy, params.rect.zw, corner);
    gl_Position = vec4(xy * params.to_clip.xy + params.to_clip.zw, 0.0, 1.0);
}
