#version 460
// The composite of a group's layer (src/render/fill_draws.rs, GroupDraw): per pixel of
// the cover rectangle, the mean of the layer image's samples (premultiplied, encoded, as
// the picture's resolve takes them) times the group's opacity, blended premultiplied over
// what lies below. The layer's origin in the target's pixels is params.geometry.xy; the
// opacity is every channel of params.colour. The CPU counterpart is
// src/render/fill_paint.rs, composite_pixel.
//
// With MASK, the step that masks a group's layer: the mean of the mask's picture gives
// its luminance times alpha (params.paint.x = FILL_MASK_LUMINANCE) or its alpha as the
// output's alpha, which the blend multiplies the layer by. The CPU counterpart is
// src/render/fill_paint.rs, mask_value.
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "render_interface.glsl"

layout(push_constant) uniform Push { FillParams params; };

// Set 0 is the stops' (render_fill.frag), bound for the whole frame. A layer of one
// sample per pixel (SINGLE_SAMPLE) is not a multisampled image.
#ifdef SINGLE_SAMPLE
layout(set = 1, binding = 0) uniform texture2D group_layer;
#else
layout(set = 1, binding = 0) uniform texture2DMS group_layer;
#endif

layout(location = 0) out vec4 frag;

void main() {
    ivec2 at = ivec2(gl_FragCoord.xy) - ivec2(params.geometry.xy);
#ifdef SINGLE_SAMPLE
    vec4 mean = texelFetch(group_layer, at, 0);
#else
    int samples = textureSamples(group_layer);
    vec4 sum = vec4(0.0);
    for (int s = 0; s < samples; ++s) {
        sum += texelFetch(group_layer, at, s);
    }
    vec4 mean = sum / float(samples);
#endif
#ifdef MASK
    // Premultiplied: the luminance of the colour times alpha is that of the stored one.
    float value = params.paint.x == FILL_MASK_LUMINANCE
        ? dot(mean.rgb, vec3(0.2126, 0.7152, 0.0722))
        : mean.a;
    frag = vec4(0.0, 0.0, 0.0, clamp(value, 0.0, 1.0));
#else
    frag = mean * params.colour;
#endif
}
