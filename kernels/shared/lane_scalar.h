// The scalar lane width (shared/lanes.h): plain float and int, plain
// names. No include guard: kernels/packet_march.h includes it again to
// return to the scalar width after its own instantiation.
#include "lane_forget.h"
#define CU_LANE_REAL float
#define CU_LANE_INT int
#define CU_LANE_FN(name) name
#define CU_LANE_TO_REAL(i) ((float)(i))  // an int lane to a real one
#define CU_LANE_TO_INT(x) ((int)(x))     // a real lane to an int one (towards 0)
#define CU_LANE_AS_INT(x) cu_as_int(x)    // a real lane's bits
#define CU_LANE_AS_REAL(i) cu_as_float(i) // the real lane of these bits
