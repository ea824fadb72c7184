#version 460
// Stroke expansion: turns polylines (the tessellator's positions, or the renderer's
// overlay) into triangles of a given width in pixels, with round or miter joins and round
// or butt caps. The polyline stands for a curve: the join asked for goes only at the
// curve's corners (StrokeCurve), its smooth parts get round joins (the stroke of a smooth
// curve is the union of discs along it, which a mitre at a tight turn would overshoot),
// its caps are square to its end tangents and a closed curve's seam is joined, not
// capped. One invocation per run of a polyline (at most a thousand or so vertices,
// see StrokeCurve), looping over its vertices in the dispatch's chunk of slots: the fast
// mapping on lavapipe, and it gives each vertex its neighbours' directions without a
// search. Every loop is bounded so an invocation stays within lavapipe's 65535 loop
// iterations.
//
// Every polyline vertex owns one fixed-size slot of fan + 6 output vertices, drawn by a
// static index pattern (src/render/frame.rs, stroke_indices):
//   0..3  the quad of the segment to the next vertex (left and right at this vertex, left
//         and right at the next), triangles (0, 1, 2) and (2, 1, 3);
//   4     the vertex itself, centre of the fan;
//   5..   fan + 1 points of the join or cap, triangles (4, 5 + j, 6 + j).
// Unused geometry collapses onto one point (zero-area triangles, which rasterise nothing):
// at smooth vertices (most of a finely tessellated curve) the quads meet at the mitre of
// their offsets and the fan is unused, so a smooth stroke costs two triangles a segment.
// Output vertex: (x, y) in normalised device coordinates, the depth of the curve's order
// (DrawVertex) and the paint, 4 words.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "render_interface.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#ifdef CURVETESS_F64
layout(set = 0, binding = 0, std430) readonly buffer Positions { dvec4 positions[]; };
#define POSITION(v) vec3(positions[(v) - params.vertex_base].xyz)
#define PARAM(v) float(positions[(v) - params.vertex_base].w)
#else
layout(set = 0, binding = 0, std430) readonly buffer Positions { vec4 positions[]; };
#define POSITION(v) positions[(v) - params.vertex_base].xyz
#define PARAM(v) positions[(v) - params.vertex_base].w
#endif
layout(set = 0, binding = 1, std430) readonly buffer Curves { StrokeCurve curves[]; };
layout(set = 0, binding = 2, std430) buffer Geometry { uint geometry[]; };
layout(set = 0, binding = 3, std430) readonly buffer Corners { float corners[]; };

layout(push_constant) uniform Push { StrokeParams params; };

// The stroke's own parameters (its map, width, joins, caps, fan, depth): the dispatch's,
// or with SHAPE_STROKES each record's, from the styles buffer at its `order` (one dispatch
// for the strokes of every shape of a frame: lavapipe spends a good part of a millisecond
// on each dispatch). The dispatch's range fields (curves, slots, vertices) are always the
// push constants'.
#ifdef SHAPE_STROKES
layout(set = 0, binding = 4, std430) readonly buffer Styles { StrokeParams styles[]; };
StrokeParams style;
#define STYLE style
#else
#define STYLE params
#endif

const float PI = 3.14159265358979;
// Segments shorter than this (pixels) have no direction.
const float MIN_LENGTH = 1e-4;
// Longest run of coincident vertices searched through for a direction.
const uint MAX_SCAN = 16u;

// The projected vertex v in pixels; false behind the camera.
bool project(uint v, out vec2 px) {
    vec4 clip = STYLE.world_to_clip * vec4(POSITION(v), 1.0);
    if (clip.w <= STYLE.near_w || clip.w <= 0.0) {
        px = vec2(0.0);
        return false;
    }
    px = (clip.xy / clip.w * 0.5 + 0.5) * STYLE.viewport;
    return true;
}

// Whether the polyline breaks between local vertices k and k + 1 (both below `hi`): two
// vertices at one parameter are a jump's limits (adaptive output), with no segment
// between them; each is an end of its part, with a cap.
bool breaks_after(StrokeCurve c, uint k, uint hi) {
    return k + 1u < hi && PARAM(c.first_vertex + k) == PARAM(c.first_vertex + k + 1u);
}

