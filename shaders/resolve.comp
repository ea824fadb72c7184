#version 460
// Resolve of the multisampled target straight into the host-visible readback buffer: per
// pixel the mean of its samples in linear light (fetches from the sRGB image decode),
// encoded to sRGB and packed as RGBA8 (red in the low byte). One dispatch per band of
// pixels that one storage-buffer binding holds. On lavapipe this replaces a
// vkCmdResolveImage (run as a blit, 60+ ms at 1024x768) and a copy to the buffer.
// The CPU counterpart is src/render/resolve.rs. With RESOLVE_UNORM (the fill target,
// UNORM) the mean is stored as it is, without encoding.
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "render_interface.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0) uniform texture2DMS target;
layout(set = 0, binding = 1, std430) buffer Pixels { uint pixels[]; };

layout(push_constant) uniform Push { ResolveParams params; };

// Linear light to the sRGB transfer function's encoded value, both in [0, 1].
float encode_srgb(float linear) {
    float c = clamp(linear, 0.0, 1.0);
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

// An encoded value in [0, 1] to its nearest byte.
uint to_byte(float v) {
    return uint(floor(clamp(v, 0.0, 1.0) * 255.0 + 0.5));
}

void main() {
    uint run = min(params.run, RESOLVE_MAX_RUN);
    uint samples = min(params.samples, RESOLVE_MAX_SAMPLES);
    uint band = params.pixel_end - params.first_pixel;
    uint local_begin = gl_GlobalInvocationID.x * run;
    if (local_begin >= band) {
        return;
    }
    uint local_end = min(local_begin + run, band);
    for (uint i = local_begin; i < local_end; ++i) {
        uint p = params.first_pixel + i;
        ivec2 xy = ivec2(p % params.width, p / params.width);
        vec4 sum = vec4(0.0);
        for (uint s = 0u; s < samples; ++s) {
            sum += texelFetch(target, xy, int(s));
        }
        vec4 mean = sum / float(samples);
#ifdef RESOLVE_UNORM
        // A UNORM target holds encoded values already (fills blend them as SVG does).
        uint r = to_byte(mean.r);
        uint g = to_byte(mean.g);
        uint b = to_byte(mean.b);
#else
        uint r = to_byte(encode_srgb(mean.r));
        uint g = to_byte(encode_srgb(mean.g));
        uint b = to_byte(encode_srgb(mean.b));
#endif
        uint a = to_byte(mean.a);
        pixels[i] = r | (g << 8) | (b << 16) | (a << 24);
    }
}
