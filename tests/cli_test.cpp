// The closeup program as a user meets it: build/closeup runs as a child
// process (posix_spawn, stdout and stderr to files) on small inputs written at
// test time. Every bad input must give exactly one line on stderr, starting
// with "closeup: error: " and naming what was wrong, and a non-zero exit, never
// a signal; good inputs must exit 0 and write what they promise.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/gpu/cl_runtime.h"
#include "host/io/image_io.h"
#include "host/io/nifti_io.h"
#include "host/phantom/follow_up.h"
#include "host/phantom/phantom.h"
#include "host/io/transform_io.h"
#include "host/core/volume.h"
#include "tests/child_process.h"
#include "tests/dicom_writer.h"
#include "tests/nifti_writer.h"

#ifndef CLOSEUP_BINARY
#error "CLOSEUP_BINARY must name the built closeup program (tests/CMakeLists.txt)"
#endif

namespace closeup {
namespace {

namespace fs = std::filesystem;

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << text;
  ASSERT_TRUE(f.good()) << p;
}

using RunResult = ChildResult;

// Runs build/closeup with `args`, stdout and stderr captured in files under
// `dir`. The child inherits the environment (POCL_CACHE_DIR), with the
// "NAME=value" entries of `env` added or replacing.
RunResult run_closeup(const fs::path& dir, const std::vector<std::string>& args,
                      const std::vector<std::string>& env = {}) {
  static int counter = 0;
  const std::string tag = std::to_string(counter++);
  std::vector<std::string> argv{CLOSEUP_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_child(argv, env, dir / ("stdout_" + tag + ".txt"), dir / ("stderr_" + tag + ".txt"));
}

std::string describe(const std::vector<std::string>& args, const RunResult& r) {
  std::string cmd = "closeup";
  for (const auto& a : args) cmd += " " + a;
  return cmd + "\n  exited " + (r.exited ? std::to_string(r.exit_code) : "by signal " + std::to_string(r.signal)) +
         "\n  stderr: [" + r.err + "]\n  stdout: [" + r.out + "]";
}

// The contract for bad input: an ordinary non-zero exit and exactly one
// stderr line "closeup: error: ..." that contains every one of `names`.
void expect_one_error(const fs::path& dir, const std::vector<std::string>& args,
                      const std::vector<std::string>& names) {
  const RunResult r = run_closeup(dir, args);
  const std::string what = describe(args, r);
  EXPECT_TRUE(r.exited) << what;
  EXPECT_NE(r.exit_code, 0) << what;
  ASSERT_FALSE(r.err.empty()) << what;
  EXPECT_EQ(r.err.back(), '\n') << what;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line\n" << what;
  EXPECT_EQ(r.err.rfind("closeup: error: ", 0), 0u) << what;
  for (const std::string& n : names) EXPECT_NE(r.err.find(n), std::string::npos) << "no '" << n << "' in\n" << what;
}

// A good run: exit 0 and nothing on stderr.
RunResult expect_success(const fs::path& dir, const std::vector<std::string>& args,
                         const std::vector<std::string>& env = {}) {
  RunResult r = run_closeup(dir, args, env);
  const std::string what = describe(args, r);
  EXPECT_TRUE(r.exited) << what;
  EXPECT_EQ(r.exit_code, 0) << what;
  EXPECT_EQ(r.err, "") << what;
  return r;
}

// A tiny valid volume (4x3x2 voxels, 2 mm spacing) for the file-error cases.
Volume tiny_volume() {
  std::vector<uint16_t> v(4 * 3 * 2);
  for (size_t i = 0; i < v.size(); ++i) v[i] = uint16_t(10 * i);
  glm::dmat4 a(2.0);
  a[3] = glm::dvec4(-4, -3, -2, 1);
  return make_volume("tiny", Modality::PT, {4, 3, 2}, a, v.data());
}

class Cli : public ::testing::Test {
 protected:
  // One PET phantom (scale 0.125: 16x16x20 voxels) for every test.
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::path(::testing::TempDir()) / ("closeup_cli_" + std::to_string(getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    pet_ = new Volume(make_phantom(0.125).pet);
    pet_path_ = new std::string((*root_ / "pet.nii").string());
    save_nifti(*pet_, *pet_path_);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*root_, ec);
    delete root_;
    delete pet_;
    delete pet_path_;
  }
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = *root_ / info->name();
    fs::create_directories(dir_);
  }
  void error(const std::vector<std::string>& args, const std::vector<std::string>& names) {
    expect_one_error(dir_, args, names);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  // "PET=<phantom pet>" for --volume.
  static std::string pet_spec() { return "PET=" + *pet_path_; }
  // A valid render command line with `extra` options added.
  std::vector<std::string> render_args(std::vector<std::string> extra) const {
    std::vector<std::string> a{"render", "--volume", pet_spec(), "--reference", "PET", "--out", file("a.png")};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }

  // A session with one PET volume, one 3D MIP closeup on the chest lesion and
  // one axial 2D slice, 64x48 px.
  std::string session_json(const std::string& pet_path, const std::string& importance = "0.8") const {
    nlohmann::json j;
    j["closeup_session"] = 1;
    j["volumes"] = {{{"name", "PET"}, {"path", pet_path}, {"modality", "PT"}}};
    j["image"] = {{"width", 64}, {"height", 48}};
    j["overview"] = {{"reference", "PET"}};
    j["closeups"] = nlohmann::json::array();
    j["closeups"].push_back(nlohmann::json::parse(R"({"kind": "3d", "volumes": ["PET"], "style": "mip",
        "center_mm": [0, 0, 0], "size_mm": 80})"));
    j["closeups"][0]["importance"] = nlohmann::json::parse(importance);
    j["closeups"].push_back(nlohmann::json::parse(R"({"kind": "2d", "volumes": ["PET"], "style": "slice",
        "alignment": "axial", "center_mm": [0, 0, -40], "size_mm": 100, "importance": 0.5})"));
    return j.dump(2);
  }

  static fs::path* root_;
  static Volume* pet_;
  static std::string* pet_path_;
  fs::path dir_;
};

fs::path* Cli::root_ = nullptr;
Volume* Cli::pet_ = nullptr;
std::string* Cli::pet_path_ = nullptr;

// ---- bad input: files ---------------------------------------------------------

TEST_F(Cli, MissingVolumeFile) {
  const std::string missing = file("no_such.nii");
  error({"render", "--volume", "PET=" + missing, "--reference", "PET", "--out", file("a.png")}, {missing});
}

// A volume that no view shows is never loaded; its path must still exist.
TEST_F(Cli, MissingUnusedVolumeFile) {
  const std::string missing = file("ct_missing.nii");
  error({"render", "--volume", pet_spec(), "--volume", "CT=" + missing, "--reference", "PET", "--size", "8x8",
         "--out", file("a.png")},
        {missing});
}

TEST_F(Cli, DirectoryAsNifti) {
  const std::string d = file("folder.nii");
  fs::create_directories(d);
  error({"render", "--volume", "PET=" + d, "--reference", "PET", "--out", file("a.png")}, {d});
}

TEST_F(Cli, TruncatedNifti) {
  const std::string p = file("cut.nii");
  save_nifti(tiny_volume(), p);
  const auto full = fs::file_size(p);
  ASSERT_GT(full, 540u + 16u);
  // Header complete, voxel data cut short; then the header itself cut short.
  fs::resize_file(p, full - 16);
  error({"render", "--volume", "PET=" + p, "--reference", "PET", "--out", file("a.png")}, {p});
  fs::resize_file(p, 200);
  error({"render", "--volume", "PET=" + p, "--reference", "PET", "--out", file("a.png")}, {p});
}

TEST_F(Cli, TextFileAsNifti) {
  const std::string p = file("notes.nii");
  write_text(p, "this is not a NIfTI file, just some text that is long enough to fill a header or two. "
                "It goes on for a while so that a 348-byte read does not simply stop at the end of the "
                "file but sees text where the header fields should be: sizeof_hdr, dim, datatype and "
                "the magic string that every NIfTI-1 file carries at offset 344 of its header block.\n");
  error({"render", "--volume", "PET=" + p, "--reference", "PET", "--out", file("a.png")}, {p});
}

TEST_F(Cli, SingularSform) {
  NiftiRawSpec spec;
  spec.dims = {4, 3, 2};
  spec.set_voxels(std::vector<uint16_t>(24, 7));
  spec.sform_code = 1;
  spec.sform = glm::dmat4(2.0);
  spec.sform[1] = glm::dvec4(0.0);  // j column zero: no inverse
  const std::string p = file("singular.nii");
  write_nifti_raw(p, spec);
  error({"render", "--volume", "PET=" + p, "--reference", "PET", "--out", file("a.png")}, {p});
}

// ---- bad input: options -------------------------------------------------------

TEST_F(Cli, UnknownViewAndLut) {
  error(render_args({"--view", "sideways"}), {"sideways"});
  error(render_args({"--lut", "plasma"}), {"plasma"});
  error(render_args({"--mip", "fast"}), {"MIP mode", "fast"});
}

TEST_F(Cli, ReferenceNamesNoVolume) {
  error({"render", "--volume", pet_spec(), "--reference", "CT", "--out", file("a.png")}, {"--reference", "'CT'"});
}

TEST_F(Cli, VolumeWithoutEquals) {
  error({"render", "--volume", *pet_path_, "--reference", "PET", "--out", file("a.png")}, {"--volume", *pet_path_});
}

TEST_F(Cli, ZeroImageSize) {
  error(render_args({"--size", "0x10"}), {"--size", "0x10"});
  error(render_args({"--size", "0x0"}), {"--size", "0x0"});
  error(render_args({"--size", "64"}), {"--size", "'64'"});
  error(render_args({"--size", "-4x8"}), {"--size", "-4x8"});
}

// Beyond what the device can hold: refused with a message, before anything is
// allocated (100000^2 px would be 160 GB of overview buffers).
TEST_F(Cli, ImageSizeBeyondDeviceLimits) {
  error(render_args({"--size", "100000x100000"}), {"100000x100000"});
  // The largest 2D image the device takes, where one frame's buffers (about
  // 50 B/px on the device, as much again on the host) exceed its memory, as
  // on PoCL (16384^2 px: 13 GiB device + 18 GiB host > 22 GiB).
  const DeviceInfo d = choose_device("");
  const int w = int(std::min<size_t>(d.image2d_max_width, 1 << 20));
  const int h = int(std::min<size_t>(d.image2d_max_height, 1 << 20));
  const double frame_bytes = double(w) * h * (d.is_cpu ? 120.0 : 50.0);
  if (frame_bytes > double(d.global_mem)) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    error(render_args({"--size", size}), {size});
  }
}

TEST_F(Cli, BadNumbers) {
  error(render_args({"--azimuth", "north"}), {"--azimuth", "north"});
  error(render_args({"--azimuth", "nan"}), {"--azimuth", "nan"});
  error(render_args({"--window", "5,5"}), {"--window", "5,5"});
  error(render_args({"--window", "9,2"}), {"--window", "9,2"});
  error(render_args({"--window", "1"}), {"--window", "'1'"});
  error(render_args({"--fov-mm", "0"}), {"--fov-mm"});
}

TEST_F(Cli, UnknownOptionAndCommand) {
  error(render_args({"--colour", "red"}), {"--colour"});
  error({"paint", "--out", file("a.png")}, {"'paint'"});
  error(render_args({"--out"}), {"--out"});  // a valued option without its value
}

TEST_F(Cli, LayoutWithoutArguments) { error({"layout"}, {"layout", "SESSION.json"}); }

// ---- bad input: session files -------------------------------------------------

TEST_F(Cli, MalformedSessionJson) {
  const std::string s = file("bad.json");
  write_text(s, "{\"closeup_session\": 1, \"volumes\": [\n");
  error({"render", s, "--out", file("a.png")}, {s});
  error({"layout", s, "--report"}, {s});
}

TEST_F(Cli, SessionWithMissingVolumeFile) {
  const std::string s = file("missing.json"), missing = file("gone.nii");
  write_text(s, session_json(missing));
  error({"render", s, "--out", file("a.png")}, {s, "gone.nii"});
}

TEST_F(Cli, SessionValueOutOfRange) {
  const std::string s = file("range.json");
  write_text(s, session_json(*pet_path_, "2"));
  error({"render", s, "--out", file("a.png")}, {s, "closeups[0].importance"});
}

// The viewer's command line: every bad input fails before a window opens.
TEST_F(Cli, ViewBadSessionAndReplay) {
  const std::string bad = file("bad.json");
  write_text(bad, "{\"closeup_session\": 1, \"volumes\": [\n");
  error({"view", bad}, {bad});
  const std::string good = file("good.json"), events = file("events.jsonl");
  write_text(good, session_json(*pet_path_));
  write_text(events, "{\"type\":\"move\",\"x\":1,\"y\":2}\n{\"type\":\"press\",\"x\":1,\"y\":2}\n");
  error({"view", good, "--replay", events}, {"events.jsonl:2:", "button"});
  error({"view", good, "--replay", file("none.jsonl")}, {"none.jsonl"});
  error({"view", good, "--screenshot", file("a.png")}, {"--replay"});
  error({"view", good, "--volume", pet_spec()}, {"not both"});
}

// Without an X display the viewer says so in one line.
TEST_F(Cli, ViewWithoutDisplay) {
  const std::string good = file("good.json");
  write_text(good, session_json(*pet_path_));
  const RunResult r = run_closeup(dir_, {"view", good}, {"DISPLAY=", "WAYLAND_DISPLAY="});
  const std::string what = describe({"view", good}, r);
  EXPECT_TRUE(r.exited) << what;
  EXPECT_NE(r.exit_code, 0) << what;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << what;
  EXPECT_EQ(r.err.rfind("closeup: error: cannot open", 0), 0u) << what;
}

// ---- good input ---------------------------------------------------------------

TEST_F(Cli, DevicesListsAtLeastOne) {
  const RunResult r = expect_success(dir_, {"devices"});
  // Each device starts with "P:D  name".
  EXPECT_NE(r.out.find("0:0  "), std::string::npos) << r.out;
}

// ---- per-device packets, quiet builds ---------------------------------------------

// The CPU feature (/proc/cpuinfo flag) that code for each of PoCL's x86-64
// kernel library variants needs, and the packet width its compiler target
// implies (its float vector width).
struct CpuTarget {
  const char* kernellib;  // POCL_KERNELLIB_NAME
  const char* flag;       // needed in /proc/cpuinfo ("" = none)
  int packet;
};
constexpr CpuTarget kCpuTargets[] = {{"avx512", "avx512f", 16}, {"avx2", "avx2", 8},  {"avx_f16c", "f16c", 8},
                                     {"avx_fma4", "fma4", 8},     {"avx", "avx", 8},    {"sse41", "sse4_1", 4},
                                     {"ssse3", "ssse3", 4},       {"sse2", "sse2", 4}};

bool cpu_has(const std::string& flag) {
  const std::string info = read_text("/proc/cpuinfo");
  const auto at = info.find("\nflags");
  if (at == std::string::npos) return false;
  const std::string line = info.substr(at, info.find('\n', at + 1) - at) + " ";
  return line.find(" " + flag + " ") != std::string::npos;
}

bool pocl_has_kernellib(const std::string& name) {
  for (const char* dir : {"/usr/share/pocl", "/usr/lib/x86_64-linux-gnu/pocl"})
    if (fs::exists(fs::path(dir) / ("kernel-x86_64-pc-linux-gnu-" + name + ".bc"))) return true;
  return false;
}

bool cpu_runs(const CpuTarget& t) { return pocl_has_kernellib(t.kernellib) && (!*t.flag || cpu_has(t.flag)); }

// The packet width of the target PoCL picks by default: $POCL_KERNELLIB_NAME
// where it names one, else the widest this CPU runs (the table's order);
// 0 when none is known.
int default_target_packet() {
  const char* chosen = std::getenv("POCL_KERNELLIB_NAME");
  for (const CpuTarget& t : kCpuTargets)
    if (cpu_runs(t) && (!chosen || std::strcmp(chosen, t.kernellib) == 0)) return t.packet;
  return 0;
}

// Every packet width, each with an empty kernel cache (a first run), prints
// nothing on stderr and draws the same picture as one ray per work-item; a
// width the CPU does not have (16 on an AVX2 target) makes the compiler
// warn, and the warning goes to the build log file, not to the user. Where
// the default target is narrower than 16 its 16-wide run shows that route;
// on an AVX-512 target a 16-wide run on the AVX2 target does.
TEST_F(Cli, QuietFirstRunAtEveryPacketWidth) {
  const std::string log = file("build.log");
  std::vector<float> first;
  for (int packet : {1, 4, 8, 16}) {
    SCOPED_TRACE("packet " + std::to_string(packet));
    const std::string width = std::to_string(packet);
    const std::string cache = file("cache-" + width), png = file("packet-" + width + ".png");
    expect_success(dir_, {"render", "--volume", pet_spec(), "--reference", "PET", "--size", "40x30", "--packet",
                          width, "--out", png},
                   {"POCL_CACHE_DIR=" + cache, "CLOSEUP_BUILD_LOG=" + log});
    int w = 0, h = 0, c = 0;
    const std::vector<float> img = read_float_image(png, w, h, c);
    ASSERT_EQ(img.size(), size_t(40 * 30 * 4));
    if (first.empty()) first = img;
    double worst = 0;
    for (size_t i = 0; i < img.size(); ++i) worst = std::max(worst, double(std::abs(img[i] - first[i])));
    EXPECT_LE(worst, 1.0 / 255.0 + 1e-6) << "packet " << packet << " differs from packet 1";
  }
  const int native = default_target_packet();
  if (native == 0 || native == 16) {
    if (!cpu_has("avx2") || !pocl_has_kernellib("avx2")) GTEST_SKIP() << "no AVX2 target to check the warning route";
    fs::remove(log);
    expect_success(dir_, render_args({"--size", "40x30", "--packet", "16"}),
                   {"POCL_CACHE_DIR=" + file("cache-avx2"), "POCL_KERNELLIB_NAME=avx2", "CLOSEUP_BUILD_LOG=" + log});
  }
  EXPECT_NE(read_text(log).find("changes the ABI"), std::string::npos)
      << "16-wide packets on a narrower target should have warned into " << log;
}

// On every CPU target PoCL offers (that this CPU can run), the device's
// packet choice follows the target's vector width and its kernels build
// without a single warning: with --verbose, a build log would be on stderr.
TEST_F(Cli, KernelsBuildWithoutWarningsOnEveryCpuTarget) {
  int checked = 0;
  for (const CpuTarget& t : kCpuTargets) {
    if (!cpu_runs(t)) continue;
    SCOPED_TRACE(t.kernellib);
    const std::vector<std::string> env{"POCL_CACHE_DIR=" + file(std::string("cache-") + t.kernellib),
                                       std::string("POCL_KERNELLIB_NAME=") + t.kernellib};
    const RunResult d = expect_success(dir_, {"devices"}, env);
    EXPECT_NE(d.out.find("packet " + std::to_string(t.packet) + " rays per work-item"), std::string::npos) << d.out;
    expect_success(dir_, render_args({"--size", "40x30", "--verbose"}), env);
    ++checked;
  }
  EXPECT_GT(checked, 0) << "no PoCL CPU target found to check";
}

TEST_F(Cli, BadPacketWidth) {
  error(render_args({"--packet", "3"}), {"--packet", "'3'", "1, 4, 8 or 16"});
  error(render_args({"--packet", "x"}), {"--packet", "'x'"});
  const RunResult r = run_closeup(dir_, render_args({}), {"CLOSEUP_PACKET=32"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("CLOSEUP_PACKET '32'"), std::string::npos) << r.err;
}

// The overview of a view wider than the volume: NaN exactly where the ray
// misses the volume's box, data values everywhere else.
TEST_F(Cli, RenderOverviewWritesImageAndRawOutputs) {
  const int W = 64, H = 48;
  const Box3 box = pet_->world_bounds();
  const glm::dvec3 ext = box.hi - box.lo;
  const double fov = 2.0 * std::max(ext.x, ext.z);
  const std::string raw = file("raw");
  expect_success(dir_, render_args({"--size", "64x48", "--fov-mm", std::to_string(fov), "--raw-out", raw}));

  int w = 0, h = 0, c = 0;
  const std::vector<float> png = read_float_image(file("a.png"), w, h, c);
  EXPECT_EQ(w, W);
  EXPECT_EQ(h, H);
  EXPECT_EQ(c, 4);
  for (const char* name : {"overview_value.exr", "overview_position.exr", "overview_depth.exr", "closeup_id.exr",
                           "closeups_rgba.exr"})
    EXPECT_TRUE(fs::is_regular_file(fs::path(raw) / name)) << name;

  const std::vector<float> value = read_float_image((fs::path(raw) / "overview_value.exr").string(), w, h, c);
  ASSERT_EQ(w, W);
  ASSERT_EQ(h, H);
  ASSERT_EQ(c, 1);
  const std::vector<float> pos = read_float_image((fs::path(raw) / "overview_position.exr").string(), w, h, c);
  ASSERT_EQ(c, 3);
  ASSERT_EQ(pos.size(), size_t(W) * H * 3);

  // Anterior view (docs/design.md): forward (0,-1,0), up (0,0,1), right (-1,0,0),
  // centred on the box; a ray hits the box when its (x, z) lies inside it.
  const double s = fov / W;
  const glm::dvec3 ctr = box.center();
  // Range of the data; the float image and trilinear weights allow a tiny slack.
  // The phantom PET has an SUV factor, so the raw outputs are in SUV.
  ASSERT_GT(pet_->suv_factor, 0.0);
  const double lo = pet_->min_value() * pet_->suv_factor, hi = pet_->max_value() * pet_->suv_factor;
  const double slack = 1e-5 * (hi - lo) + 1e-6;
  // Pixel centres closer than this to the box outline are not judged.
  const double edge_mm = 1e-3;
  int hits = 0, misses = 0;
  for (int py = 0; py < H; ++py)
    for (int px = 0; px < W; ++px) {
      const double x = ctr.x - (px + 0.5 - W / 2.0) * s, z = ctr.z + (H / 2.0 - py - 0.5) * s;
      const double dx = std::min(x - box.lo.x, box.hi.x - x), dz = std::min(z - box.lo.z, box.hi.z - z);
      if (std::abs(dx) < edge_mm || std::abs(dz) < edge_mm) continue;
      const bool inside = dx > 0 && dz > 0;
      const size_t i = size_t(py) * W + px;
      const float v = value[i];
      if (inside) {
        ++hits;
        ASSERT_TRUE(std::isfinite(v)) << "pixel " << px << "," << py << " should hit the volume";
        EXPECT_GE(v, lo - slack) << px << "," << py;
        EXPECT_LE(v, hi + slack) << px << "," << py;
        EXPECT_TRUE(std::isfinite(pos[3 * i])) << px << "," << py;
      } else {
        ++misses;
        EXPECT_TRUE(std::isnan(v)) << "pixel " << px << "," << py << " misses the volume but has " << v;
        EXPECT_TRUE(std::isnan(pos[3 * i])) << px << "," << py;
      }
    }
  // The view is twice the volume's width: about a quarter of it hits.
  EXPECT_GT(hits, W * H / 8);
  EXPECT_GT(misses, W * H / 2);
  for (int corner : {0, W - 1, (H - 1) * W, H * W - 1}) EXPECT_TRUE(std::isnan(value[size_t(corner)])) << corner;
}

TEST_F(Cli, RenderSessionLayoutAndSaveSession) {
  const std::string s = file("s.json"), saved = file("saved.json"), laid = file("laid.json");
  write_text(s, session_json(*pet_path_));
  const RunResult r = expect_success(dir_, {"render", s, "--out", file("a.png"), "--save-session", saved});
  EXPECT_NE(r.out.find("layout of 2 closeups"), std::string::npos) << r.out;
  int w = 0, h = 0, c = 0;
  read_float_image(file("a.png"), w, h, c);
  EXPECT_EQ(w, 64);
  EXPECT_EQ(h, 48);

  // The saved session has every closeup laid out: a centre inside the image.
  const nlohmann::json j = nlohmann::json::parse(read_text(saved));
  ASSERT_EQ(j.at("closeups").size(), 2u);
  for (const auto& cu : j.at("closeups")) {
    ASSERT_TRUE(cu.contains("center_px")) << cu.dump();
    const auto& cp = cu.at("center_px");
    ASSERT_EQ(cp.size(), 2u);
    EXPECT_GE(cp[0].get<double>(), 0.0);
    EXPECT_LE(cp[0].get<double>(), 64.0);
    EXPECT_GE(cp[1].get<double>(), 0.0);
    EXPECT_LE(cp[1].get<double>(), 48.0);
  }

  const RunResult l = expect_success(dir_, {"layout", s, "--out", laid, "--report"});
  EXPECT_NE(l.out.find("\nlayout of 2 closeups"), std::string::npos) << l.out;
  EXPECT_TRUE(nlohmann::json::parse(read_text(laid)).at("closeups").at(0).contains("center_px"));
}

// ---- a PET reads in SUV from end to end ------------------------------------------

// A uniform 6x5x4 PET series (4 mm voxels) in Bq/ml with complete SUV tags:
// 72.5 kg, 370 MBq injected at 09:59:30, scan at 11:00:00 (3630 s), F-18.
std::vector<closeup_test::SliceSpec> uniform_pet(int16_t raw, bool weight) {
  std::vector<closeup_test::SliceSpec> out;
  for (int z = 0; z < 4; ++z) {
    closeup_test::SliceSpec p;
    p.series_uid = weight ? "1.2.826.0.1.3680043.2.1125.77.5" : "1.2.826.0.1.3680043.2.1125.77.6";
    p.modality = "PT";
    p.rows = 5;
    p.cols = 6;
    p.spacing = {4.0, 4.0};
    p.ipp = {-10, -8, -6 + 4.0 * z};
    p.slope = 1.0;
    p.intercept = 0.0;
    p.pixels.assign(30, raw);
    p.extra[{0x0054, 0x1001}] = {gdcm::VR::CS, "BQML"};
    p.extra[{0x0028, 0x0051}] = {gdcm::VR::CS, "ATTN\\DECY"};
    p.extra[{0x0054, 0x1102}] = {gdcm::VR::CS, "START"};
    if (weight) p.extra[{0x0010, 0x1030}] = {gdcm::VR::DS, "72.5"};
    p.extra[{0x0008, 0x0021}] = {gdcm::VR::DA, "20240131"};
    p.extra[{0x0008, 0x0031}] = {gdcm::VR::TM, "110000"};
    p.radiopharmaceutical[{0x0018, 0x1074}] = "370000000";
    p.radiopharmaceutical[{0x0018, 0x1075}] = "6586.2";
    p.radiopharmaceutical[{0x0018, 0x1072}] = "095930.00";
    out.push_back(p);
  }
  return out;
}

TEST_F(Cli, DicomPetWithSuvTagsReadsInSuv) {
  // Hand computation of the SUVbw factor: weight_g / (dose * 2^(-dt / T)).
  const double factor = 72500.0 / (370e6 * std::pow(2.0, -3630.0 / 6586.2));
  const int16_t raw = int16_t(std::lround(3.5 / factor));  // about SUV 3.5
  const double suv = raw * factor;
  const fs::path series = dir_ / "dicom" / "pet";
  fs::create_directories(series);
  const auto slices = uniform_pet(raw, true);
  for (size_t z = 0; z < slices.size(); ++z)
    closeup_test::write_slice(series / ("IM" + std::to_string(z)), slices[z]);
  const fs::path nosuv = dir_ / "dicom" / "pet_nosuv";
  fs::create_directories(nosuv);
  const auto bad = uniform_pet(raw, false);
  for (size_t z = 0; z < bad.size(); ++z) closeup_test::write_slice(nosuv / ("IM" + std::to_string(z)), bad[z]);

  // `closeup series` names the units each series will be shown in.
  const RunResult ls = expect_success(dir_, {"series", (dir_ / "dicom").string()});
  EXPECT_NE(ls.out.find("units: SUVbw"), std::string::npos) << ls.out;
  EXPECT_NE(ls.out.find("units: Bq/ml (no SUV: PatientWeight (0010,1030) missing)"), std::string::npos) << ls.out;

  // --window 0,7 is in SUV: the value half way up the window is mid-grey
  // under the PET overview's inverted grey; in Bq/ml it would be black.
  // 64 px: the overview's orientation marks stay clear of its centre.
  const int W = 64, H = 64;
  const std::string raw_dir = file("raw");
  const RunResult r = expect_success(dir_, {"render", "--volume", "PET=" + series.string(), "--reference", "PET",
                                            "--size", "64x64", "--window", "0,7", "--out", file("pet.png"),
                                            "--raw-out", raw_dir});
  EXPECT_EQ(r.out.find("note:"), std::string::npos) << r.out;  // it is in SUV: nothing to say
  int w = 0, h = 0, c = 0;
  const std::vector<float> value = read_float_image((fs::path(raw_dir) / "overview_value.exr").string(), w, h, c);
  ASSERT_EQ(size_t(w) * h * c, size_t(W) * H);
  int hits = 0;
  for (float v : value)
    if (std::isfinite(v)) {
      ++hits;
      ASSERT_NEAR(v, suv, 1e-5 * suv);
    }
  EXPECT_GT(hits, W * H / 10);
  const std::vector<float> png = read_float_image(file("pet.png"), w, h, c);
  const size_t centre = (size_t(H / 2) * W + W / 2) * size_t(c);
  ASSERT_TRUE(std::isfinite(value[size_t(H / 2) * W + W / 2]));
  EXPECT_NEAR(png[centre], 1.0 - suv / 7.0, 0.01);  // read_float_image gives 0..1
}

TEST_F(Cli, SulAndSuvBsaFromTheOptionAndTheSession) {
  // 72.5 kg, 1.85 m, male: SUL = SUVbw x LBM / weight with Janmahasatian's
  // LBM 9270 x 72.5 / (6680 + 216 x BMI); SUVbsa = SUVbw x BSA / weight with
  // Du Bois' BSA 0.007184 x 72.5^0.425 x 185^0.725 m^2.
  const double factor = 72500.0 / (370e6 * std::pow(2.0, -3630.0 / 6586.2));
  const int16_t raw = int16_t(std::lround(3.5 / factor));
  const double suv = raw * factor, bmi = 72.5 / (1.85 * 1.85);
  const double sul = suv * 9270.0 / (6680.0 + 216.0 * bmi);
  const double bsa = suv * 0.007184 * std::pow(72.5, 0.425) * std::pow(185.0, 0.725) * 1e4 / 72500.0;
  const fs::path series = dir_ / "dicom_sul" / "pet", bare = dir_ / "dicom_sul" / "pet_no_size";
  fs::create_directories(series);
  fs::create_directories(bare);
  auto slices = uniform_pet(raw, true);
  for (size_t z = 0; z < slices.size(); ++z) {
    closeup_test::write_slice(bare / ("IM" + std::to_string(z)), slices[z]);
    slices[z].extra[{0x0010, 0x1020}] = {gdcm::VR::DS, "1.85"};
    slices[z].extra[{0x0010, 0x0040}] = {gdcm::VR::CS, "M"};
    closeup_test::write_slice(series / ("IM" + std::to_string(z)), slices[z]);
  }
  const std::string raw_dir = file("raw_sul");
  const RunResult r = expect_success(dir_, {"render", "--volume", "PET=" + series.string(), "--reference", "PET",
                                            "--size", "32x32", "--suv", "lbm", "--out", file("sul.png"), "--raw-out",
                                            raw_dir});
  EXPECT_NE(r.out.find("note: PET 'PET' is shown in SUL"), std::string::npos) << r.out;
  int w = 0, h = 0, c = 0;
  int hits = 0;
  for (float v : read_float_image((fs::path(raw_dir) / "overview_value.exr").string(), w, h, c))
    if (std::isfinite(v)) {
      ++hits;
      ASSERT_NEAR(v, sul, 1e-5 * sul);
    }
  EXPECT_GT(hits, 0);
  // The session key: "suv": "bsa"; measure says the unit and gives SUVbsa.
  const std::string session = file("bsa.session.json");
  {
    std::ofstream f(session);
    f << R"({"closeup_session": 1, "suv": "bsa", "image": {"width": 32, "height": 32},
      "volumes": [{"name": "PET", "path": ")" << series.string() << R"(", "modality": "PT"}],
      "closeups": [{"kind": "3d", "volumes": ["PET"], "center_mm": [2, 0, 0], "size_mm": 8}]})";
  }
  const RunResult m = expect_success(dir_, {"measure", session, "--csv", file("bsa.csv")});
  EXPECT_NE(m.out.find("figures in SUVbsa"), std::string::npos) << m.out;
  std::ifstream csv(file("bsa.csv"));
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  ASSERT_EQ(std::count(row.begin(), row.end(), ','), 8) << row;
  const double suvmax = std::stod(row.substr(row.find("PET,") + 4));
  EXPECT_NEAR(suvmax, bsa, 0.0005 + 1e-4 * bsa) << row;
  // Without PatientSize, or with an unknown kind: one error naming it.
  expect_one_error(dir_, {"render", "--volume", "PET=" + bare.string(), "--reference", "PET", "--size", "16x16",
                          "--suv", "lbm", "--out", file("x.png")},
                   {"SUL", "PatientSize (0010,1020) missing"});
  expect_one_error(dir_, {"measure", session, "--suv", "lean"}, {"--suv 'lean'", "bw, lbm, lbm-james or bsa"});
}