vec2 left_normal(vec2 d) {
    return vec2(-d.y, d.x);
}

vec2 rotate(vec2 v, float angle) {
    float c = cos(angle);
    float s = sin(angle);
    return vec2(v.x * c - v.y * s, v.x * s + v.y * c);
}

// The direction in pixels of world direction `d` at world point `p` (the derivative of
// the projection); false behind the camera or where it vanishes.
bool project_direction(vec3 p, vec3 d, out vec2 dir) {
    dir = vec2(0.0);
    vec4 clip = STYLE.world_to_clip * vec4(p, 1.0);
    if (clip.w <= STYLE.near_w || clip.w <= 0.0) {
        return false;
    }
    vec4 dc = STYLE.world_to_clip * vec4(d, 0.0);
    vec2 v = (dc.xy * clip.w - clip.xy * dc.w) * STYLE.viewport;
    float len = length(v);
    if (!(len > 1e-30) || isinf(len)) {
        return false;
    }
    dir = v / len;
    return true;
}

// Whether local vertex k lies at one of the curve's corners (a binary search of its
// corner parameters: at most 32 steps).
bool at_corner(StrokeCurve c, uint k) {
    if ((c.flags & STROKE_CURVE_ALL_CORNERS) != 0u) {
        return true;
    }
    if (c.corner_count == 0u) {
        return false;
    }
    bool by_vertex = (c.flags & STROKE_CURVE_CORNER_VERTICES) != 0u;
    float t = by_vertex ? float(k) : PARAM(c.first_vertex + k);
    float eps = c.corner_eps;
    uint a = c.first_corner;
    uint b = c.first_corner + c.corner_count;
    for (uint i = 0u; i < 32u && a < b; i++) {
        uint mid = (a + b) / 2u;
        if (corners[mid] < t - eps) {
            a = mid + 1u;
        } else {
            b = mid;
        }
    }
    return a < c.first_corner + c.corner_count && corners[a] <= t + eps;
}

// Corners by vertex (STROKE_CURVE_CORNER_VERTICES: a path's joints, each the last vertex
// of a segment whose next vertex is the next segment's first): the joint at local vertex
// k (`here`) and the one at k - 1 (`before`: k starts the segment after it), as indices
// into corners, or NO_JOINT (one binary search: at most 32 steps). Joint i's tangents
// follow the list: corners[first_corner + corner_count + 4 (i - first_corner) ..] hold the
// world direction arriving at it, then the one leaving it (0 where unknown).
const uint NO_JOINT = 0xffffffffu;

void joints_near(StrokeCurve c, uint k, out uint here, out uint before) {
    here = NO_JOINT;
    before = NO_JOINT;
    uint a = c.first_corner;
    uint end = c.first_corner + c.corner_count;
    uint b = end;
    float from = float(k) - 1.0 - c.corner_eps;
    for (uint i = 0u; i < 32u && a < b; i++) {
        uint mid = (a + b) / 2u;
        if (corners[mid] < from) {
            a = mid + 1u;
        } else {
            b = mid;
        }
    }
    if (k > 0u && a < end && abs(corners[a] - float(k - 1u)) <= c.corner_eps) {
        before = a;
        a++;
    }
    if (a < end && abs(corners[a] - float(k)) <= c.corner_eps) {
        here = a;
    }
}

// Joint i's tangent (`leaving`, else arriving) at world point `at`, as a direction in
// pixels; false where it is unknown or vanishes.
bool joint_direction(StrokeCurve c, uint i, bool leaving, vec3 at, out vec2 dir) {
    uint w = c.first_corner + c.corner_count + 4u * (i - c.first_corner) + (leaving ? 2u : 0u);
    vec2 t = vec2(corners[w], corners[w + 1u]);
    dir = vec2(0.0);
    if (t.x == 0.0 && t.y == 0.0) {
        return false;
    }
    return project_direction(at, vec3(t, 0.0), dir);
}

