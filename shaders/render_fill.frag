#version 460
// The paint of a fill's cover pass, premultiplied (the stencil pass writes no colour): a
// solid colour, or a linear or radial (two-point conical) gradient evaluated at the
// pixel's centre, its stops interpolated unpremultiplied as SVG says. The CPU
// counterpart is src/render/fill.rs, gradient_colour.
#extension GL_GOOGLE_include_directive : require
#define REAL float
#include "constants.glsl"
#include "render_interface.glsl"

layout(push_constant) uniform Push { FillParams params; };

layout(set = 0, binding = 0, std430) readonly buffer Stops { GradientStopRecord stops[]; };

layout(location = 0) out vec4 frag;

// t after the spread mode.
float spread(float t, uint mode) {
    if (mode == FILL_SPREAD_REFLECT) {
        float m = mod(t, 2.0);
        return m > 1.0 ? 2.0 - m : m;
    }
    if (mode == FILL_SPREAD_REPEAT) {
        return fract(t);
    }
    return clamp(t, 0.0, 1.0);
}

// The stops' colour at t in [0, 1].
vec4 stop_colour(float t) {
    uint first = params.paint.z;
    uint count = params.paint.w;
    if (t <= stops[first].offset.x) {
        return stops[first].colour;
    }
    for (uint i = 1u; i < count; ++i) {
        GradientStopRecord b = stops[first + i];
        if (t <= b.offset.x) {
            GradientStopRecord a = stops[first + i - 1u];
            float span = b.offset.x - a.offset.x;
            float u = span > 0.0 ? (t - a.offset.x) / span : 1.0;
            return mix(a.colour, b.colour, u);
        }
    }
    return stops[first + count - 1u].colour;
}

void main() {
    if (params.paint.x == FILL_PAINT_SOLID) {
        frag = params.colour;
        return;
    }
    vec2 p = gl_FragCoord.xy;
    vec4 m = params.from_pixels;
    vec2 g = vec2(m.x * p.x + m.z * p.y, m.y * p.x + m.w * p.y) + params.from_pixels_offset.xy;
    float t;
    if (params.paint.x == FILL_PAINT_LINEAR) {
        vec2 d = params.geometry.zw - params.geometry.xy;
        float len2 = dot(d, d);
        if (len2 <= 0.0) {
            // A gradient of zero length paints its last stop, whatever the spread.
            vec4 last = stops[params.paint.z + params.paint.w - 1u].colour;
            frag = vec4(last.rgb * last.a, last.a);
            return;
        }
        t = dot(g - params.geometry.xy, d) / len2;
    } else {
        // The largest t whose circle, from the focal one (t = 0) to the end one (t = 1),
        // passes through g with a radius not below 0.
        vec2 f = params.focus.xy;
        vec2 cd = params.geometry.xy - f;
        float fr = params.geometry.w;
        float dr = params.geometry.z - fr;
        vec2 pd = g - f;
        float a = dot(cd, cd) - dr * dr;
        float b = dot(pd, cd) + fr * dr;
        float c = dot(pd, pd) - fr * fr;
        // a is a difference of squares: below f32's rounding of them it is 0 (the focal
        // circle touches the end circle), and the one finite root is c / 2b
        // (RADIAL_FLAT, src/shader_constants.rs).
        if (abs(a) <= RADIAL_FLAT * max(dot(cd, cd), dr * dr)) {
            if (b == 0.0) {
                frag = vec4(0.0);
                return;
            }
            t = c / (2.0 * b);
        } else {
            float disc = b * b - a * c;
            if (disc < 0.0) {
                frag = vec4(0.0);
                return;
            }
            // The roots without cancellation: q / a and c / q.
            float q = b + (b >= 0.0 ? sqrt(disc) : -sqrt(disc));
            float t1 = q / a;
            float t2 = q != 0.0 ? c / q : t1;
            t = max(t1, t2);
            if (fr + t * dr < 0.0) {
                t = min(t1, t2);
            }
        }
        if (fr + t * dr < 0.0) {
            frag = vec4(0.0);
            return;
        }
    }
    vec4 colour = stop_colour(spread(t, params.paint.y));
    frag = vec4(colour.rgb * colour.a, colour.a);
}
