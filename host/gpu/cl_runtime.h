// OpenCL runtime: device choice, program build and cache, checked calls.
// Every cl* call goes through cl_check(), which throws Error carrying the
// call, the error's name and, for builds, the build log.
#pragma once

#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace closeup {

const char* cl_error_name(cl_int code);
void cl_check(cl_int code, const char* call);
#define CLOSEUP_CL(call) ::closeup::cl_check((call), #call)

// Shared-ownership handles that release on last use.
template <class T, cl_int (*Release)(T), cl_int (*Retain)(T)>
class ClHandle {
 public:
  ClHandle() = default;
  explicit ClHandle(T h) : h_(h) {}  // takes ownership
  ClHandle(const ClHandle& o) : h_(o.h_) { if (h_) Retain(h_); }
  ClHandle(ClHandle&& o) noexcept : h_(o.h_) { o.h_ = nullptr; }
  ClHandle& operator=(ClHandle o) noexcept { std::swap(h_, o.h_); return *this; }
  ~ClHandle() { if (h_) Release(h_); }
  T get() const { return h_; }
  explicit operator bool() const { return h_ != nullptr; }
 private:
  T h_ = nullptr;
};
using ClMem = ClHandle<cl_mem, clReleaseMemObject, clRetainMemObject>;
using ClKernel = ClHandle<cl_kernel, clReleaseKernel, clRetainKernel>;
using ClProgram = ClHandle<cl_program, clReleaseProgram, clRetainProgram>;
using ClQueue = ClHandle<cl_command_queue, clReleaseCommandQueue, clRetainCommandQueue>;
using ClContextHandle = ClHandle<cl_context, clReleaseContext, clRetainContext>;
using ClEvent = ClHandle<cl_event, clReleaseEvent, clRetainEvent>;

struct DeviceInfo {
  int platform_index = 0, device_index = 0;
  std::string platform, name, version;
  bool is_gpu = false, is_cpu = false;
  cl_uint compute_units = 0;
  size_t global_mem = 0, max_alloc = 0, max_work_group = 0;
  size_t image2d_max_width = 0, image2d_max_height = 0;
  bool fp64 = false, gl_sharing = false;
  bool int64_atomics = false;  // cl_khr_int64_base_atomics (the sample counters' adds)
  cl_uint native_float_width = 0;  // CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT
};

// How the packet width of the CPU path was chosen (ClContext::packet()).
struct PacketChoice {
  int width = 1;       // 1, 4, 8 or 16 rays per work-item
  std::string reason;  // for example "compiler target has AVX2"
};

// All devices of all platforms, in platform/device order.
std::vector<DeviceInfo> list_devices();

// Chooses a device from "cpu", "gpu", "P:D" or "" (= $CLOSEUP_DEVICE, else a
// GPU when one exists, else the CPU). Throws Error naming what was asked.
DeviceInfo choose_device(const std::string& spec);

// The log of an OpenCL build that succeeded goes here, never to stderr:
// $CLOSEUP_BUILD_LOG, else $XDG_CACHE_HOME/closeup/build.log, else
// ~/.cache/closeup/build.log ("" when none of them is set).
std::string build_log_path();

// A GL context for the OpenCL context to share with (cl_khr_gl_sharing on
// GLX): the GLXContext and the X11 Display*, as integers so that this
// header needs neither GL nor X11. Zero: no sharing.
struct GlShare {
  intptr_t glx_context = 0;
  intptr_t x11_display = 0;
};

// Options that every command shares: the device, the packet width (0 = the
// device's own, else $CLOSEUP_PACKET when set) and whether successful
// builds print their compiler log on stderr (--verbose).
struct ClOptions {
  std::string device;
  int packet = 0;
  bool verbose = false;
  GlShare gl{};  // set: the context is created with the GL context's properties
  // Programs built from source keep their binaries (program_cache.h) only
  // when store_binaries() is called, not as they are built: on PoCL, taking
  // a program's binary compiles each of its kernels once more, for any
  // local size, which costs a cold start more than the build itself.
  bool defer_binaries = false;
};

// "1", "4", "8" or "16", else Error naming `what` (an option or variable).
int parse_packet(const std::string& text, const std::string& what);

class ClContext {
 public:
  explicit ClContext(const std::string& device_spec = "");
  explicit ClContext(const ClOptions& options);
  const DeviceInfo& info() const { return info_; }
  // Rays per work-item in the overview and closeup passes: 16 with AVX-512,
  // 8 with AVX/AVX2, 4 with SSE or NEON (the float vector width of the code
  // the device's compiler generates, read by a probe kernel), 1 on GPUs.
  int packet() const { return packet_.width; }
  const PacketChoice& packet_choice() const { return packet_; }
  cl_context context() const { return context_.get(); }
  cl_command_queue queue() const { return queue_.get(); }
  cl_device_id device() const { return device_; }
  // The options it was made with, the device as "P:D" (another context on
  // the same device: the viewer's GL-sharing one).
  const ClOptions& options() const { return options_; }
  bool shares_gl() const { return options_.gl.glx_context != 0; }