// Output vertex j of the slot starting at output vertex `base`.
void put(uint base, uint j, vec2 px, uint paint, float depth) {
    vec2 ndc = px / STYLE.viewport * 2.0 - 1.0;
    uint w = (base + j) * 4u;
    geometry[w] = floatBitsToUint(ndc.x);
    geometry[w + 1u] = floatBitsToUint(ndc.y);
    geometry[w + 2u] = floatBitsToUint(depth);
    geometry[w + 3u] = paint;
}

// Direction of the first segment of at least MIN_LENGTH from local vertex k onwards
// (vertices below `hi`); false when there is none.
bool direction_after(StrokeCurve c, uint k, uint hi, out vec2 d) {
    d = vec2(0.0);
    vec2 a;
    if (!project(c.first_vertex + k, a)) {
        return false;
    }
    for (uint j = k; j + 1u < hi && j < k + MAX_SCAN; j++) {
        if (breaks_after(c, j, hi)) {
            return false;
        }
        vec2 b;
        if (!project(c.first_vertex + j + 1u, b)) {
            return false;
        }
        vec2 e = b - a;
        float len = length(e);
        if (len > MIN_LENGTH) {
            d = e / len;
            return true;
        }
    }
    return false;
}

// Direction of the last segment of at least MIN_LENGTH ending at local vertex k or before
// (vertices from `lo`); false when there is none.
bool direction_before(StrokeCurve c, uint k, uint lo, uint hi, out vec2 d) {
    d = vec2(0.0);
    vec2 b;
    if (!project(c.first_vertex + k, b)) {
        return false;
    }
    for (uint j = k; j > lo && j + MAX_SCAN > k; j--) {
        if (breaks_after(c, j - 1u, hi)) {
            return false;
        }
        vec2 a;
        if (!project(c.first_vertex + j - 1u, a)) {
            return false;
        }
        vec2 e = b - a;
        float len = length(e);
        if (len > MIN_LENGTH) {
            d = e / len;
            return true;
        }
    }
    return false;
}

// What the stroke needs to know about one vertex: its pixel position, the directions of
// the last segment into it and the first one out of it (of at least MIN_LENGTH), the
// lengths of its two adjacent segments, whether it is at one of the curve's corners (only
// asked with miter joins), whether it is smooth (an interior vertex whose two segments'
// outlines can simply meet at the mitre of their offsets: within SMOOTH_PX of a round
// join, or within the miter limit at a corner, and short enough not to fold the quads
// over, so that it needs no join triangles), where the quads meet at it (`offset`: the
// mitre of a smooth vertex, or square to the curve's tangent at its ends), and at the
// curve's ends its tangent in pixels (`end_dir`; at a closed curve's start also the
// tangent it arrives with, `seam_in`).
struct Vertex {
    vec2 p;
    bool ok;
    vec2 d_in;
    bool has_in;
    vec2 d_out;
    bool has_out;
    float len_in;
    float len_out;
    vec2 next;
    bool next_ok;
    bool corner;
    bool is_smooth;
    bool has_offset;
    vec2 offset;
    bool has_end_dir;
    vec2 end_dir;
    bool has_seam;
    vec2 seam_in;
};

// Largest distance, in pixels, of a mitre from the round join it stands for.
const float SMOOTH_PX = 0.1;

