// The parameter structs are written once in kernels/shared/params.h, each
// with its field list. These checks, generated from that list, pin the
// layout the kernels rely on: every field where the fields before it end
// (no padding, so OpenCL C lays it out the same), the list complete, each
// struct a multiple of 16 bytes. tests/param_layout_test.cpp has the device
// compiler report the same list's offsets and sizes.
#include <cstddef>

#include "kernels/shared/params.h"

namespace {

struct FieldSpan {
  size_t offset, size;
};

constexpr bool same_name(const char* a, const char* b) {
  while (*a && *a == *b) ++a, ++b;
  return *a == *b;
}

// Where the field `name` must start: the sum of the sizes before it.
template <size_t N>
constexpr size_t packed_offset(const FieldSpan (&spans)[N], const char* const (&names)[N], const char* name) {
  size_t end = 0;
  for (size_t i = 0; i < N && !same_name(names[i], name); ++i) end += spans[i].size;
  return end;
}

template <size_t N>
constexpr size_t packed_size(const FieldSpan (&spans)[N]) {
  size_t end = 0;
  for (size_t i = 0; i < N; ++i) end += spans[i].size;
  return end;
}

#define CU_FIELD_SPAN(S, f) FieldSpan{offsetof(S, f), sizeof(S::f)},
#define CU_FIELD_NAME(S, f) #f,
#define CU_FIELD_ASSERT(S, f)                                                          \
  static_assert(offsetof(S, f) == packed_offset(S##_spans, S##_names, #f),             \
                #S "." #f ": not where the fields listed before it end (padding before " \
                "it, or a field missing from " #S "'s list in kernels/shared/params.h)");
#define CU_STRUCT_ASSERTS(S, FIELDS)                                                          \
  constexpr FieldSpan S##_spans[] = {FIELDS(CU_FIELD_SPAN)};                                  \
  constexpr const char* S##_names[] = {FIELDS(CU_FIELD_NAME)};                                \
  FIELDS(CU_FIELD_ASSERT)                                                                     \
  static_assert(packed_size(S##_spans) == sizeof(S),                                          \
                #S ": fields after the last one its list in kernels/shared/params.h names"); \
  static_assert(sizeof(S) % 16 == 0, #S ": not a multiple of 16 bytes");

CU_PARAM_STRUCTS(CU_STRUCT_ASSERTS)

static_assert(sizeof(cu_float4) == 16 && alignof(cu_float4) == 16);
// A closeup's volume slots are the lanes of a cu_int4.
static_assert(sizeof(cu_int4) / sizeof(int) == CU_MAX_CLOSEUP_VOLUMES,
              "CuCloseup's per-slot cu_int4 fields hold CU_MAX_CLOSEUP_VOLUMES slots");

}  // namespace
