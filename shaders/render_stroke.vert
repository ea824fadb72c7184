#version 460
// Draws the triangles of stroke_expand.comp and the renderer's fills: positions in
// normalised device coordinates with a depth (a stroke's order, DrawVertex), a paint per
// vertex (flat).

layout(location = 0) in vec3 ndc;
layout(location = 1) in uint paint;

// Linear RGBA colours (straight alpha).
layout(set = 0, binding = 0, std430) readonly buffer Paints { vec4 paints[]; };

layout(location = 0) flat out vec4 colour;

void main() {
    gl_Position = vec4(ndc, 1.0);
    colour = paints[paint];
}
