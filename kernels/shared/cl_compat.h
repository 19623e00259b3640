// Portability layer: lets the pure functions in kernels/shared/ compile both
// as OpenCL C (inside the kernels) and as C++ (host and tests), so the host
// checks the very functions the device runs.
#ifndef CLOSEUP_CL_COMPAT_H
#define CLOSEUP_CL_COMPAT_H

#ifdef __OPENCL_VERSION__

#define CU_FN inline
#define CU_GLOBAL __global
#define CU_CONSTANT __constant
typedef float4 cu_float4;
typedef int4 cu_int4;
typedef uint cu_uint;
#define cu_make_float2(x, y) ((float2)((x), (y)))
#define cu_make_float3(x, y, z) ((float3)((x), (y), (z)))
#define cu_make_float4(x, y, z, w) ((float4)((x), (y), (z), (w)))
#define cu_xyz(v) ((v).xyz)

#else  // C++

#include <cmath>
#include <cstdint>
#include <glm/glm.hpp>

#define CU_FN inline
#define CU_GLOBAL
#define CU_CONSTANT

// 16-byte aligned 4-vectors with the same size and alignment as OpenCL's
// float4 / int4, so parameter structs have one layout on host and device.
struct alignas(16) cu_float4 {
  float x, y, z, w;
};
struct alignas(16) cu_int4 {
  int x, y, z, w;
};
typedef unsigned int cu_uint;
typedef unsigned short ushort;

// float2 / float3 in the shared maths are value types (never stored in a
// struct that crosses to the device: OpenCL's float3 is 16 bytes).
typedef glm::vec2 float2;
typedef glm::vec3 float3;
using glm::cross;
using glm::dot;
using glm::length;
using glm::normalize;
CU_FN float2 cu_make_float2(float x, float y) { return float2(x, y); }
CU_FN float3 cu_make_float3(float x, float y, float z) { return float3(x, y, z); }
CU_FN cu_float4 cu_make_float4(float x, float y, float z, float w) { return cu_float4{x, y, z, w}; }
CU_FN float3 cu_xyz(cu_float4 v) { return float3(v.x, v.y, v.z); }
using std::ceil;
using std::fabs;
using std::floor;
using std::fmax;
using std::fmin;
using std::isnan;
using std::exp;
using std::log1p;
using std::pow;
using std::sqrt;
CU_FN float clamp(float v, float lo, float hi) { return std::fmin(std::fmax(v, lo), hi); }
CU_FN int clamp(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }
CU_FN float mix(float a, float b, float t) { return a + (b - a) * t; }

#endif

#endif
