// The float vector width of the code this device's compiler generates, read
// from the target's own feature macros (on PoCL these follow the CPU it
// compiles for, also when that differs from the host's, as with
// POCL_KERNELLIB_NAME). The program holds one kernel whose name says the
// width, so the host reads it from the built program's kernel names: no
// kernel is run, so none is compiled for the device (a cold PoCL cache
// spends most of a build there). width_0: no known vector unit. The host
// takes it as the packet width of the CPU path (shared/packet.h).
#if defined(__AVX512F__)
__kernel void width_16(__global int* out) { out[0] = 16; }
#elif defined(__AVX__)
__kernel void width_8(__global int* out) { out[0] = 8; }
#elif defined(__SSE2__) || defined(__ARM_NEON) || defined(__ARM_NEON__) || defined(__ALTIVEC__) || \
    defined(__riscv_vector)
__kernel void width_4(__global int* out) { out[0] = 4; }
#else
__kernel void width_0(__global int* out) { out[0] = 0; }
#endif