Vertex vertex_at(StrokeCurve c, uint k, uint hi, vec2 p, bool ok, vec2 d_in, bool has_in, float len_in) {
    Vertex v;
    v.p = p;
    v.ok = ok;
    v.d_in = d_in;
    v.has_in = has_in;
    v.len_in = len_in;
    v.d_out = vec2(0.0);
    v.has_out = false;
    v.len_out = 0.0;
    v.next = p;
    v.next_ok = false;
    v.corner = false;
    v.is_smooth = false;
    v.has_offset = false;
    v.offset = vec2(0.0);
    v.has_end_dir = false;
    v.end_dir = vec2(0.0);
    v.has_seam = false;
    v.seam_in = vec2(0.0);
    float h = STYLE.half_width;
    bool round_join = (STYLE.flags & STROKE_ROUND_JOIN) != 0u;
    if (ok && k == 0u && (c.flags & STROKE_CURVE_START_TANGENT) != 0u) {
        v.has_end_dir = project_direction(POSITION(c.first_vertex), c.start_tangent.xyz, v.end_dir);
        if ((c.flags & STROKE_CURVE_CLOSED) != 0u) {
            v.has_seam = project_direction(POSITION(c.first_vertex), c.end_tangent.xyz, v.seam_in);
        }
    } else if (ok && k > 0u && k + 1u == c.count && (c.flags & STROKE_CURVE_END_TANGENT) != 0u) {
        v.has_end_dir = project_direction(POSITION(c.first_vertex + k), c.end_tangent.xyz, v.end_dir);
        // The last quad ends square to the tangent (unless that would fold it over).
        if (v.has_end_dir && has_in && dot(v.end_dir, d_in) > 0.0) {
            v.has_offset = true;
            v.offset = h * left_normal(v.end_dir);
        }
    }
    if (!ok || k + 1u >= c.count || k + 1u >= hi || breaks_after(c, k, hi)) {
        return v;
    }
    bool by_vertex = (c.flags & STROKE_CURVE_CORNER_VERTICES) != 0u;
    uint here = NO_JOINT;
    uint before = NO_JOINT;
    if (by_vertex && !round_join) {
        joints_near(c, k, here, before);
    }
    v.corner = k > 0u && !round_join && (by_vertex ? here != NO_JOINT : at_corner(c, k));
    // A joint of two segments of a path: the next vertex is the same point, the next
    // segment's start, however its evaluation rounded; the join is between the segments'
    // tangents there.
    bool joint = by_vertex && v.corner;
    v.next_ok = project(c.first_vertex + k + 1u, v.next);
    if (!v.next_ok) {
        return v;
    }
    vec2 seg = v.next - p;
    v.len_out = joint ? 0.0 : length(seg);
    if (v.len_out > MIN_LENGTH) {
        v.d_out = seg / v.len_out;
        v.has_out = true;
    } else {
        v.has_out = direction_after(c, joint ? k + 1u : k, hi, v.d_out);
    }
    vec3 at = POSITION(c.first_vertex + k);
    vec2 t;
    if (joint) {
        // The last quad ends square to the arriving tangent (unless that would fold it).
        if (joint_direction(c, here, false, at, t) && (!has_in || dot(t, d_in) > 0.0)) {
            v.d_in = t;
            v.has_in = true;
            v.has_offset = true;
            v.offset = h * left_normal(t);
        }
        if (joint_direction(c, here, true, at, t) && (!v.has_out || dot(t, v.d_out) > 0.0)) {
            v.d_out = t;
            v.has_out = true;
        }
        // Tangents that agree (within SMOOTH_PX at the offset) need no join.
        float cr = v.d_in.x * v.d_out.y - v.d_in.y * v.d_out.x;
        v.is_smooth = v.has_in && v.has_out && dot(v.d_in, v.d_out) > 0.0
            && h * abs(cr) <= SMOOTH_PX;
    } else if (before != NO_JOINT && joint_direction(c, before, true, at, t)
               && v.has_out && dot(t, v.d_out) > 0.0) {
        // The first quad after a joint starts square to the leaving tangent; the joint
        // joined it to the segment before.
        v.d_in = t;
        v.has_in = true;
        v.has_offset = true;
        v.offset = h * left_normal(t);
        v.is_smooth = true;
    }
    if (k == 0u && v.has_end_dir && v.has_out && dot(v.end_dir, v.d_out) > 0.0) {
        v.has_offset = true;
        v.offset = h * left_normal(v.end_dir);
    }
    if (k == 0u || !has_in || !v.has_out || len_in <= MIN_LENGTH || v.len_out <= MIN_LENGTH) {
        return v;
    }
    float dt = dot(d_in, v.d_out);
    if (dt <= -0.9) {
        return v;
    }
    float cr = d_in.x * v.d_out.y - d_in.y * v.d_out.x;
    float tan_half = abs(cr) / (1.0 + dt);
    float inv_cos_half = sqrt(2.0 / (1.0 + dt));
    bool fits = h * tan_half <= 0.5 * min(len_in, v.len_out);
    bool close = v.corner
        ? inv_cos_half <= STYLE.miter_limit
        : h * (inv_cos_half - 1.0) <= SMOOTH_PX;
    if (fits && close) {
        v.is_smooth = true;
        v.has_offset = true;
        v.offset = h * (left_normal(d_in) + left_normal(v.d_out)) / (1.0 + dt);
    }
    return v;
}

