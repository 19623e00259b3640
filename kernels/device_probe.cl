// The float vector width of the code this device's compiler generates, read
// from the target's own feature macros (on PoCL these follow the CPU it
// compiles for, also when that differs from the host's, as with
// POCL_KERNELLIB_NAME). 0: no known vector unit. The host takes it as the
// packet width of the CPU path (shared/packet.h).
__kernel void vector_width_probe(__global int* out) {
#if defined(__AVX512F__)
  out[0] = 16;
#elif defined(__AVX__)
  out[0] = 8;
#elif defined(__SSE2__) || defined(__ARM_NEON) || defined(__ARM_NEON__) || defined(__ALTIVEC__) || \
    defined(__riscv_vector)
  out[0] = 4;
#else
  out[0] = 0;
#endif
}
