//! The CPU counterpart of `shaders/stroke_expand.comp`, line for line: the same inputs (the
//! bound window of positions, the stroke records, a dispatch's [`StrokeParams`]), the same
//! f32 arithmetic in the same order, the same slots written. It lives with the renderer
//! because its interface does ([`super::interface`]).
//!
//! Unlike the tessellation kernels, whose counterparts agree bit for bit, the expansion
//! uses `sin`, `cos`, `atan`, `normalize` and `length`, which the GLSL specification lets a
//! device compute to within a few ulps (and lavapipe contracts products into fused
//! multiply-adds): the check (`tests` below) allows a hundredth of a pixel.

use super::interface::{
    DrawVertex, STROKE_CURVE_ALL_CORNERS, STROKE_CURVE_CLOSED, STROKE_CURVE_CORNER_VERTICES,
    STROKE_CURVE_END_TANGENT, STROKE_CURVE_START_TANGENT, STROKE_ROUND_CAP, STROKE_ROUND_JOIN,
    STROKE_SQUARE_CAP, StrokeCurve, StrokeParams, slot_vertices,
};

const PI: f32 = std::f32::consts::PI;
/// Segments shorter than this (pixels) have no direction.
const MIN_LENGTH: f32 = 1e-4;
/// Longest run of coincident vertices searched through for a direction.
const MAX_SCAN: u32 = 16;
/// Largest distance, in pixels, of a mitre from the round join it stands for.
const SMOOTH_PX: f32 = 0.1;

type Vec2 = [f32; 2];

fn add(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] + b[0], a[1] + b[1]]
}

fn sub(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] - b[0], a[1] - b[1]]
}

fn scale(a: Vec2, s: f32) -> Vec2 {
    [a[0] * s, a[1] * s]
}

fn dot(a: Vec2, b: Vec2) -> f32 {
    a[0] * b[0] + a[1] * b[1]
}

fn length(a: Vec2) -> f32 {
    dot(a, a).sqrt()
}

fn neg(a: Vec2) -> Vec2 {
    [-a[0], -a[1]]
}

fn left_normal(d: Vec2) -> Vec2 {
    [-d[1], d[0]]
}

fn rotate(v: Vec2, angle: f32) -> Vec2 {
    let (s, c) = angle.sin_cos();
    [v[0] * c - v[1] * s, v[0] * s + v[1] * c]
}

/// One dispatch's inputs, as the kernel binds them.
struct Kernel<'a> {
    params: &'a StrokeParams,
    /// The bound window: element 0 is vertex `params.vertex_base`.
    positions: &'a [[f32; 4]],
    /// The corner parameters of every curve.
    corners: &'a [f32],
}

/// What the stroke needs to know about one vertex (the shader's `Vertex`).
#[derive(Clone, Copy)]
struct Vertex {
    p: Vec2,
    ok: bool,
    d_in: Vec2,
    has_in: bool,
    d_out: Vec2,
    has_out: bool,
    // The shader's `len_in` is written and never read; it is left out here.
    len_out: f32,
    next: Vec2,
    next_ok: bool,
    corner: bool,
    is_smooth: bool,
    has_offset: bool,
    offset: Vec2,
    has_end_dir: bool,
    end_dir: Vec2,
    has_seam: bool,
    seam_in: Vec2,
}

