// Crash-safe writes, shown: `closeup render` is killed with SIGKILL at random
// moments while it writes an image, the raw outputs and a session, over an
// earlier complete set of the same files. After every kill each file must be
// either the earlier version, byte for byte, or a complete valid new one
// (the image and the EXRs read back at the right size, the session parses),
// never half-written: every writer goes through a temporary file and a
// rename (host/io/file_io.h).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "host/core/error.h"
#include "host/io/image_io.h"
#include "host/io/nifti_io.h"
#include "host/phantom/phantom.h"
#include "host/phantom/random.h"
#include "host/scene/session.h"
#include "tests/child_process.h"

#ifndef CLOSEUP_BINARY
#error "CLOSEUP_BINARY must name the built closeup program (tests/CMakeLists.txt)"
#endif

namespace fs = std::filesystem;
using namespace closeup;

namespace {

constexpr int kSize = 256;  // image side, px: small so that each run is short

std::string bytes_of(const fs::path& p) { return read_text(p); }

std::string session_text(double azimuth) {
  return R"({"closeup_session": 1, "volumes": [
      {"name": "CT", "path": "ct.nii.gz", "modality": "CT", "window": [-160, 240]},
      {"name": "PET", "path": "pet.nii.gz", "modality": "PT"}],
    "image": {"width": 256, "height": 256},
    "overview": {"reference": "PET", "view": "anterior", "azimuth": )" +
         std::to_string(azimuth) + R"(, "step": 1},
    "closeups": [
      {"kind": "3d", "volumes": ["CT"], "style": "mip", "center_mm": [0, 0, 0], "size_mm": 60},
      {"kind": "2d", "volumes": ["CT", "PET"], "style": "fused", "center_mm": [20, 0, 40], "size_mm": 60}]})";
}

// The outputs of one render, by name.
const std::vector<std::string> kOutputs = {"image.png",           "session.json",        "raw/overview_value.exr",
                                           "raw/overview_position.exr", "raw/overview_depth.exr",
                                           "raw/closeup_id.exr", "raw/closeups_rgba.exr"};

// Empty when `p` is a complete, valid output; else what is wrong.
std::string invalid(const fs::path& p, const std::string& name) {
  try {
    if (name == "session.json") {
      load_session(p.string());
      return "";
    }
    int w = 0, h = 0, c = 0;
    read_float_image(p.string(), w, h, c);
    if (w != kSize || h != kSize) return "size " + std::to_string(w) + "x" + std::to_string(h);
    return "";
  } catch (const Error& e) {
    return e.what();
  }
}

struct Fixture {
  fs::path dir;
  std::vector<std::string> args;
  std::vector<std::string> env;
  Fixture() {
    dir = fs::temp_directory_path() / ("closeup_kill_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir / "raw");
    const Phantom ph = make_phantom(0.25);
    save_nifti(ph.ct, (dir / "ct.nii.gz").string());
    save_nifti(ph.pet, (dir / "pet.nii.gz").string());
    const char* cache = std::getenv("POCL_CACHE_DIR");
    if (cache) env.push_back(std::string("POCL_CACHE_DIR=") + cache);
    args = {CLOSEUP_BINARY, "render", (dir / "in.json").string(), "--out", (dir / "image.png").string(),
            "--raw-out", (dir / "raw").string(), "--save-session", (dir / "session.json").string()};
  }
  ~Fixture() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  void write_input(double azimuth) {
    std::ofstream(dir / "in.json") << session_text(azimuth);
  }
  std::map<std::string, std::string> snapshot() const {
    std::map<std::string, std::string> m;
    for (const std::string& n : kOutputs) m[n] = fs::exists(dir / n) ? bytes_of(dir / n) : "";
    return m;
  }
};

// True once a writer has begun: a temporary file (".NAME.tmp-PID-N.EXT",
// host/io/file_io.cpp) exists in the output folders, or an output changed.
// Temporaries that killed runs left behind are not counted.
std::set<fs::path> temporaries(const Fixture& f) {
  std::set<fs::path> t;
  for (const fs::path& d : std::vector<fs::path>{f.dir, f.dir / "raw"}) {
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(d, ec))
      if (e.path().filename().string().find(".tmp-") != std::string::npos) t.insert(e.path());
  }
  return t;
}

