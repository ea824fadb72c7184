#version 460
// Stencil pass of a fill: the tessellator's positions (device pixels), drawn as one
// triangle fan per subpath, so that each pixel's stencil counts the winding of the
// subpaths around it (nonzero: increment front faces, decrement back faces; even-odd:
// invert). No colour is written.
#extension GL_GOOGLE_include_directive : require
#include "render_interface.glsl"

// The (x, y) of the tessellator's vertices.
layout(location = 0) in vec2 position;

layout(push_constant) uniform Push { FillParams params; };

void main() {
    gl_Position = vec4(position.xy * params.to_clip.xy + params.to_clip.zw, 0.0, 1.0);
}
