#include "host/gpu/cl_runtime.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include <CL/cl_gl.h>

#include "kernels/shared/packet.h"

#include "host/core/error.h"
#include "host/gpu/program_cache.h"

namespace closeup {

const std::map<std::string, std::string>& embedded_kernel_files();  // generated

const char* cl_error_name(cl_int code) {
  switch (code) {
#define E(x) case x: return #x;
    E(CL_SUCCESS) E(CL_DEVICE_NOT_FOUND) E(CL_DEVICE_NOT_AVAILABLE) E(CL_COMPILER_NOT_AVAILABLE)
    E(CL_MEM_OBJECT_ALLOCATION_FAILURE) E(CL_OUT_OF_RESOURCES) E(CL_OUT_OF_HOST_MEMORY)
    E(CL_PROFILING_INFO_NOT_AVAILABLE) E(CL_MEM_COPY_OVERLAP) E(CL_IMAGE_FORMAT_MISMATCH)
    E(CL_IMAGE_FORMAT_NOT_SUPPORTED) E(CL_BUILD_PROGRAM_FAILURE) E(CL_MAP_FAILURE)
    E(CL_MISALIGNED_SUB_BUFFER_OFFSET) E(CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST)
    E(CL_COMPILE_PROGRAM_FAILURE) E(CL_LINKER_NOT_AVAILABLE) E(CL_LINK_PROGRAM_FAILURE)
    E(CL_DEVICE_PARTITION_FAILED) E(CL_KERNEL_ARG_INFO_NOT_AVAILABLE) E(CL_INVALID_VALUE)
    E(CL_INVALID_DEVICE_TYPE) E(CL_INVALID_PLATFORM) E(CL_INVALID_DEVICE) E(CL_INVALID_CONTEXT)
    E(CL_INVALID_QUEUE_PROPERTIES) E(CL_INVALID_COMMAND_QUEUE) E(CL_INVALID_HOST_PTR)
    E(CL_INVALID_MEM_OBJECT) E(CL_INVALID_IMAGE_FORMAT_DESCRIPTOR) E(CL_INVALID_IMAGE_SIZE)
    E(CL_INVALID_SAMPLER) E(CL_INVALID_BINARY) E(CL_INVALID_BUILD_OPTIONS) E(CL_INVALID_PROGRAM)
    E(CL_INVALID_PROGRAM_EXECUTABLE) E(CL_INVALID_KERNEL_NAME) E(CL_INVALID_KERNEL_DEFINITION)
    E(CL_INVALID_KERNEL) E(CL_INVALID_ARG_INDEX) E(CL_INVALID_ARG_VALUE) E(CL_INVALID_ARG_SIZE)
    E(CL_INVALID_KERNEL_ARGS) E(CL_INVALID_WORK_DIMENSION) E(CL_INVALID_WORK_GROUP_SIZE)
    E(CL_INVALID_WORK_ITEM_SIZE) E(CL_INVALID_GLOBAL_OFFSET) E(CL_INVALID_EVENT_WAIT_LIST)
    E(CL_INVALID_EVENT) E(CL_INVALID_OPERATION) E(CL_INVALID_GL_OBJECT) E(CL_INVALID_BUFFER_SIZE)
    E(CL_INVALID_MIP_LEVEL) E(CL_INVALID_GLOBAL_WORK_SIZE) E(CL_INVALID_PROPERTY)
    E(CL_INVALID_IMAGE_DESCRIPTOR) E(CL_INVALID_COMPILER_OPTIONS) E(CL_INVALID_LINKER_OPTIONS)
    E(CL_INVALID_DEVICE_PARTITION_COUNT)
#undef E
    case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
    default: return "unknown OpenCL error";
  }
}

void cl_check(cl_int code, const char* call) {
  if (code == CL_SUCCESS) return;
  std::ostringstream s;
  s << "OpenCL call failed: " << call << ": " << cl_error_name(code) << " (" << code << ")";
  fail(ErrorKind::Device, "", s.str());
}

namespace {

std::string device_string(cl_device_id d, cl_device_info what) {
  size_t n = 0;
  CLOSEUP_CL(clGetDeviceInfo(d, what, 0, nullptr, &n));
  std::string s(n, '\0');
  CLOSEUP_CL(clGetDeviceInfo(d, what, n, s.data(), nullptr));
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

template <class T>
T device_value(cl_device_id d, cl_device_info what) {
  T v{};
  CLOSEUP_CL(clGetDeviceInfo(d, what, sizeof(T), &v, nullptr));
  return v;
}

struct Found {
  DeviceInfo info;
  cl_device_id id;
};

std::vector<Found> enumerate() {
  cl_uint np = 0;
  cl_int rc = clGetPlatformIDs(0, nullptr, &np);
  if (rc == -1001 || np == 0) return {};  // no ICD installed: no platforms
  CLOSEUP_CL(rc);
  std::vector<cl_platform_id> platforms(np);
  CLOSEUP_CL(clGetPlatformIDs(np, platforms.data(), nullptr));
  std::vector<Found> out;
  for (cl_uint p = 0; p < np; ++p) {
    size_t n = 0;
    CLOSEUP_CL(clGetPlatformInfo(platforms[p], CL_PLATFORM_NAME, 0, nullptr, &n));
    std::string pname(n, '\0');
    CLOSEUP_CL(clGetPlatformInfo(platforms[p], CL_PLATFORM_NAME, n, pname.data(), nullptr));
    while (!pname.empty() && pname.back() == '\0') pname.pop_back();
    cl_uint nd = 0;
    rc = clGetDeviceIDs(platforms[p], CL_DEVICE_TYPE_ALL, 0, nullptr, &nd);
    if (rc == CL_DEVICE_NOT_FOUND || nd == 0) continue;
    CLOSEUP_CL(rc);
    std::vector<cl_device_id> devs(nd);
    CLOSEUP_CL(clGetDeviceIDs(platforms[p], CL_DEVICE_TYPE_ALL, nd, devs.data(), nullptr));
    for (cl_uint d = 0; d < nd; ++d) {
      DeviceInfo i;
      i.platform_index = int(p);
      i.device_index = int(d);
      i.platform = pname;
      i.name = device_string(devs[d], CL_DEVICE_NAME);
      i.version = device_string(devs[d], CL_DEVICE_VERSION);
      const auto type = device_value<cl_device_type>(devs[d], CL_DEVICE_TYPE);
      i.is_gpu = (type & CL_DEVICE_TYPE_GPU) != 0;
      i.is_cpu = (type & CL_DEVICE_TYPE_CPU) != 0;
      i.compute_units = device_value<cl_uint>(devs[d], CL_DEVICE_MAX_COMPUTE_UNITS);
      i.global_mem = device_value<cl_ulong>(devs[d], CL_DEVICE_GLOBAL_MEM_SIZE);
      i.max_alloc = device_value<cl_ulong>(devs[d], CL_DEVICE_MAX_MEM_ALLOC_SIZE);
      i.max_work_group = device_value<size_t>(devs[d], CL_DEVICE_MAX_WORK_GROUP_SIZE);
      i.image2d_max_width = device_value<size_t>(devs[d], CL_DEVICE_IMAGE2D_MAX_WIDTH);
      i.image2d_max_height = device_value<size_t>(devs[d], CL_DEVICE_IMAGE2D_MAX_HEIGHT);
      const std::string ext = device_string(devs[d], CL_DEVICE_EXTENSIONS);
      i.fp64 = ext.find("cl_khr_fp64") != std::string::npos;
      i.gl_sharing = ext.find("cl_khr_gl_sharing") != std::string::npos;
      i.int64_atomics = ext.find("cl_khr_int64_base_atomics") != std::string::npos;
      i.native_float_width = device_value<cl_uint>(devs[d], CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT);
      out.push_back({i, devs[d]});
    }
  }
  return out;
}

Found pick(const std::string& requested) {
  std::string spec = requested;
  if (spec.empty()) {
    const char* env = std::getenv("CLOSEUP_DEVICE");
    if (env && *env) spec = env;
  }
  const auto all = enumerate();
  if (all.empty())
    throw Error("no OpenCL device found (install an OpenCL driver, e.g. pocl-opencl-icd)");
  if (spec.empty()) {
    for (const auto& f : all)
      if (f.info.is_gpu) return f;
    for (const auto& f : all)
      if (f.info.is_cpu) return f;
    return all.front();
  }
  if (spec == "gpu" || spec == "cpu") {
    for (const auto& f : all)
      if (spec == "gpu" ? f.info.is_gpu : f.info.is_cpu) return f;
    throw Error("no OpenCL " + spec + " device found (see 'closeup devices')");
  }
  int p = -1, d = -1;
  char extra = 0;
  if (std::sscanf(spec.c_str(), "%d:%d%c", &p, &d, &extra) == 2) {
    for (const auto& f : all)
      if (f.info.platform_index == p && f.info.device_index == d) return f;
    throw Error("no OpenCL device " + spec + " (see 'closeup devices')");
  }
  throw Error("bad device '" + spec + "' (expected cpu, gpu or PLATFORM:DEVICE)");
}

}  // namespace

std::vector<DeviceInfo> list_devices() {
  std::vector<DeviceInfo> out;
  for (const auto& f : enumerate()) out.push_back(f.info);
  return out;
}

DeviceInfo choose_device(const std::string& spec) { return pick(spec).info; }

ClContext::ClContext(const std::string& device_spec) : ClContext(ClOptions{device_spec}) {}

ClContext::ClContext(const ClOptions& options) : options_(options), verbose_(options.verbose) {
  const Found f = pick(options.device);
  info_ = f.info;
  device_ = f.id;
  options_.device = std::to_string(info_.platform_index) + ":" + std::to_string(info_.device_index);
  cl_int rc = CL_SUCCESS;
  if (shares_gl()) {
    // GL sharing: the context is made with the GL context's properties.
    if (!info_.gl_sharing) throw Error("OpenCL device " + info_.name + " has no cl_khr_gl_sharing");
    const cl_platform_id platform = device_value<cl_platform_id>(device_, CL_DEVICE_PLATFORM);
    const cl_context_properties props[] = {CL_GL_CONTEXT_KHR, cl_context_properties(options.gl.glx_context),
                                           CL_GLX_DISPLAY_KHR, cl_context_properties(options.gl.x11_display),
                                           CL_CONTEXT_PLATFORM, cl_context_properties(platform), 0};
    context_ = ClContextHandle(clCreateContext(props, 1, &device_, nullptr, nullptr, &rc));
  } else {
    context_ = ClContextHandle(clCreateContext(nullptr, 1, &device_, nullptr, nullptr, &rc));
  }
  cl_check(rc, "clCreateContext");
  queue_ = ClQueue(clCreateCommandQueue(context_.get(), device_, 0, &rc));
  cl_check(rc, "clCreateCommandQueue");
  packet_ = choose_packet(options.packet);
}

int parse_packet(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || !CU_PACKET_VALID(v))
    throw Error(what + " '" + text + "' must be 1, 4, 8 or 16 (rays per work-item)");
  return int(v);
}

namespace {

const char* target_name(int width) {
  return width == 16 ? "AVX-512" : width == 8 ? "AVX/AVX2" : "SSE/NEON";
}

}  // namespace

PacketChoice ClContext::choose_packet(int requested) {
  if (requested != 0) return {parse_packet(std::to_string(requested), "--packet"), "--packet"};
  if (const char* env = std::getenv("CLOSEUP_PACKET"); env && *env)
    return {parse_packet(env, "CLOSEUP_PACKET"), "CLOSEUP_PACKET"};
  if (!info_.is_cpu) return {1, "not a CPU: one ray per work-item"};
  // The device's reported native width follows the host it runs on, not the
  // CPU its compiler targets (PoCL reports 16 under POCL_KERNELLIB_NAME=avx2
  // on an AVX-512 host): ask the compiler itself, by the name of the one
  // kernel the probe program keeps (kernels/device_probe.cl).
  cl_program probe = program("device_probe.cl", "");
  size_t n_names = 0;
  CLOSEUP_CL(clGetProgramInfo(probe, CL_PROGRAM_KERNEL_NAMES, 0, nullptr, &n_names));
  std::string names(n_names, '\0');
  CLOSEUP_CL(clGetProgramInfo(probe, CL_PROGRAM_KERNEL_NAMES, n_names, names.data(), nullptr));
  const size_t at = names.find("width_");
  const int width = at == std::string::npos ? 0 : std::atoi(names.c_str() + at + 6);
  if (CU_PACKET_VALID(width) && width > 1)
    return {width, std::string("compiler target has ") + target_name(width)};
  const cl_uint n = info_.native_float_width;
  const int w = n >= 16 ? 16 : n >= 8 ? 8 : n >= 4 ? 4 : 1;
  return {w, "native float vector width " + std::to_string(n)};
}

std::string kernel_source(const std::string& file) {
  const auto& files = embedded_kernel_files();
  // Headers guard themselves, so a file is expanded wherever it is included:
  // the lane-generic bodies (kernels/shared/lanes.h) are included once per
  // lane width. `expanding` holds the files being expanded, to refuse a cycle.
  std::set<std::string> expanding;
  std::function<std::string(const std::string&)> expand = [&](const std::string& name) {
    auto it = files.find(name);
    if (it == files.end()) throw Error("kernel file '" + name + "' is not embedded in this build");
    if (!expanding.insert(name).second) throw Error("kernel file '" + name + "' includes itself");
    std::istringstream in(it->second);
    std::string line, out;
    while (std::getline(in, line)) {
      const auto pos = line.find("#include \"");
      if (pos != std::string::npos && line.find_first_not_of(" \t") == pos) {
        const auto start = pos + 10, end = line.find('"', start);
        std::string inc = line.substr(start, end - start);
        // Includes are relative to kernels/ (pass files) or kernels/shared/.
        if (!files.count(inc) && files.count("shared/" + inc)) inc = "shared/" + inc;
        out += expand(inc);
        continue;
      }
      out += line;
      out += '\n';
    }
    expanding.erase(name);
    return out;
  };
  return expand(file);
}

namespace {

// Sends what the process writes to stderr (fd 2, so also what libraries
// print from C) to a temporary file while in scope; finish() restores
// stderr and returns the text.
class StderrCapture {
 public:
  StderrCapture() {
    std::fflush(stderr);
    file_ = std::tmpfile();
    if (!file_) return;
    saved_ = dup(2);
    if (saved_ < 0 || dup2(fileno(file_), 2) < 0) restore();
  }
  ~StderrCapture() { finish(); }
  std::string finish() {
    if (!file_) return text_;
    std::fflush(stderr);
    restore();
    std::rewind(file_);
    char buf[4096];
    size_t got = 0;
    while ((got = std::fread(buf, 1, sizeof buf, file_)) > 0) text_.append(buf, got);
    std::fclose(file_);
    file_ = nullptr;
    while (!text_.empty() && std::isspace(static_cast<unsigned char>(text_.back()))) text_.pop_back();
    return text_;
  }

