// The control points of one Bézier piece of degree 1 to 31 in named variables, and de
// Casteljau's algorithm on them. lavapipe turns private arrays indexed by loop counters
// into per-lane memory accesses (the kernels ran 4–8× slower with them at degrees 4 to 15);
// named variables stay in registers or in contiguous spills. DEGREE is a specialisation
// constant, so every `DEGREE >= k` test folds away and a pipeline of degree d keeps points
// 0 to d only. Module-scope variables are private to each invocation.
// Include after bindings.glsl (CONTROL) in a shader with the DEGREE constant.
#include "point_lists.glsl"

// The piece's control points.
VEC4 POINT_VARIABLES(pt);
// De Casteljau's current level.
VEC4 POINT_VARIABLES(lv);

#define NAMED_LOAD(k) if (DEGREE >= uint(k)) { pt##k = CONTROL(first + uint(k)); }
#define NAMED_COPY(k) if (DEGREE >= uint(k)) { lv##k = pt##k; }
// One de Casteljau step in place at s, as `b[k] = mix(b[k], b[k + 1], s)`.
#define NAMED_STEP(k, l) lv##k = mix(lv##k, lv##l, s);
// The level of l steps, for l = DEGREE … 3 (the last three levels are written below).
#define NAMED_LEVEL(k, l) \
    if (DEGREE >= uint(l) && uint(l) >= 3u) { FIRST_PAIRS_##l(NAMED_STEP) }

// pt0 … ptDEGREE = the DEGREE + 1 control points from `first`.
void load_named(uint first) {
    EACH_POINT(NAMED_LOAD)
}

// p(s), dp/ds, d²p/ds² of the piece in pt: the levels reduced down to the last three,
// which give the point and both derivatives (the last two for DEGREE 1); the array loop
// `for level = DEGREE … 3: for k < level: b[k] = mix(b[k], b[k + 1], s)`, in its order.
void de_casteljau_named(REAL s, out VEC4 p, out VEC4 dp, out VEC4 ddp) {
    EACH_POINT(NAMED_COPY)
    EACH_PAIR_DOWN(NAMED_LEVEL)
    REAL n = REAL(DEGREE);
    if (DEGREE == 1u) {
        p = mix(lv0, lv1, s);
        dp = (lv1 - lv0) * n;
        ddp = VEC4(0.0);
        return;
    }
    VEC4 ab = mix(lv0, lv1, s);
    VEC4 bc = mix(lv1, lv2, s);
    p = mix(ab, bc, s);
    dp = (bc - ab) * n;
    ddp = (lv2 - lv1 * 2.0 + lv0) * (n * (n - 1.0));
}