void main() {
    uint item = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    if (item >= params.curve_count) {
        return;
    }
    StrokeCurve c = curves[params.first_curve + item];
#ifdef SHAPE_STROKES
    style = styles[c.order];
#endif
    uint begin = max(c.slot + c.run_begin, params.slot_begin);
    uint end = min(c.slot + c.run_end, params.slot_end);
    if (begin >= end) {
        return;
    }
    // Local vertices readable through the bound range.
    uint lo = max(c.first_vertex, params.vertex_base) - c.first_vertex;
    uint hi = min(c.first_vertex + c.count, params.vertex_end) - c.first_vertex;
    float h = STYLE.half_width;
    uint fan = STYLE.fan;
    uint per_slot = fan + 6u;
    bool round_join = (STYLE.flags & STROKE_ROUND_JOIN) != 0u;
    bool round_cap = (STYLE.flags & STROKE_ROUND_CAP) != 0u;
    bool square_cap = (STYLE.flags & STROKE_SQUARE_CAP) != 0u;
    bool closed = (c.flags & STROKE_CURVE_CLOSED) != 0u;
    float depth = float(c.order) * STYLE.depth_step;

    uint k0 = begin - c.slot;
    vec2 d_in;
    bool has_in = direction_before(c, k0, lo, hi, d_in);
    vec2 p0;
    bool ok0 = project(c.first_vertex + k0, p0);
    float len_in = 0.0;
    if (ok0 && k0 > lo && !breaks_after(c, k0 - 1u, hi)) {
        vec2 a;
        if (project(c.first_vertex + k0 - 1u, a)) {
            len_in = length(p0 - a);
        }
    }
    Vertex cur = vertex_at(c, k0, hi, p0, ok0, d_in, has_in, len_in);
    for (uint s = begin; s < end; s++) {
        uint k = s - c.slot;
        uint base = (s - params.slot_begin) * per_slot;
        // The next vertex, with the incoming direction it sees; after a break it starts a
        // part of its own.
        bool broken = breaks_after(c, k, hi);
        Vertex nxt;
        if (broken) {
            vec2 pn;
            bool okn = project(c.first_vertex + k + 1u, pn);
            nxt = vertex_at(c, k + 1u, hi, pn, okn, vec2(0.0), false, 0.0);
        } else {
            bool in_next = cur.has_out || cur.has_in;
            vec2 d_next = cur.has_out ? cur.d_out : cur.d_in;
            nxt = vertex_at(c, k + 1u, hi, cur.next, cur.next_ok, d_next, in_next && cur.ok,
                            cur.len_out);
        }
        if (!cur.ok) {
            // Behind the camera: the whole slot collapses.
            for (uint j = 0u; j < per_slot; j++) {
                put(base, j, vec2(-1e4), c.paint, depth);
            }
            cur = nxt;
            cur.has_in = false;
            continue;
        }
        vec2 p = cur.p;
        bool last = k + 1u >= c.count || broken;
        // The quad of the segment to the next vertex: its ends where the vertex says (a
        // smooth vertex's mitre, a curve end's tangent), else square to the segment.
        if (cur.next_ok && cur.len_out > MIN_LENGTH) {
            vec2 n = left_normal(cur.d_out) * h;
            vec2 o0 = cur.has_offset ? cur.offset : n;
            vec2 o1 = nxt.has_offset ? nxt.offset : n;
            put(base, 0u, p + o0, c.paint, depth);
            put(base, 1u, p - o0, c.paint, depth);
            put(base, 2u, cur.next + o1, c.paint, depth);
            put(base, 3u, cur.next - o1, c.paint, depth);
        } else {
            for (uint j = 0u; j < 4u; j++) {
                put(base, j, p, c.paint, depth);
            }
        }
        put(base, 4u, p, c.paint, depth);

        // Join or cap.
        vec2 di = cur.d_in;
        vec2 dout = cur.d_out;
        if (!cur.has_in && !cur.has_out) {
            di = vec2(1.0, 0.0);
            dout = di;
        } else if (!cur.has_in) {
            di = dout;
        } else if (!cur.has_out) {
            dout = di;
        }
        bool first = k == 0u || (k > lo && breaks_after(c, k - 1u, hi));
        // The curve's own ends: caps square to its tangents; a closed curve is joined at
        // its start, by the tangents it arrives and leaves with, and has nothing at its end.
        if (k == 0u && cur.has_end_dir) {
            dout = cur.end_dir;
        } else if (k > 0u && k + 1u == c.count && cur.has_end_dir) {
            di = cur.end_dir;
        }
        bool joined = !first && !last;
        bool corner = cur.corner;
        bool collapse = cur.is_smooth || (closed && k > 0u && k + 1u == c.count && cur.has_end_dir);
        if (closed && k == 0u && cur.has_end_dir && cur.has_seam) {
            di = cur.seam_in;
            float cr = di.x * dout.y - di.y * dout.x;
            // A seam whose two offsets meet within SMOOTH_PX needs no join.
            collapse = dot(di, dout) > 0.0 && h * abs(cr) <= SMOOTH_PX;
            joined = true;
            corner = true;
        }
        if (collapse) {
            for (uint j = 0u; j <= fan; j++) {
                put(base, 5u + j, p, c.paint, depth);
            }
        } else if (!joined) {
            // Caps: a half circle behind the first vertex, ahead of the last one (a single
            // vertex gets only the first; the tessellator and the overlay give polylines
            // at least two vertices); a square cap is the half square (n, n + d, d - n,
            // -n, so its fan has at least 3 triangles), a butt cap nothing.
            vec2 d = first ? -dout : di;
            vec2 n = first ? left_normal(dout) : left_normal(di);
            for (uint j = 0u; j <= fan; j++) {
                float phi = PI * float(j) / float(fan);
                vec2 a = p;
                if (round_cap) {
                    a = p + h * (cos(phi) * n + sin(phi) * d);
                } else if (square_cap) {
                    vec2 corner = j == 0u ? n : (j == 1u ? n + d : (j == 2u ? d - n : -n));
                    a = p + h * corner;
                }
                put(base, 5u + j, a, c.paint, depth);
            }
        } else {
            float cr = di.x * dout.y - di.y * dout.x;
            float dt = dot(di, dout);
            // Outer side: opposite the turn.
            float side = cr > 0.0 ? -1.0 : 1.0;
            vec2 a0 = side * left_normal(di);
            vec2 a1 = side * left_normal(dout);
            float theta = atan(abs(cr), dt);
            if (round_join || !corner) {
                float turn = cr > 0.0 ? theta : -theta;
                for (uint j = 0u; j <= fan; j++) {
                    put(base, 5u + j, p + h * rotate(a0, turn * float(j) / float(fan)), c.paint, depth);
                }
            } else {
                float cos_half = sqrt(max(0.5 * (1.0 + dt), 0.0));
                vec2 tip;
                if (cos_half * STYLE.miter_limit >= 1.0 && cos_half > 1e-4) {
                    tip = p + h * normalize(a0 + a1) / cos_half;
                } else {
                    // Bevel.
                    tip = p + h * 0.5 * (a0 + a1);
                }
                put(base, 5u, p + h * a0, c.paint, depth);
                put(base, 6u, tip, c.paint, depth);
                for (uint j = 2u; j <= fan; j++) {
                    put(base, 5u + j, p + h * a1, c.paint, depth);
                }
            }
        }
        cur = nxt;
    }
}