TEST_F(Cli, WindowPresets) {
  // suv-0-10 is [0, 10] SUV: the same image as --window 0,10.
  const std::vector<std::string> base{"render", "--volume", pet_spec(), "--reference", "PET", "--size", "24x24"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  expect_success(dir_, with({"--window", "suv-0-10", "--out", file("p.png")}));
  expect_success(dir_, with({"--window", "0,10", "--out", file("n.png")}));
  int w = 0, h = 0, c = 0;
  const std::vector<float> p = read_float_image(file("p.png"), w, h, c);
  const std::vector<float> n = read_float_image(file("n.png"), w, h, c);
  ASSERT_EQ(p.size(), n.size());
  EXPECT_EQ(p, n);
  error(render_args({"--window", "lungs"}), {"--window", "unknown window preset 'lungs'", "soft-tissue (CT)",
                                             "suv-0-5 (PT)", "auto (any)"});
  error(render_args({"--window", "lung"}), {"--window", "window preset 'lung' is for CT, not PT"});
}

TEST_F(Cli, PetWithoutSuvSaysSoOnceOnStdout) {
  const std::string path = file("tiny_pet.nii");
  save_nifti(tiny_volume(), path);  // PT, no SUV factor
  const RunResult r = expect_success(dir_, {"render", "--volume", "PET=" + path, "--reference", "PET", "--size",
                                            "16x16", "--out", file("t.png")});
  const size_t at = r.out.find("note: PET 'PET' has no SUV factor");
  EXPECT_NE(at, std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("note:", at + 1), std::string::npos) << r.out;
}

}  // namespace
}  // namespace closeup

