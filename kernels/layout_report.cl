// Reports the device compiler's layout of every parameter struct, from the
// field lists in shared/params.h: per struct its size, then per field its
// offset and size, in list order, then -1 (tests/param_layout_test.cpp
// compares them with the host's, field by field).
#include "shared/params.h"

#define CU_REPORT_FIELD(S, f)                                                                     \
  out[i++] = (int)((__global const char*)&((__global const S*)base)->f - base);                 \
  out[i++] = (int)sizeof(((__global const S*)base)->f);
#define CU_REPORT_STRUCT(S, FIELDS) \
  out[i++] = (int)sizeof(S);        \
  FIELDS(CU_REPORT_FIELD)

// `base`: any buffer at least as large as the largest struct.
__kernel void layout_report(__global const char* base, __global int* out) {
  int i = 0;
  CU_PARAM_STRUCTS(CU_REPORT_STRUCT)
  out[i++] = -1;  // end marker
}
