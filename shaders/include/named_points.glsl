// The control points of one Bézier piece of degree 4 to 31 in named variables, and de
// Casteljau's algorithm on them. lavapipe turns private arrays indexed by loop counters
// into per-lane memory accesses (the kernels ran 4–8× slower with them at degrees 4 to 15);
// named variables stay in registers or in contiguous spills. DEGREE is a specialisation
// constant, so every `DEGREE >= k` test folds away and a pipeline of degree d keeps points
// 0 to d only. Module-scope variables are private to each invocation.
// Include after bindings.glsl (CONTROL) in a shader with the DEGREE constant.
#include "point_lists.glsl"

// The piece's control points.
VEC4 pt0, pt1, pt2, pt3, pt4, pt5, pt6, pt7,
     pt8, pt9, pt10, pt11, pt12, pt13, pt14, pt15,
     pt16, pt17, pt18, pt19, pt20, pt21, pt22, pt23,
     pt24, pt25, pt26, pt27, pt28, pt29, pt30, pt31;
// De Casteljau's current level.
VEC4 lv0, lv1, lv2, lv3, lv4, lv5, lv6, lv7,
     lv8, lv9, lv10, lv11, lv12, lv13, lv14, lv15,
     lv16, lv17, lv18, lv19, lv20, lv21, lv22, lv23,
     lv24, lv25, lv26, lv27, lv28, lv29, lv30, lv31;

#define NAMED_LOAD(k) if (DEGREE >= uint(k)) { pt##k = CONTROL(first + uint(k)); }
#define NAMED_COPY(k) if (DEGREE >= uint(k)) { lv##k = pt##k; }
// One de Casteljau step in place, as `b[k] = mix(b[k], b[k + 1], s)`.
#define NAMED_STEP(k, l, s) lv##k = mix(lv##k, lv##l, s);
// Level L: the steps for k = 0 … L − 1, in that order (each reads the old b[k + 1]).
#define NAMED_LEVEL_1(s) NAMED_STEP(0, 1, s)
#define NAMED_LEVEL_2(s) NAMED_LEVEL_1(s) NAMED_STEP(1, 2, s)
#define NAMED_LEVEL_3(s) NAMED_LEVEL_2(s) NAMED_STEP(2, 3, s)
#define NAMED_LEVEL_4(s) NAMED_LEVEL_3(s) NAMED_STEP(3, 4, s)
#define NAMED_LEVEL_5(s) NAMED_LEVEL_4(s) NAMED_STEP(4, 5, s)
#define NAMED_LEVEL_6(s) NAMED_LEVEL_5(s) NAMED_STEP(5, 6, s)
#define NAMED_LEVEL_7(s) NAMED_LEVEL_6(s) NAMED_STEP(6, 7, s)
#define NAMED_LEVEL_8(s) NAMED_LEVEL_7(s) NAMED_STEP(7, 8, s)
#define NAMED_LEVEL_9(s) NAMED_LEVEL_8(s) NAMED_STEP(8, 9, s)
#define NAMED_LEVEL_10(s) NAMED_LEVEL_9(s) NAMED_STEP(9, 10, s)
#define NAMED_LEVEL_11(s) NAMED_LEVEL_10(s) NAMED_STEP(10, 11, s)
#define NAMED_LEVEL_12(s) NAMED_LEVEL_11(s) NAMED_STEP(11, 12, s)
#define NAMED_LEVEL_13(s) NAMED_LEVEL_12(s) NAMED_STEP(12, 13, s)
#define NAMED_LEVEL_14(s) NAMED_LEVEL_13(s) NAMED_STEP(13, 14, s)
#define NAMED_LEVEL_15(s) NAMED_LEVEL_14(s) NAMED_STEP(14, 15, s)
#define NAMED_LEVEL_16(s) NAMED_LEVEL_15(s) NAMED_STEP(15, 16, s)
#define NAMED_LEVEL_17(s) NAMED_LEVEL_16(s) NAMED_STEP(16, 17, s)
#define NAMED_LEVEL_18(s) NAMED_LEVEL_17(s) NAMED_STEP(17, 18, s)
#define NAMED_LEVEL_19(s) NAMED_LEVEL_18(s) NAMED_STEP(18, 19, s)
#define NAMED_LEVEL_20(s) NAMED_LEVEL_19(s) NAMED_STEP(19, 20, s)
#define NAMED_LEVEL_21(s) NAMED_LEVEL_20(s) NAMED_STEP(20, 21, s)
#define NAMED_LEVEL_22(s) NAMED_LEVEL_21(s) NAMED_STEP(21, 22, s)
#define NAMED_LEVEL_23(s) NAMED_LEVEL_22(s) NAMED_STEP(22, 23, s)
#define NAMED_LEVEL_24(s) NAMED_LEVEL_23(s) NAMED_STEP(23, 24, s)
#define NAMED_LEVEL_25(s) NAMED_LEVEL_24(s) NAMED_STEP(24, 25, s)
#define NAMED_LEVEL_26(s) NAMED_LEVEL_25(s) NAMED_STEP(25, 26, s)
#define NAMED_LEVEL_27(s) NAMED_LEVEL_26(s) NAMED_STEP(26, 27, s)
#define NAMED_LEVEL_28(s) NAMED_LEVEL_27(s) NAMED_STEP(27, 28, s)
#define NAMED_LEVEL_29(s) NAMED_LEVEL_28(s) NAMED_STEP(28, 29, s)
#define NAMED_LEVEL_30(s) NAMED_LEVEL_29(s) NAMED_STEP(29, 30, s)
#define NAMED_LEVEL_31(s) NAMED_LEVEL_30(s) NAMED_STEP(30, 31, s)