namespace closeup {
namespace {

TEST_F(Cli, PhantomFollowUpWritesTheSecondStudy) {
  const std::string dir = file("phantom");
  const RunResult r = expect_success(dir_, {"phantom", "--out", dir, "--scale", "0.25", "--follow-up"});
  EXPECT_NE(r.out.find("fu_ct.nii.gz"), std::string::npos) << r.out;
  // The follow-up scan: the same grids as the baseline, PET in Bq/ml with its own SUV factor.
  const Volume ct = load_nifti(dir + "/fu_ct.nii.gz", "CT"), pet = load_nifti(dir + "/fu_pet.nii.gz", "PET");
  const Phantom fu = make_follow_up_phantom(0.25);
  EXPECT_EQ(ct.dims, fu.ct.dims);
  EXPECT_EQ(ct.stored, fu.ct.stored);
  EXPECT_EQ(pet.units, "Bq/ml");
  EXPECT_NEAR(pet.suv_factor / fu.pet.suv_factor, 1.0, 1e-5);
  EXPECT_GT(std::fabs(pet.suv_factor / load_nifti(dir + "/pet.nii.gz", "PET").suv_factor - 1.0), 0.1);
  // Its true registration, readable as a transform, and the truth table.
  const glm::dmat4 t = load_transform(dir + "/fu_true_transform.tfm");
  const glm::dmat4 truth = follow_up_truth().follow_up_to_baseline;
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(t[c][k], truth[c][k], 1e-9);
  std::ifstream csv(dir + "/fu_truth.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("lesion,change,baseline_x_mm", 0), 0u);
  int lesions = 0;
  while (std::getline(csv, line)) lesions += line.rfind("patient,", 0) != 0 && line.rfind("transform,", 0) != 0;
  EXPECT_EQ(lesions, int(follow_up_truth().lesions.size()));
}

}  // namespace
}  // namespace closeup