impl Kernel<'_> {
    /// The projected vertex `v` in pixels; `None` behind the camera.
    fn project(&self, v: u32) -> Option<Vec2> {
        let q = self.positions[(v - self.params.vertex_base) as usize];
        let m = &self.params.world_to_clip;
        let row = |i: usize| m[0][i] * q[0] + m[1][i] * q[1] + m[2][i] * q[2] + m[3][i];
        let clip = [row(0), row(1), row(2), row(3)];
        if clip[3] <= self.params.near_w || clip[3] <= 0.0 {
            return None;
        }
        let vp = self.params.viewport;
        Some([
            (clip[0] / clip[3] * 0.5 + 0.5) * vp[0],
            (clip[1] / clip[3] * 0.5 + 0.5) * vp[1],
        ])
    }

    /// Whether the polyline breaks between local vertices `k` and `k + 1` (both below
    /// `hi`): two vertices at one parameter are a jump's limits (the shader's
    /// `breaks_after`).
    fn breaks_after(&self, c: &StrokeCurve, k: u32, hi: u32) -> bool {
        let param =
            |v: u32| self.positions[(c.first_vertex + v - self.params.vertex_base) as usize][3];
        k + 1 < hi && param(k) == param(k + 1)
    }

    /// The direction in pixels of world direction `d` at world point `p` (the shader's
    /// `project_direction`); `None` behind the camera or where it vanishes.
    fn project_direction(&self, p: [f32; 4], d: [f32; 4]) -> Option<Vec2> {
        let m = &self.params.world_to_clip;
        let row = |i: usize| m[0][i] * p[0] + m[1][i] * p[1] + m[2][i] * p[2] + m[3][i];
        let clip = [row(0), row(1), row(2), row(3)];
        if clip[3] <= self.params.near_w || clip[3] <= 0.0 {
            return None;
        }
        let drow = |i: usize| m[0][i] * d[0] + m[1][i] * d[1] + m[2][i] * d[2];
        let dc = [drow(0), drow(1), drow(2), drow(3)];
        let vp = self.params.viewport;
        let v = [
            (dc[0] * clip[3] - clip[0] * dc[3]) * vp[0],
            (dc[1] * clip[3] - clip[1] * dc[3]) * vp[1],
        ];
        let len = length(v);
        if len.is_nan() || len <= 1e-30 || len.is_infinite() {
            return None;
        }
        Some([v[0] / len, v[1] / len])
    }

    /// Corners by vertex: the joints at local vertex `k` and at `k - 1`, as indices into
    /// the corners (the shader's `joints_near`, the same binary search).
    fn joints_near(&self, c: &StrokeCurve, k: u32) -> (Option<u32>, Option<u32>) {
        let (mut here, mut before) = (None, None);
        let end = c.first_corner + c.corner_count;
        let (mut a, mut b) = (c.first_corner, end);
        let from = k as f32 - 1.0 - c.corner_eps;
        let mut i = 0;
        while i < 32 && a < b {
            let mid = (a + b) / 2;
            if self.corners[mid as usize] < from {
                a = mid + 1;
            } else {
                b = mid;
            }
            i += 1;
        }
        if k > 0 && a < end && (self.corners[a as usize] - (k - 1) as f32).abs() <= c.corner_eps {
            before = Some(a);
            a += 1;
        }
        if a < end && (self.corners[a as usize] - k as f32).abs() <= c.corner_eps {
            here = Some(a);
        }
        (here, before)
    }

    /// Joint `i`'s leaving (else arriving) tangent at world point `at`, in pixels (the
    /// shader's `joint_direction`).
    fn joint_direction(
        &self,
        c: &StrokeCurve,
        i: u32,
        leaving: bool,
        at: [f32; 4],
    ) -> Option<Vec2> {
        let w = (c.first_corner + c.corner_count + 4 * (i - c.first_corner) + 2 * leaving as u32)
            as usize;
        let t = [self.corners[w], self.corners[w + 1]];
        if t == [0.0, 0.0] {
            return None;
        }
        self.project_direction(at, [t[0], t[1], 0.0, 0.0])
    }

    /// The world position of local vertex `k` of `c`.
    fn position(&self, c: &StrokeCurve, k: u32) -> [f32; 4] {
        self.positions[(c.first_vertex + k - self.params.vertex_base) as usize]
    }

    /// Whether local vertex `k` lies at one of the curve's corners (the shader's
    /// `at_corner`, the same binary search).
    fn at_corner(&self, c: &StrokeCurve, k: u32) -> bool {
        if c.flags & STROKE_CURVE_ALL_CORNERS != 0 {
            return true;
        }
        if c.corner_count == 0 {
            return false;
        }
        let by_vertex = c.flags & STROKE_CURVE_CORNER_VERTICES != 0;
        let t = if by_vertex {
            k as f32
        } else {
            self.position(c, k)[3]
        };
        let eps = c.corner_eps;
        let (mut a, mut b) = (c.first_corner, c.first_corner + c.corner_count);
        let mut i = 0;
        while i < 32 && a < b {
            let mid = (a + b) / 2;
            if self.corners[mid as usize] < t - eps {
                a = mid + 1;
            } else {
                b = mid;
            }
            i += 1;
        }
        a < c.first_corner + c.corner_count && self.corners[a as usize] <= t + eps
    }

    /// Output vertex `j` of the slot starting at output vertex `base`.
    fn put(&self, out: &mut [DrawVertex], base: u32, j: u32, px: Vec2, paint: u32, depth: f32) {
        let vp = self.params.viewport;
        out[(base + j) as usize] = DrawVertex {
            ndc: [px[0] / vp[0] * 2.0 - 1.0, px[1] / vp[1] * 2.0 - 1.0],
            depth,
            paint,
        };
    }

    /// Direction of the first segment of at least [`MIN_LENGTH`] from local vertex `k`
    /// onwards (vertices below `hi`).
    fn direction_after(&self, c: &StrokeCurve, k: u32, hi: u32) -> Option<Vec2> {
        let a = self.project(c.first_vertex + k)?;
        let mut j = k;
        while j + 1 < hi && j < k + MAX_SCAN {
            if self.breaks_after(c, j, hi) {
                return None;
            }
            let b = self.project(c.first_vertex + j + 1)?;
            let e = sub(b, a);
            let len = length(e);
            if len > MIN_LENGTH {
                return Some([e[0] / len, e[1] / len]);
            }
            j += 1;
        }
        None
    }

    /// Direction of the last segment of at least [`MIN_LENGTH`] ending at local vertex
    /// `k` or before (vertices from `lo`).
    fn direction_before(&self, c: &StrokeCurve, k: u32, lo: u32, hi: u32) -> Option<Vec2> {
        let b = self.project(c.first_vertex + k)?;
        let mut j = k;
        while j > lo && j + MAX_SCAN > k {
            if self.breaks_after(c, j - 1, hi) {
                return None;
            }
            let a = self.project(c.first_vertex + j - 1)?;
            let e = sub(b, a);
            let len = length(e);
            if len > MIN_LENGTH {
                return Some([e[0] / len, e[1] / len]);
            }
            j -= 1;
        }
        None
    }

    #[allow(clippy::too_many_arguments)]
    fn vertex_at(
        &self,
        c: &StrokeCurve,
        k: u32,
        hi: u32,
        p: Vec2,
        ok: bool,
        d_in: Vec2,
        has_in: bool,
        len_in: f32,
    ) -> Vertex {
        let mut v = Vertex {
            p,
            ok,
            d_in,
            has_in,
            d_out: [0.0; 2],
            has_out: false,
            len_out: 0.0,
            next: p,
            next_ok: false,
            corner: false,
            is_smooth: false,
            has_offset: false,
            offset: [0.0; 2],
            has_end_dir: false,
            end_dir: [0.0; 2],
            has_seam: false,
            seam_in: [0.0; 2],
        };
        let h = self.params.half_width;
        let round_join = self.params.flags & STROKE_ROUND_JOIN != 0;
        if ok && k == 0 && c.flags & STROKE_CURVE_START_TANGENT != 0 {
            let at = self.position(c, 0);
            let dir = self.project_direction(at, c.start_tangent);
            v.has_end_dir = dir.is_some();
            v.end_dir = dir.unwrap_or([0.0; 2]);
            if c.flags & STROKE_CURVE_CLOSED != 0 {
                let seam = self.project_direction(at, c.end_tangent);
                v.has_seam = seam.is_some();
                v.seam_in = seam.unwrap_or([0.0; 2]);
            }
        } else if ok && k > 0 && k + 1 == c.count && c.flags & STROKE_CURVE_END_TANGENT != 0 {
            let dir = self.project_direction(self.position(c, k), c.end_tangent);
            v.has_end_dir = dir.is_some();
            v.end_dir = dir.unwrap_or([0.0; 2]);
            if v.has_end_dir && has_in && dot(v.end_dir, d_in) > 0.0 {
                v.has_offset = true;
                v.offset = scale(left_normal(v.end_dir), h);
            }
        }
        if !ok || k + 1 >= c.count || k + 1 >= hi || self.breaks_after(c, k, hi) {
            return v;
        }
        let by_vertex = c.flags & STROKE_CURVE_CORNER_VERTICES != 0;
        let (here, before) = if by_vertex && !round_join {
            self.joints_near(c, k)
        } else {
            (None, None)
        };
        v.corner = k > 0
            && !round_join
            && if by_vertex {
                here.is_some()
            } else {
                self.at_corner(c, k)
            };
        // A joint of two path segments: the next vertex is the next segment's start.
        let joint = by_vertex && v.corner;
        match self.project(c.first_vertex + k + 1) {
            Some(next) => {
                v.next = next;
                v.next_ok = true;
            }
            None => {
                // The shader's `project` leaves (0, 0) behind the camera.
                v.next = [0.0; 2];
                return v;
            }
        }
        let seg = sub(v.next, p);
        v.len_out = if joint { 0.0 } else { length(seg) };
        if v.len_out > MIN_LENGTH {
            v.d_out = [seg[0] / v.len_out, seg[1] / v.len_out];
            v.has_out = true;
        } else {
            let after = self.direction_after(c, if joint { k + 1 } else { k }, hi);
            v.has_out = after.is_some();
            v.d_out = after.unwrap_or([0.0; 2]);
        }
        let at = self.position(c, k);
        if let Some(i) = here.filter(|_| joint) {
            // The last quad ends square to the arriving tangent (unless that would fold it).
            if let Some(t) = self.joint_direction(c, i, false, at)
                && (!has_in || dot(t, d_in) > 0.0)
            {
                v.d_in = t;
                v.has_in = true;
                v.has_offset = true;
                v.offset = scale(left_normal(t), h);
            }
            if let Some(t) = self.joint_direction(c, i, true, at)
                && (!v.has_out || dot(t, v.d_out) > 0.0)
            {
                v.d_out = t;
                v.has_out = true;
            }
            // Tangents that agree (within SMOOTH_PX at the offset) need no join.
            let cr = v.d_in[0] * v.d_out[1] - v.d_in[1] * v.d_out[0];
            v.is_smooth =
                v.has_in && v.has_out && dot(v.d_in, v.d_out) > 0.0 && h * cr.abs() <= SMOOTH_PX;
        } else if let Some(t) = before.and_then(|i| self.joint_direction(c, i, true, at))
            && v.has_out
            && dot(t, v.d_out) > 0.0
        {
            // The first quad after a joint starts square to the leaving tangent; the joint
            // joined it to the segment before.
            v.d_in = t;
            v.has_in = true;
            v.has_offset = true;
            v.offset = scale(left_normal(t), h);
            v.is_smooth = true;
        }
        if k == 0 && v.has_end_dir && v.has_out && dot(v.end_dir, v.d_out) > 0.0 {
            v.has_offset = true;
            v.offset = scale(left_normal(v.end_dir), h);
        }
        if k == 0 || !has_in || !v.has_out || len_in <= MIN_LENGTH || v.len_out <= MIN_LENGTH {
            return v;
        }
        let dt = dot(d_in, v.d_out);
        if dt <= -0.9 {
            return v;
        }
        let cr = d_in[0] * v.d_out[1] - d_in[1] * v.d_out[0];
        let tan_half = cr.abs() / (1.0 + dt);
        let inv_cos_half = (2.0 / (1.0 + dt)).sqrt();
        let fits = h * tan_half <= 0.5 * len_in.min(v.len_out);
        let close = if v.corner {
            inv_cos_half <= self.params.miter_limit
        } else {
            h * (inv_cos_half - 1.0) <= SMOOTH_PX
        };
        if fits && close {
            v.is_smooth = true;
            v.has_offset = true;
            let sum = add(left_normal(d_in), left_normal(v.d_out));
            v.offset = [h * sum[0] / (1.0 + dt), h * sum[1] / (1.0 + dt)];
        }
        v
    }

    /// Invocation `item` of the dispatch (the shader's `main`).
    fn run(&self, curves: &[StrokeCurve], item: u32, out: &mut [DrawVertex]) {
        let params = self.params;
        if item >= params.curve_count {
            return;
        }
        let c = &curves[(params.first_curve + item) as usize];
        let begin = (c.slot + c.run_begin).max(params.slot_begin);
        let end = (c.slot + c.run_end).min(params.slot_end);
        if begin >= end {
            return;
        }
        let lo = c.first_vertex.max(params.vertex_base) - c.first_vertex;
        let hi = (c.first_vertex + c.count).min(params.vertex_end) - c.first_vertex;
        let h = params.half_width;
        let fan = params.fan;
        let per_slot = slot_vertices(fan);
        let round_join = params.flags & STROKE_ROUND_JOIN != 0;
        let round_cap = params.flags & STROKE_ROUND_CAP != 0;
        let square_cap = params.flags & STROKE_SQUARE_CAP != 0;
        let closed = c.flags & STROKE_CURVE_CLOSED != 0;
        let depth = c.order as f32 * params.depth_step;

        let k0 = begin - c.slot;
        let before = self.direction_before(c, k0, lo, hi);
        let (has_in, d_in) = (before.is_some(), before.unwrap_or([0.0; 2]));
        let first = self.project(c.first_vertex + k0);
        let (ok0, p0) = (first.is_some(), first.unwrap_or([0.0; 2]));
        let mut len_in = 0.0;
        if ok0
            && k0 > lo
            && !self.breaks_after(c, k0 - 1, hi)
            && let Some(a) = self.project(c.first_vertex + k0 - 1)
        {
            len_in = length(sub(p0, a));
        }
        let mut cur = self.vertex_at(c, k0, hi, p0, ok0, d_in, has_in, len_in);
        let paint = c.paint;
        for s in begin..end {
            let k = s - c.slot;
            let base = (s - params.slot_begin) * per_slot;
            // After a break the next vertex starts a part of its own.
            let broken = self.breaks_after(c, k, hi);
            let nxt = if broken {
                let pn = self.project(c.first_vertex + k + 1);
                let (okn, pn) = (pn.is_some(), pn.unwrap_or([0.0; 2]));
                self.vertex_at(c, k + 1, hi, pn, okn, [0.0; 2], false, 0.0)
            } else {
                let in_next = cur.has_out || cur.has_in;
                let d_next = if cur.has_out { cur.d_out } else { cur.d_in };
                self.vertex_at(
                    c,
                    k + 1,
                    hi,
                    cur.next,
                    cur.next_ok,
                    d_next,
                    in_next && cur.ok,
                    cur.len_out,
                )
            };
            let put =
                |out: &mut [DrawVertex], j: u32, px: Vec2| self.put(out, base, j, px, paint, depth);
            if !cur.ok {
                for j in 0..per_slot {
                    put(out, j, [-1e4, -1e4]);
                }
                cur = nxt;
                cur.has_in = false;
                continue;
            }
            let p = cur.p;
            let last = k + 1 >= c.count || broken;
            if cur.next_ok && cur.len_out > MIN_LENGTH {
                let n = scale(left_normal(cur.d_out), h);
                let o0 = if cur.has_offset { cur.offset } else { n };
                let o1 = if nxt.has_offset { nxt.offset } else { n };
                put(out, 0, add(p, o0));
                put(out, 1, sub(p, o0));
                put(out, 2, add(cur.next, o1));
                put(out, 3, sub(cur.next, o1));
            } else {
                for j in 0..4 {
                    put(out, j, p);
                }
            }
            put(out, 4, p);

            let (mut di, mut dout) = (cur.d_in, cur.d_out);
            if !cur.has_in && !cur.has_out {
                di = [1.0, 0.0];
                dout = di;
            } else if !cur.has_in {
                di = dout;
            } else if !cur.has_out {
                dout = di;
            }
            let first = k == 0 || (k > lo && self.breaks_after(c, k - 1, hi));
            if k == 0 && cur.has_end_dir {
                dout = cur.end_dir;
            } else if k > 0 && k + 1 == c.count && cur.has_end_dir {
                di = cur.end_dir;
            }
            let mut joined = !first && !last;
            let mut corner = cur.corner;
            let mut collapse =
                cur.is_smooth || (closed && k > 0 && k + 1 == c.count && cur.has_end_dir);
            if closed && k == 0 && cur.has_end_dir && cur.has_seam {
                di = cur.seam_in;
                let cr = di[0] * dout[1] - di[1] * dout[0];
                collapse = dot(di, dout) > 0.0 && h * cr.abs() <= SMOOTH_PX;
                joined = true;
                corner = true;
            }
            if collapse {
                for j in 0..=fan {
                    put(out, 5 + j, p);
                }
            } else if !joined {
                let d = if first { neg(dout) } else { di };
                let n = if first {
                    left_normal(dout)
                } else {
                    left_normal(di)
                };
                for j in 0..=fan {
                    let phi = PI * j as f32 / fan as f32;
                    let a = if round_cap {
                        let (sin, cos) = phi.sin_cos();
                        add(p, scale(add(scale(n, cos), scale(d, sin)), h))
                    } else if square_cap {
                        let corner = match j {
                            0 => n,
                            1 => add(n, d),
                            2 => sub(d, n),
                            _ => neg(n),
                        };
                        add(p, scale(corner, h))
                    } else {
                        p
                    };
                    put(out, 5 + j, a);
                }
            } else {
                let cr = di[0] * dout[1] - di[1] * dout[0];
                let dt = dot(di, dout);
                let side = if cr > 0.0 { -1.0 } else { 1.0 };
                let a0 = scale(left_normal(di), side);
                let a1 = scale(left_normal(dout), side);
                let theta = cr.abs().atan2(dt);
                if round_join || !corner {
                    let turn = if cr > 0.0 { theta } else { -theta };
                    for j in 0..=fan {
                        let r = rotate(a0, turn * j as f32 / fan as f32);
                        put(out, 5 + j, add(p, scale(r, h)));
                    }
                } else {
                    let cos_half = (0.5 * (1.0 + dt)).max(0.0).sqrt();
                    let tip = if cos_half * params.miter_limit >= 1.0 && cos_half > 1e-4 {
                        let m = add(a0, a1);
                        let unit = scale(m, 1.0 / length(m));
                        let reach = scale(unit, h);
                        add(p, [reach[0] / cos_half, reach[1] / cos_half])
                    } else {
                        // Bevel.
                        add(p, scale(add(a0, a1), h * 0.5))
                    };
                    put(out, 5, add(p, scale(a0, h)));
                    put(out, 6, tip);
                    for j in 2..=fan {
                        put(out, 5 + j, add(p, scale(a1, h)));
                    }
                }
            }
            cur = nxt;
        }
    }
}