  // Builds kernels/<file> (embedded) with `options`; cached by a hash of
  // device, options and the expanded source. Throws with the build log.
  // Safe to call from several threads at once.
  cl_program program(const std::string& file, const std::string& options);
  ClKernel kernel(const std::string& file, const std::string& options, const char* name);
  // Keeps the binaries of the programs built from source since the last
  // call (with ClOptions::defer_binaries; else there are none): seconds of
  // compiling on PoCL after a cold start, so a caller runs it on a thread
  // of its own once its first frame is shown.
  void store_binaries();

  ClMem buffer(cl_mem_flags flags, size_t bytes, const void* host = nullptr);
  void write(const ClMem& buf, size_t bytes, const void* data, size_t offset = 0);
  void read(const ClMem& buf, size_t bytes, void* data, size_t offset = 0);
  void finish();
  // Enqueues a kernel (checked) and counts it: every pass's dispatch goes
  // through here, so dispatches() says what a frame cost the device.
  void enqueue(cl_kernel k, cl_uint dims, const size_t* offset, const size_t* global, const size_t* local);
  size_t dispatches() const { return dispatches_; }
  // Bytes sent to the device (write(), buffers made from host memory) and
  // read back from it (read(), read_image*()) since the context was made:
  // every transfer of the passes goes through these calls.
  size_t uploaded_bytes() const { return uploaded_; }
  size_t read_back_bytes() const { return read_back_; }
  // Reads a statistics buffer (the passes' sample counters): the
  // instrument's own transfer, left out of read_back_bytes().
  void read_uncounted(const ClMem& buf, size_t bytes, void* data);

  // The composite's output: a write-only RGBA8 (CL_UNORM_INT8) image, and
  // its pixels read back, rows top to bottom.
  ClMem image_rgba8(int width, int height);
  void read_image(const ClMem& image, int width, int height, void* rgba);
  // The rectangle at (x, y), w x h, into `rgba` laid out as a whole image
  // `row_pixels` wide (the rectangle lands at its own place in it).
  void read_image_rect(const ClMem& image, int x, int y, int w, int h, int row_pixels, uint8_t* rgba);
  // cl_khr_gl_sharing (a context made with GlShare): the OpenCL image of a
  // GL_TEXTURE_2D (GL_RGBA8) texture, and the acquire/release that bracket
  // every use by kernels (GL must have finished with it: glFinish).
  ClMem image_from_gl_texture(unsigned texture);
  void acquire_gl(const ClMem& image);
  void release_gl(const ClMem& image);

 private:
  PacketChoice choose_packet(int requested);

  DeviceInfo info_;
  ClOptions options_;
  bool verbose_ = false;
  PacketChoice packet_;
  cl_device_id device_ = nullptr;
  ClContextHandle context_;
  ClQueue queue_;
  std::mutex programs_mutex_;  // programs_ and unstored_
  std::map<std::string, ClProgram> programs_;
  std::vector<std::pair<std::string, ClProgram>> unstored_;  // (program cache key, program)
  size_t dispatches_ = 0;
  size_t uploaded_ = 0, read_back_ = 0;
};

// A device buffer that is rewritten often and grows only when it must (so a
// frame that uploads new parameters re-creates nothing): capacity doubles.
class ClGrowBuffer {
 public:
  explicit ClGrowBuffer(cl_mem_flags flags = CL_MEM_READ_ONLY) : flags_(flags) {}
  // Writes `bytes` (> 0 or not) of `data`, growing the buffer first when needed.
  void write(ClContext& cl, const void* data, size_t bytes);
  const ClMem& mem() const { return mem_; }

 private:
  cl_mem_flags flags_;
  ClMem mem_;
  size_t capacity_ = 0;
};

// The kernel file with its #include "shared/..." lines expanded (where each
// appears: the headers' include guards keep one copy).
std::string kernel_source(const std::string& file);

template <class T>
void set_arg(cl_kernel k, cl_uint index, const T& value) {
  CLOSEUP_CL(clSetKernelArg(k, index, sizeof(T), &value));
}
inline void set_arg(cl_kernel k, cl_uint index, const ClMem& m) {
  cl_mem h = m.get();
  CLOSEUP_CL(clSetKernelArg(k, index, sizeof(cl_mem), &h));
}
template <class... Args>
void set_args(cl_kernel k, const Args&... args) {
  cl_uint i = 0;
  (set_arg(k, i++, args), ...);
}

// Enqueues a 2D range (global rounded up to local) and waits for it.
void run_2d(ClContext& cl, cl_kernel k, size_t gx, size_t gy, size_t lx, size_t ly);

}  // namespace closeup
