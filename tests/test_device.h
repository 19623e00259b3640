// The OpenCL device every kernel test runs on: $CLOSEUP_DEVICE, else the
// default choice (PoCL's CPU device here). No device is a hard failure, never
// a skip: CI must not pass without running the kernels.
#pragma once

#include <memory>

#include <gtest/gtest.h>

#include "host/gpu/cl_runtime.h"

namespace closeup {

// Every packet width the passes support (shared/packet.h): each test of a
// marching pass runs them all, whatever this CPU's own width is.
inline constexpr int kPacketWidths[] = {1, 4, 8, 16};

inline ClContext& test_context() {
  static std::unique_ptr<ClContext> cl;
  if (!cl) {
    try {
      cl = std::make_unique<ClContext>("");
    } catch (const std::exception& e) {
      ADD_FAILURE() << "no OpenCL device for the kernel tests: " << e.what();
      throw;
    }
  }
  return *cl;
}

}  // namespace closeup
