// Lane-generic per-sample maths (Box2D's pattern: one body, one short
// definition per width). The shared functions that a march evaluates per
// sample (window, LUT, TF coordinate, opacity of a depth, brick index,
// shading, ghosting) are written once, in kernels/shared/*_lanes.h, over a
// lane type:
//   CU_LANE_REAL  a lane's real (float, or a float vector in a packet)
//   CU_LANE_INT   a lane's int and comparison mask (int, or an int vector)
//   CU_LANE_FN(f) the name of f at that width
//   CU_LANE_TO_REAL(i), CU_LANE_TO_INT(x)  conversions between the two
//   CU_LANE_AS_INT(x), CU_LANE_AS_REAL(i)  the same bits as the other type
// Each *_lanes.h body has no include guard: its concept header (lut.h,
// classify.h, sampling.h, shading.h) includes it at the scalar width with
// the plain names (shared/lane_scalar.h), for the host, the tests and the
// GPU; kernels/packet_march.h includes it again at the packet's width with
// the names packet_f. Bodies use only operations that OpenCL C defines for
// scalars and vectors alike (and the C++ shims of cl_compat.h), and
// cu_select for per-lane choices; `?:` only on values uniform over the lanes.
#ifndef CLOSEUP_LANES_H
#define CLOSEUP_LANES_H

#include "cl_compat.h"

#ifdef __OPENCL_VERSION__
// a where m is false, b where m is true (per lane for vectors).
#define cu_select select
#define cu_as_int as_int
#define cu_as_float as_float
#else
#include <cstring>
CU_FN float cu_select(float a, float b, int m) { return m ? b : a; }
CU_FN int cu_select(int a, int b, int m) { return m ? b : a; }
CU_FN int cu_as_int(float x) {
  int i;
  std::memcpy(&i, &x, sizeof i);
  return i;
}
CU_FN float cu_as_float(int i) {
  float x;
  std::memcpy(&x, &i, sizeof x);
  return x;
}
#endif

#endif
