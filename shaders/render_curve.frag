#version 460
// One flat colour per primitive (strokes, fills and hairlines alike).

layout(location = 0) flat in vec4 colour;
layout(location = 0) out vec4 frag;

void main() {
    frag = colour;
}
