#version 460
// Stencil pass of a stroke expanded on the device (src/render/shape_strokes.rs): the
// stroke expansion's triangles, drawn indexed by the slot pattern, each sample they cover
// counted up (clamped, so never back to 0): the stroke is one nonzero fill, painted once
// by the layer's cover however often its own triangles overlap. No colour is written.
#extension GL_GOOGLE_include_directive : require
#include "render_interface.glsl"

// The expansion's output: expansion coordinates less 1 (DrawVertex.ndc).
layout(location = 0) in vec2 position;

layout(push_constant) uniform Push { ShapeStrokeParams params; };

void main() {
    vec2 q = position.x * params.linear.xy + position.y * params.linear.zw + params.offset.xy;
    gl_Position = vec4(q, 0.0, 1.0);
}