 private:
  void restore() {
    if (saved_ >= 0) {
      dup2(saved_, 2);
      close(saved_);
      saved_ = -1;
    }
  }
  std::FILE* file_ = nullptr;
  int saved_ = -1;
  std::string text_;
};

// A successful build's log: on stderr with --verbose, else appended to the
// build log file (best effort: a log that cannot be written is dropped, a
// successful run stays quiet).
void report_build_log(const std::string& what, const std::string& log, bool verbose) {
  if (verbose) {
    std::fprintf(stderr, "closeup: build log of %s:\n%s\n", what.c_str(), log.c_str());
    return;
  }
  const std::string path = build_log_path();
  if (path.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
  std::ofstream out(path, std::ios::app);
  if (out) out << "== " << what << "\n" << log << "\n";
}

}  // namespace

std::string build_log_path() {
  if (const char* p = std::getenv("CLOSEUP_BUILD_LOG"); p && *p) return p;
  if (const char* p = std::getenv("XDG_CACHE_HOME"); p && *p) return std::string(p) + "/closeup/build.log";
  if (const char* p = std::getenv("HOME"); p && *p) return std::string(p) + "/.cache/closeup/build.log";
  return "";
}

namespace {

// Builds `prog` for `device` (checked, the compiler's log reported as a
// successful build's log or thrown with the error).
void build(cl_program prog, cl_device_id device, const std::string& options, const std::string& what, bool verbose) {
  std::string printed;  // what the compiler wrote to stderr itself (PoCL's clang does)
  cl_int rc = CL_SUCCESS;
  {
    StderrCapture capture;
    rc = clBuildProgram(prog, 1, &device, options.c_str(), nullptr, nullptr);
    printed = capture.finish();
  }
  size_t n = 0;
  clGetProgramBuildInfo(prog, device, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
  std::string log(n, '\0');
  clGetProgramBuildInfo(prog, device, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
  while (!log.empty() && (log.back() == '\0' || std::isspace(static_cast<unsigned char>(log.back())))) log.pop_back();
  if (!printed.empty()) log += (log.empty() ? "" : "\n") + printed;
  if (rc != CL_SUCCESS) {
    // One line: the log's newlines become '|'.
    for (char& c : log)
      if (c == '\n') c = '|';
    throw Error("OpenCL call failed: " + what + ": " + cl_error_name(rc) + "; build log: " + log);
  }
  if (!log.empty()) report_build_log(what, log, verbose);
}

// The program's binary for its one device (empty where the driver has none).
std::vector<unsigned char> program_binary(cl_program prog) {
  size_t size = 0;
  if (clGetProgramInfo(prog, CL_PROGRAM_BINARY_SIZES, sizeof size, &size, nullptr) != CL_SUCCESS || size == 0) return {};
  std::vector<unsigned char> binary(size);
  unsigned char* data = binary.data();
  if (clGetProgramInfo(prog, CL_PROGRAM_BINARIES, sizeof data, &data, nullptr) != CL_SUCCESS) return {};
  return binary;
}

}  // namespace

cl_program ClContext::program(const std::string& file, const std::string& options) {
  const std::string source = kernel_source(file);
  const std::string full_options = options + " -cl-std=CL1.2";
  const std::string key = info_.platform + "|" + info_.name + "|" + full_options + "|" +
                          std::to_string(std::hash<std::string>{}(source));
  {
    std::lock_guard<std::mutex> lock(programs_mutex_);
    auto it = programs_.find(key);
    if (it != programs_.end()) return it->second.get();
  }
  const std::string what = "clBuildProgram(" + file + " " + options + ")";
  // A binary kept by an earlier process (program_cache.h), made by this
  // driver from this very source and these options; else from source.
  const std::string disk_key = info_.platform + "|" + info_.name + "|" + info_.version + "|" +
                               device_string(device_, CL_DRIVER_VERSION) + "|" + full_options + "|" + source;
  const ProgramCache cache;
  cl_int rc = CL_SUCCESS;
  if (const auto binary = cache.load(disk_key)) {
    const unsigned char* data = binary->data();
    const size_t len = binary->size();
    cl_int status = CL_SUCCESS;
    ClProgram prog(clCreateProgramWithBinary(context_.get(), 1, &device_, &len, &data, &status, &rc));
    if (rc == CL_SUCCESS && status == CL_SUCCESS) {
      try {
        build(prog.get(), device_, full_options, what + " on " + info_.name, verbose_);
        std::lock_guard<std::mutex> lock(programs_mutex_);
        return programs_.emplace(key, prog).first->second.get();
      } catch (const Error&) {
        // A binary the driver no longer takes: built from source below.
      }
    }
  }
  const char* text = source.c_str();
  const size_t len = source.size();
  ClProgram prog(clCreateProgramWithSource(context_.get(), 1, &text, &len, &rc));
  cl_check(rc, "clCreateProgramWithSource");
  build(prog.get(), device_, full_options, what + " on " + info_.name, verbose_);
  if (!options_.defer_binaries) cache.store(disk_key, program_binary(prog.get()));
  std::lock_guard<std::mutex> lock(programs_mutex_);
  const auto [it, added] = programs_.emplace(key, prog);
  if (added && options_.defer_binaries) unstored_.emplace_back(disk_key, prog);
  return it->second.get();
}

void ClContext::store_binaries() {
  std::vector<std::pair<std::string, ClProgram>> todo;
  {
    std::lock_guard<std::mutex> lock(programs_mutex_);
    todo.swap(unstored_);
  }
  const ProgramCache cache;
  for (const auto& [disk_key, prog] : todo) cache.store(disk_key, program_binary(prog.get()));
}

ClKernel ClContext::kernel(const std::string& file, const std::string& options, const char* name) {
  cl_program p = program(file, options);
  cl_int rc = CL_SUCCESS;
  ClKernel k(clCreateKernel(p, name, &rc));
  cl_check(rc, "clCreateKernel");
  return k;
}

ClMem ClContext::buffer(cl_mem_flags flags, size_t bytes, const void* host) {
  if (bytes == 0) bytes = 16;  // OpenCL forbids empty buffers
  if (bytes > info_.max_alloc) {
    std::ostringstream s;
    s << "a device buffer of " << bytes / (1024.0 * 1024.0) << " MiB exceeds the device's max allocation of "
      << info_.max_alloc / (1024.0 * 1024.0) << " MiB (" << info_.name << ")";
    throw Error(s.str());
  }
  cl_int rc = CL_SUCCESS;
  if (host) flags |= CL_MEM_COPY_HOST_PTR;
  ClMem m(clCreateBuffer(context_.get(), flags, bytes, const_cast<void*>(host), &rc));
  cl_check(rc, "clCreateBuffer");
  if (host) uploaded_ += bytes;
  return m;
}

void ClContext::write(const ClMem& buf, size_t bytes, const void* data, size_t offset) {
  CLOSEUP_CL(clEnqueueWriteBuffer(queue_.get(), buf.get(), CL_TRUE, offset, bytes, data, 0, nullptr, nullptr));
  uploaded_ += bytes;
}

void ClContext::read(const ClMem& buf, size_t bytes, void* data, size_t offset) {
  CLOSEUP_CL(clEnqueueReadBuffer(queue_.get(), buf.get(), CL_TRUE, offset, bytes, data, 0, nullptr, nullptr));
  read_back_ += bytes;
}

void ClContext::read_uncounted(const ClMem& buf, size_t bytes, void* data) {
  CLOSEUP_CL(clEnqueueReadBuffer(queue_.get(), buf.get(), CL_TRUE, 0, bytes, data, 0, nullptr, nullptr));
}

void ClContext::finish() { CLOSEUP_CL(clFinish(queue_.get())); }

void ClContext::enqueue(cl_kernel k, cl_uint dims, const size_t* offset, const size_t* global, const size_t* local) {
  CLOSEUP_CL(clEnqueueNDRangeKernel(queue_.get(), k, dims, offset, global, local, 0, nullptr, nullptr));
  ++dispatches_;
}

ClMem ClContext::image_rgba8(int width, int height) {
  const cl_image_format format{CL_RGBA, CL_UNORM_INT8};
  cl_image_desc desc{};
  desc.image_type = CL_MEM_OBJECT_IMAGE2D;
  desc.image_width = size_t(width);
  desc.image_height = size_t(height);
  cl_int rc = CL_SUCCESS;
  ClMem m(clCreateImage(context_.get(), CL_MEM_WRITE_ONLY, &format, &desc, nullptr, &rc));
  cl_check(rc, "clCreateImage");
  return m;
}

void ClContext::read_image(const ClMem& image, int width, int height, void* rgba) {
  const size_t origin[3] = {0, 0, 0}, region[3] = {size_t(width), size_t(height), 1};
  CLOSEUP_CL(clEnqueueReadImage(queue_.get(), image.get(), CL_TRUE, origin, region, 0, 0, rgba, 0, nullptr, nullptr));
  read_back_ += size_t(width) * size_t(height) * 4;
}

void ClContext::read_image_rect(const ClMem& image, int x, int y, int w, int h, int row_pixels, uint8_t* rgba) {
  const size_t origin[3] = {size_t(x), size_t(y), 0}, region[3] = {size_t(w), size_t(h), 1};
  uint8_t* first = rgba + (size_t(y) * row_pixels + x) * 4;
  CLOSEUP_CL(clEnqueueReadImage(queue_.get(), image.get(), CL_TRUE, origin, region, size_t(row_pixels) * 4, 0, first, 0,
                                nullptr, nullptr));
  read_back_ += size_t(w) * size_t(h) * 4;
}

ClMem ClContext::image_from_gl_texture(unsigned texture) {
  constexpr cl_GLenum kGlTexture2D = 0x0DE1;  // GL_TEXTURE_2D, without the GL headers
  cl_int rc = CL_SUCCESS;
  ClMem m(clCreateFromGLTexture(context_.get(), CL_MEM_WRITE_ONLY, kGlTexture2D, 0, texture, &rc));
  cl_check(rc, "clCreateFromGLTexture");
  return m;
}

void ClContext::acquire_gl(const ClMem& image) {
  cl_mem m = image.get();
  CLOSEUP_CL(clEnqueueAcquireGLObjects(queue_.get(), 1, &m, 0, nullptr, nullptr));
}

void ClContext::release_gl(const ClMem& image) {
  cl_mem m = image.get();
  CLOSEUP_CL(clEnqueueReleaseGLObjects(queue_.get(), 1, &m, 0, nullptr, nullptr));
}

void ClGrowBuffer::write(ClContext& cl, const void* data, size_t bytes) {
  if (bytes > capacity_ || !mem_) {
    capacity_ = std::max<size_t>({64, bytes, 2 * capacity_});
    mem_ = cl.buffer(flags_, capacity_);
  }
  if (bytes > 0) cl.write(mem_, bytes, data);
}

void run_2d(ClContext& cl, cl_kernel k, size_t gx, size_t gy, size_t lx, size_t ly) {
  const size_t global[2] = {(gx + lx - 1) / lx * lx, (gy + ly - 1) / ly * ly};
  const size_t local[2] = {lx, ly};
  cl.enqueue(k, 2, nullptr, global, local);
  cl.finish();
}

}  // namespace closeup
