// The scalar lane width (shared/lanes.h): plain float and int, plain
// names. No include guard: kernels/packet_march.h includes it again to
// return to the scalar width after its own instantiation.
#undef CU_LANE_REAL
#undef CU_LANE_INT
#undef CU_LANE_FN
#define CU_LANE_REAL float
#define CU_LANE_INT int
#define CU_LANE_FN(name) name