bool writing(const Fixture& f, const std::map<std::string, fs::file_time_type>& before,
             const std::set<fs::path>& old_temps) {
  for (const fs::path& t : temporaries(f))
    if (!old_temps.count(t)) return true;
  for (const auto& [n, t] : before) {
    std::error_code ec;
    if (fs::last_write_time(f.dir / n, ec) != t) return true;
  }
  return false;
}

struct WatchedRun {
  double write_start_s = -1.0, end_s = 0.0;
  double last_output_s = -1.0;  // when the last output changed
  bool killed = false;
};

// Runs the render; with kill_after_s >= 0, SIGKILLs it that long after its
// writes began (or at its end, whichever comes first).
WatchedRun run_watching(const Fixture& f, double kill_after_s) {
  std::map<std::string, fs::file_time_type> before;
  for (const std::string& n : kOutputs) {
    std::error_code ec;
    before[n] = fs::last_write_time(f.dir / n, ec);
  }
  const std::set<fs::path> old_temps = temporaries(f);
  WatchedRun r;
  const auto t0 = std::chrono::steady_clock::now();
  auto now = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const pid_t pid = spawn_child(f.args, f.env, f.dir / "out.txt", f.dir / "err.txt");
  if (pid <= 0) return r;
  int status = 0;
  while (true) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (r.write_start_s < 0 && writing(f, before, old_temps)) r.write_start_s = now();
    if (r.write_start_s >= 0) {
      bool all = true;
      for (const auto& [n, t] : before) {
        std::error_code ec;
        all = all && fs::last_write_time(f.dir / n, ec) != t;
      }
      if (all && r.last_output_s < 0) r.last_output_s = now();
    }
    if (r.write_start_s >= 0 && kill_after_s >= 0 && now() >= r.write_start_s + kill_after_s) {
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &status, 0) < 0) {
      }
      break;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  r.end_s = now();
  r.killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
  return r;
}

}  // namespace

TEST(KillDuringWrites, EveryFileIsTheOldOrACompleteNewOne) {
  Fixture f;
  // A complete first set of outputs, and how long its writes take.
  f.write_input(0.0);
  const WatchedRun first = run_watching(f, -1.0);
  ASSERT_FALSE(first.killed);
  ASSERT_EQ(read_text(f.dir / "err.txt"), "");
  ASSERT_GE(first.write_start_s, 0.0) << "no write seen";
  ASSERT_GE(first.last_output_s, 0.0) << "not every output was rewritten";
  const double window_s = std::max(first.last_output_s - first.write_start_s, 0.001);
  std::map<std::string, std::string> old = f.snapshot();
  for (const std::string& n : kOutputs) ASSERT_EQ(invalid(f.dir / n, n), "") << n;

  // Each run writes a different image (another azimuth) and is killed at a
  // random moment of its writes: from just after the first temporary file
  // appears to a little past the time the first run's writes took.
  SplitMix64 rng(20261216);
  int killed = 0, mixed = 0, completed = 0, untouched = 0;
  const int kills = 10;
  for (int k = 0; k < kills; ++k) {
    f.write_input(10.0 * (k + 1));
    const double after = rng.uniform(0.0, 1.2) * window_s;
    const WatchedRun r = run_watching(f, after);
    killed += r.killed;
    completed += !r.killed;
    int changed = 0;
    for (const std::string& n : kOutputs) {
      const fs::path p = f.dir / n;
      ASSERT_TRUE(fs::exists(p)) << n << " vanished after the kill " << after << " s into the writes";
      const std::string now = bytes_of(p);
      if (now == old[n]) continue;  // the earlier version, intact
      ++changed;
      EXPECT_EQ(invalid(p, n), "") << n << " is half-written after the kill " << after << " s into the writes";
      old[n] = now;
    }
    mixed += changed > 0 && changed < int(kOutputs.size());
    untouched += changed == 0;
  }
  std::printf("writes take %.3f s of a %.2f s run; %d kills: %d left some files new and some old, %d left all old; "
              "%d runs finished first\n",
              window_s, first.end_s, killed, mixed, untouched, completed);
  // The kills must have landed amid the writes for the test to show anything.
  EXPECT_GT(mixed, 0);
}