/// Runs every invocation of one stroke-expansion dispatch: `positions` is the bound
/// window (element 0 is vertex `params.vertex_base`), `curves` the whole records buffer,
/// `geometry` the chunk's slots (`slot_vertices(params.fan)` vertices per slot from
/// `params.slot_begin`), `corners` the corner parameters of every curve. Slots no record
/// covers are left as they are.
pub fn expand_dispatch(
    params: &StrokeParams,
    positions: &[[f32; 4]],
    curves: &[StrokeCurve],
    corners: &[f32],
    geometry: &mut [DrawVertex],
) {
    let kernel = Kernel {
        params,
        positions,
        corners,
    };
    for item in 0..params.curve_count {
        kernel.run(curves, item, geometry);
    }
}

/// Runs every invocation of one dispatch of the shapes' variant
/// (`stroke_expand_shapes_f32`): as [`expand_dispatch`], but each record takes its
/// style (map, width, joins, caps, fan, depth) from `styles` at its `order`, the ranges
/// (records, slots, vertices) from `params`; `geometry` holds the output from slot 0.
pub fn expand_shape_dispatch(
    params: &StrokeParams,
    styles: &[StrokeParams],
    positions: &[[f32; 4]],
    curves: &[StrokeCurve],
    corners: &[f32],
    geometry: &mut [DrawVertex],
) {
    for item in 0..params.curve_count {
        let c = &curves[(params.first_curve + item) as usize];
        let style = StrokeParams {
            first_curve: params.first_curve,
            curve_count: params.curve_count,
            slot_begin: params.slot_begin,
            slot_end: params.slot_end,
            vertex_base: params.vertex_base,
            vertex_end: params.vertex_end,
            ..styles[c.order as usize]
        };
        let kernel = Kernel {
            params: &style,
            positions,
            corners,
        };
        kernel.run(curves, item, geometry);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::{ContextOptions, GpuContext};
    use crate::render::Renderer;
    use crate::render::framing::Projection;
    use crate::render::options::{Camera, Cap, Join, RenderOptions, ResolvedStyle, Rgba, ViewRect};
    use crate::render::outline::CurveOutline;
    use crate::render::overlay::Overlay;
    use crate::render::plan::{FrameLimits, VertexCounts, plan_frame};
    use crate::render::record::{FrameView, stroke_params};
    use glam::DVec3;
    use std::sync::Arc;

    /// Largest distance in pixels between the device's and the counterpart's vertices.
    const PIXEL_TOLERANCE: f32 = 0.01;

    /// Polylines that reach every branch of the kernel: a smooth wave (smooth vertices),
    /// a zigzag (miter and bevel joins), a polyline with coincident vertices and a
    /// reversal, a single segment, a long spiral cut into several runs, and a polygon
    /// whose turns sit near the smoothness threshold of wide round joins.
    fn polylines_2d() -> Vec<Vec<DVec3>> {
        let wave = (0..300)
            .map(|i| {
                let t = i as f64 / 299.0;
                DVec3::new(t * 10.0, 1.0 + 0.5 * (t * 20.0).sin(), 0.0)
            })
            .collect();
        let zigzag = (0..24)
            .map(|i| {
                let x = 0.5 + i as f64 * 0.4;
                let y = 3.0
                    + if i % 2 == 0 {
                        0.0
                    } else {
                        0.3 + 0.05 * i as f64
                    };
                DVec3::new(x, y, 0.0)
            })
            .collect();
        let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let degenerate = vec![
            p(1.0, 5.0),
            p(1.0, 5.0),
            p(2.0, 5.0),
            p(2.0, 5.0),
            p(2.0, 5.0),
            p(3.0, 5.5),
            p(2.0, 5.0),
            p(4.0, 5.0),
            p(4.0, 5.0),
        ];
        let segment = vec![p(6.0, 5.0), p(8.0, 6.0)];
        let spiral = (0..5000)
            .map(|i| {
                let t = i as f64 / 4999.0 * 40.0;
                let r = 0.2 + t * 0.04;
                DVec3::new(7.0 + r * t.cos(), 7.5 + r * t.sin(), 0.0)
            })
            .collect();
        // Turns of 15°: a round join of a wide stroke is there 0.13 px from its mitre.
        let polygon = (0..=24)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 24.0;
                p(10.0 + 1.5 * a.cos(), 2.5 + 1.5 * a.sin())
            })
            .collect();
        vec![wave, zigzag, degenerate, segment, spiral, polygon]
    }

    /// What the curves behind `polylines_2d` would tell the stroke: end tangents a little
    /// off the end chords, corners at some vertices (the zigzag's odd ones, two of the
    /// spiral's, which sit between jumps) and a parameter that no vertex has, and a closed
    /// polygon whose seam is a corner of 15°.
    fn outlines_2d() -> Vec<CurveOutline> {
        let d = |x: f64, y: f64| Some(DVec3::new(x, y, 0.0).normalize());
        vec![
            CurveOutline {
                start_tangent: d(1.0, 1.0),
                end_tangent: d(10.0, 10.0 * 20f64.cos()),
                ..Default::default()
            },
            CurveOutline {
                start_tangent: d(0.4, 0.45),
                end_tangent: d(0.4, -0.9),
                corners: (1..24).step_by(2).map(f64::from).chain([30.5]).collect(),
                domain: (0.0, 23.0),
                ..Default::default()
            },
            CurveOutline::default(),
            CurveOutline {
                start_tangent: d(1.0, 0.3),
                end_tangent: d(1.0, 0.7),
                ..Default::default()
            },
            CurveOutline {
                corners: vec![100.0, 2400.0, 2400.25],
                ..Default::default()
            },
            CurveOutline {
                start_tangent: d(0.0, 1.0),
                end_tangent: d(-0.26, 0.97),
                closed: true,
                corners: vec![6.0],
                domain: (0.0, 24.0),
            },
        ]
    }

    fn style(width: f32) -> ResolvedStyle {
        let color = Rgba::rgb(10, 20, 30);
        ResolvedStyle {
            color,
            control_color: color,
            point_color: color,
            show_control: false,
            show_hull: false,
            width,
        }
    }

    /// Long test lines break every this many vertices.
    const JUMP_EVERY: usize = 37;

    /// Plans a frame of `lines` with `widths`, runs every stroke chunk's dispatch on the
    /// device and on the counterpart, and returns how many slot vertices were compared.
    #[allow(clippy::too_many_arguments)]
    fn compare(
        renderer: &mut Renderer,
        lines: &[Vec<DVec3>],
        outlines: &[CurveOutline],
        widths: &[f32],
        proj: &Projection,
        options: &RenderOptions,
        limits: &FrameLimits,
    ) -> usize {
        let mut positions: Vec<[f32; 4]> = Vec::new();
        let (mut first, mut count) = (Vec::new(), Vec::new());
        for line in lines {
            first.push(positions.len() as u32);
            count.push(line.len() as u32);
            // Parameters increase, but across a break (the limits of a jump, which
            // adaptive tessellation writes at one parameter): every JUMP_EVERY vertices of
            // the lines that are long enough.
            let mut t = 0.0f32;
            for (i, p) in line.iter().enumerate() {
                if i > 0 && !(line.len() > 2 * JUMP_EVERY && i % JUMP_EVERY == 0) {
                    t += 1.0;
                }
                positions.push([p.x as f32, p.y as f32, p.z as f32, t]);
            }
        }
        let styles: Vec<ResolvedStyle> = widths.iter().map(|&w| style(w)).collect();
        let verts = VertexCounts {
            first: &first,
            count: &count,
            total: positions.len() as u64,
            outlines,
        };
        let plan = plan_frame(&verts, &Overlay::default(), &styles, proj, options, limits)
            .expect("a frame plan");
        assert!(!plan.chunks.is_empty());
        let view = FrameView {
            world_to_clip: proj.matrix_f32(),
            viewport: [options.width as f32, options.height as f32],
            near_w: proj.near_w as f32,
            miter_limit: options.miter_limit,
            background: [0.0; 4],
        };
        let mut compared = 0;
        for id in 0..plan.chunks.len() {
            let params = stroke_params(&plan, id, &view);
            let window = &positions[params.vertex_base as usize..params.vertex_end as usize];
            let device = renderer
                .expand_strokes(&params, window, &plan.records, &plan.corners)
                .expect("the kernel runs");
            let mut cpu = vec![DrawVertex::default(); device.len()];
            expand_dispatch(&params, window, &plan.records, &plan.corners, &mut cpu);
            for (i, (g, c)) in device.iter().zip(&cpu).enumerate() {
                let dx = (g.ndc[0] - c.ndc[0]).abs() * 0.5 * view.viewport[0];
                let dy = (g.ndc[1] - c.ndc[1]).abs() * 0.5 * view.viewport[1];
                assert!(
                    g.paint == c.paint && g.depth == c.depth && dx.max(dy) <= PIXEL_TOLERANCE,
                    "chunk {id}, slot vertex {i}: device {g:?}, counterpart {c:?} \
                     ({dx} px, {dy} px)"
                );
            }
            compared += device.len();
        }
        compared
    }

    /// The kernel and its counterpart write the same slots, to a hundredth of a pixel,
    /// for every join and cap, thin and wide strokes, small storage ranges (vertex
    /// windows not starting at 0) and a 3D camera with vertices behind it.
    #[test]
    fn kernel_matches_its_counterpart() {
        let ctx = GpuContext::new(&ContextOptions::default()).expect("a Vulkan device");
        let mut renderer = Renderer::new(Arc::new(ctx)).expect("a renderer");
        let lines = polylines_2d();
        let outlines = outlines_2d();
        let view = ViewRect {
            xmin: 0.0,
            ymin: 0.0,
            xmax: 12.0,
            ymax: 10.0,
        };
        let proj = Projection::view(&view, 640, 480);
        let wide = FrameLimits {
            max_storage_buffer_range: 1 << 27,
            min_storage_buffer_offset_alignment: 64,
            depth_levels: 1 << 23,
        };
        // Windows of 1,024 vertices: the spiral's chunks bind ranges inside it.
        let narrow = FrameLimits {
            max_storage_buffer_range: 16 << 10,
            min_storage_buffer_offset_alignment: 64,
            depth_levels: 1 << 23,
        };
        let mut compared = 0;
        for (join, cap, miter_limit) in [
            (Join::Round, Cap::Round, 4.0),
            (Join::Miter, Cap::Butt, 4.0),
            (Join::Miter, Cap::Butt, 1.05),
        ] {
            let options = RenderOptions {
                width: 640,
                height: 480,
                join,
                cap,
                miter_limit,
                ..RenderOptions::default()
            };
            for widths in [[1.5, 8.0, 30.0, 3.0, 2.0, 30.0], [4.0; 6]] {
                for limits in [&wide, &narrow] {
                    for outlines in [&outlines[..], &[]] {
                        compared += compare(
                            &mut renderer,
                            &lines,
                            outlines,
                            &widths,
                            &proj,
                            &options,
                            limits,
                        );
                    }
                }
            }
        }
        // A helix seen by a camera, and a line through the eye: its far end is behind it.
        let helix: Vec<DVec3> = (0..400)
            .map(|i| {
                let t = i as f64 * 0.05;
                DVec3::new(t.cos(), t.sin(), t * 0.1)
            })
            .collect();
        let camera = Camera::default();
        let proj = Projection::camera_fit(&helix, &camera, 320, 240);
        let (az, el) = (
            camera.azimuth_deg.to_radians(),
            camera.elevation_deg.to_radians(),
        );
        let towards_eye = DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let through_eye: Vec<DVec3> = (0..60)
            .map(|i| DVec3::new(0.0, 0.0, 1.0) + towards_eye * (i as f64 * 0.5))
            .collect();
        let options = RenderOptions {
            width: 320,
            height: 240,
            ..RenderOptions::default()
        };
        let lines = [helix, through_eye];
        let ends = CurveOutline {
            start_tangent: Some(DVec3::new(0.0, 1.0, 0.1).normalize()),
            end_tangent: Some(DVec3::new(0.3, 0.9, 0.1).normalize()),
            ..Default::default()
        };
        let outlines = [ends.clone(), ends];
        compared += compare(
            &mut renderer,
            &lines,
            &outlines,
            &[6.0, 6.0],
            &proj,
            &options,
            &wide,
        );
        assert!(compared > 100_000, "{compared} slot vertices compared");
    }
}
