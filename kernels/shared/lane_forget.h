// Forgets the current lane width's names (shared/lanes.h) so that another
// width can define them: shared/lane_scalar.h and kernels/packet_march.h
// include it before their own definitions. No include guard, by design.
#undef CU_LANE_REAL
#undef CU_LANE_INT
#undef CU_LANE_FN
#undef CU_LANE_TO_REAL
#undef CU_LANE_TO_INT
#undef CU_LANE_AS_INT
#undef CU_LANE_AS_REAL
