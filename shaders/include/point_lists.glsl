// Statement lists over the up to 32 control points of a piece, for kernels that keep
// them in named variables (lavapipe turns private arrays indexed by loop counters into
// per-lane memory accesses): M(k) for every point k, M(k, k + 1) for every pair of
// neighbours (upwards or downwards), M(k, k + 1, k + 2) for every triple, M(j) for every
// de Casteljau level j from 1, and FIRST_PAIRS_n(M) for the first n pairs, (0, 1) to
// (n − 1, n), in that order (one in-place de Casteljau level of n steps). Each list but
// FIRST_PAIRS_n is to be guarded statement by statement by the specialisation constant
// DEGREE, so that a pipeline keeps the statements of its degree only; FIRST_PAIRS_n is
// guarded once, around the level.

#define EACH_POINT(M) \
    M(0) M(1) M(2) M(3) M(4) M(5) M(6) M(7) \
    M(8) M(9) M(10) M(11) M(12) M(13) M(14) M(15) \
    M(16) M(17) M(18) M(19) M(20) M(21) M(22) M(23) \
    M(24) M(25) M(26) M(27) M(28) M(29) M(30) M(31)
#define EACH_PAIR(M) \
    M(0, 1) M(1, 2) M(2, 3) M(3, 4) M(4, 5) M(5, 6) M(6, 7) M(7, 8) \
    M(8, 9) M(9, 10) M(10, 11) M(11, 12) M(12, 13) M(13, 14) M(14, 15) M(15, 16) \
    M(16, 17) M(17, 18) M(18, 19) M(19, 20) M(20, 21) M(21, 22) M(22, 23) M(23, 24) \
    M(24, 25) M(25, 26) M(26, 27) M(27, 28) M(28, 29) M(29, 30) M(30, 31)
#define EACH_PAIR_DOWN(M) \
    M(30, 31) M(29, 30) M(28, 29) M(27, 28) M(26, 27) M(25, 26) M(24, 25) M(23, 24) \
    M(22, 23) M(21, 22) M(20, 21) M(19, 20) M(18, 19) M(17, 18) M(16, 17) M(15, 16) \
    M(14, 15) M(13, 14) M(12, 13) M(11, 12) M(10, 11) M(9, 10) M(8, 9) M(7, 8) \
    M(6, 7) M(5, 6) M(4, 5) M(3, 4) M(2, 3) M(1, 2) M(0, 1)
#define EACH_TRIPLE(M) \
    M(0, 1, 2) M(1, 2, 3) M(2, 3, 4) M(3, 4, 5) M(4, 5, 6) M(5, 6, 7) \
    M(6, 7, 8) M(7, 8, 9) M(8, 9, 10) M(9, 10, 11) M(10, 11, 12) M(11, 12, 13) \
    M(12, 13, 14) M(13, 14, 15) M(14, 15, 16) M(15, 16, 17) M(16, 17, 18) M(17, 18, 19) \
    M(18, 19, 20) M(19, 20, 21) M(20, 21, 22) M(21, 22, 23) M(22, 23, 24) M(23, 24, 25) \
    M(24, 25, 26) M(25, 26, 27) M(26, 27, 28) M(27, 28, 29) M(28, 29, 30) M(29, 30, 31)
#define EACH_LEVEL(M) \
    M(1) M(2) M(3) M(4) M(5) M(6) M(7) M(8) \
    M(9) M(10) M(11) M(12) M(13) M(14) M(15) M(16) \
    M(17) M(18) M(19) M(20) M(21) M(22) M(23) M(24) \
    M(25) M(26) M(27) M(28) M(29) M(30) M(31)
#define FIRST_PAIRS_1(M) M(0, 1)
#define FIRST_PAIRS_2(M) FIRST_PAIRS_1(M) M(1, 2)
#define FIRST_PAIRS_3(M) FIRST_PAIRS_2(M) M(2, 3)
#define FIRST_PAIRS_4(M) FIRST_PAIRS_3(M) M(3, 4)
#define FIRST_PAIRS_5(M) FIRST_PAIRS_4(M) M(4, 5)
#define FIRST_PAIRS_6(M) FIRST_PAIRS_5(M) M(5, 6)
#define FIRST_PAIRS_7(M) FIRST_PAIRS_6(M) M(6, 7)
#define FIRST_PAIRS_8(M) FIRST_PAIRS_7(M) M(7, 8)
#define FIRST_PAIRS_9(M) FIRST_PAIRS_8(M) M(8, 9)
#define FIRST_PAIRS_10(M) FIRST_PAIRS_9(M) M(9, 10)
#define FIRST_PAIRS_11(M) FIRST_PAIRS_10(M) M(10, 11)
#define FIRST_PAIRS_12(M) FIRST_PAIRS_11(M) M(11, 12)
#define FIRST_PAIRS_13(M) FIRST_PAIRS_12(M) M(12, 13)
#define FIRST_PAIRS_14(M) FIRST_PAIRS_13(M) M(13, 14)
#define FIRST_PAIRS_15(M) FIRST_PAIRS_14(M) M(14, 15)
#define FIRST_PAIRS_16(M) FIRST_PAIRS_15(M) M(15, 16)
#define FIRST_PAIRS_17(M) FIRST_PAIRS_16(M) M(16, 17)
#define FIRST_PAIRS_18(M) FIRST_PAIRS_17(M) M(17, 18)
#define FIRST_PAIRS_19(M) FIRST_PAIRS_18(M) M(18, 19)
#define FIRST_PAIRS_20(M) FIRST_PAIRS_19(M) M(19, 20)
#define FIRST_PAIRS_21(M) FIRST_PAIRS_20(M) M(20, 21)
#define FIRST_PAIRS_22(M) FIRST_PAIRS_21(M) M(21, 22)
#define FIRST_PAIRS_23(M) FIRST_PAIRS_22(M) M(22, 23)
#define FIRST_PAIRS_24(M) FIRST_PAIRS_23(M) M(23, 24)
#define FIRST_PAIRS_25(M) FIRST_PAIRS_24(M) M(24, 25)
#define FIRST_PAIRS_26(M) FIRST_PAIRS_25(M) M(25, 26)
#define FIRST_PAIRS_27(M) FIRST_PAIRS_26(M) M(26, 27)
#define FIRST_PAIRS_28(M) FIRST_PAIRS_27(M) M(27, 28)
#define FIRST_PAIRS_29(M) FIRST_PAIRS_28(M) M(28, 29)
#define FIRST_PAIRS_30(M) FIRST_PAIRS_29(M) M(29, 30)
#define FIRST_PAIRS_31(M) FIRST_PAIRS_30(M) M(30, 31)