// pt0 … ptDEGREE = the DEGREE + 1 control points from `first`.
void load_named(uint first) {
    EACH_POINT(NAMED_LOAD)
}

// p(s), dp/ds, d²p/ds² of the piece in pt (DEGREE ≥ 3): the levels reduced down to the
// last three, which give the point and both derivatives; the array loop
// `for level = DEGREE … 3: for k < level: b[k] = mix(b[k], b[k + 1], s)`, in its order.
void de_casteljau_named(REAL s, out VEC4 p, out VEC4 dp, out VEC4 ddp) {
    EACH_POINT(NAMED_COPY)
    if (DEGREE >= 31u) { NAMED_LEVEL_31(s) }
    if (DEGREE >= 30u) { NAMED_LEVEL_30(s) }
    if (DEGREE >= 29u) { NAMED_LEVEL_29(s) }
    if (DEGREE >= 28u) { NAMED_LEVEL_28(s) }
    if (DEGREE >= 27u) { NAMED_LEVEL_27(s) }
    if (DEGREE >= 26u) { NAMED_LEVEL_26(s) }
    if (DEGREE >= 25u) { NAMED_LEVEL_25(s) }
    if (DEGREE >= 24u) { NAMED_LEVEL_24(s) }
    if (DEGREE >= 23u) { NAMED_LEVEL_23(s) }
    if (DEGREE >= 22u) { NAMED_LEVEL_22(s) }
    if (DEGREE >= 21u) { NAMED_LEVEL_21(s) }
    if (DEGREE >= 20u) { NAMED_LEVEL_20(s) }
    if (DEGREE >= 19u) { NAMED_LEVEL_19(s) }
    if (DEGREE >= 18u) { NAMED_LEVEL_18(s) }
    if (DEGREE >= 17u) { NAMED_LEVEL_17(s) }
    if (DEGREE >= 16u) { NAMED_LEVEL_16(s) }
    if (DEGREE >= 15u) { NAMED_LEVEL_15(s) }
    if (DEGREE >= 14u) { NAMED_LEVEL_14(s) }
    if (DEGREE >= 13u) { NAMED_LEVEL_13(s) }
    if (DEGREE >= 12u) { NAMED_LEVEL_12(s) }
    if (DEGREE >= 11u) { NAMED_LEVEL_11(s) }
    if (DEGREE >= 10u) { NAMED_LEVEL_10(s) }
    if (DEGREE >= 9u) { NAMED_LEVEL_9(s) }
    if (DEGREE >= 8u) { NAMED_LEVEL_8(s) }
    if (DEGREE >= 7u) { NAMED_LEVEL_7(s) }
    if (DEGREE >= 6u) { NAMED_LEVEL_6(s) }
    if (DEGREE >= 5u) { NAMED_LEVEL_5(s) }
    if (DEGREE >= 4u) { NAMED_LEVEL_4(s) }
    NAMED_LEVEL_3(s)
    REAL n = REAL(DEGREE);
    VEC4 ab = mix(lv0, lv1, s);
    VEC4 bc = mix(lv1, lv2, s);
    p = mix(ab, bc, s);
    dp = (bc - ab) * n;
    ddp = (lv2 - lv1 * 2.0 + lv0) * (n * (n - 1.0));
}
