// The viewer end to end: a real X server (Xvfb, started here), the real
// `closeup view --replay ... --screenshot ... --save-session ...`, and the
// screenshot compared with `closeup render` of the saved session. The
// window's pixels are the frame's pixels (the overlay is hidden at the end
// of the replay), so the two must agree up to the PNG round trip: the
// thresholds allow a mean absolute difference under 2/255 and 1% of pixels
// off by more than 8/255 (any channel).
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include "host/frame/cine.h"
#include "host/frame/frame.h"
#include "host/phantom/demo_scene.h"
#include "host/phantom/phantom.h"
#include "host/scene/session.h"
#include "tests/child_process.h"
#include "tests/test_device.h"

#ifndef CLOSEUP_BINARY
#error "CLOSEUP_BINARY must name the built closeup program (tests/CMakeLists.txt)"
#endif


namespace closeup {
namespace {

namespace fs = std::filesystem;

using Ran = ChildResult;

Ran run(const std::vector<std::string>& args, const std::vector<std::string>& env, const fs::path& dir,
        const std::string& tag) {
  return run_child(args, env, dir / (tag + ".out"), dir / (tag + ".err"));
}

// Xvfb on a free display number, up for the lifetime of the object.
class Xvfb {
 public:
  explicit Xvfb(const fs::path& dir) {
    for (int n = 97; n < 160 && !pid_; ++n) {
      if (fs::exists("/tmp/.X11-unix/X" + std::to_string(n)) || fs::exists("/tmp/.X" + std::to_string(n) + "-lock"))
        continue;
      std::string d(":");
      d += std::to_string(n);
      const pid_t pid = spawn_child({"Xvfb", d, "-screen", "0", "1280x1024x24", "-nolisten", "tcp"}, {}, dir / "xvfb.out",
                              dir / "xvfb.err");
      if (!pid) return;
      // Up when its socket appears; gone (display taken meanwhile) when it exits.
      for (int i = 0; i < 200; ++i) {
        if (fs::exists("/tmp/.X11-unix/X" + std::to_string(n))) {
          pid_ = pid;
          display_ = d;
          break;
        }
        int status = 0;
        if (waitpid(pid, &status, WNOHANG) == pid) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      if (!pid_) {
        kill(pid, SIGTERM);
        waitpid(pid, nullptr, 0);
      }
    }
  }
  ~Xvfb() {
    if (pid_) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
  }
  const std::string& display() const { return display_; }

 private:
  pid_t pid_ = 0;
  std::string display_;
};

bool on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string p = path ? path : "/usr/bin:/bin";
  for (size_t at = 0; at <= p.size();) {
    const size_t end = std::min(p.find(':', at), p.size());
    if (fs::exists(fs::path(p.substr(at, end - at)) / name)) return true;
    at = end + 1;
  }
  return false;
}

std::vector<uint8_t> read_rgba(const fs::path& p, int& w, int& h) {
  auto in = OIIO::ImageInput::open(p.string());
  if (!in) return {};
  w = in->spec().width;
  h = in->spec().height;
  std::vector<uint8_t> px(size_t(w) * h * 4, 255);
  in->read_image(0, 0, 0, std::min(4, in->spec().nchannels), OIIO::TypeDesc::UINT8, px.data(), 4);
  return px;
}

std::string event(const std::string& type, glm::dvec2 p, const std::string& extra = "") {
  return "{\"type\":\"" + type + "\",\"x\":" + std::to_string(p.x) + ",\"y\":" + std::to_string(p.y) + extra + "}\n";
}

TEST(ViewerE2e, ReplayScreenshotMatchesRenderOfTheSavedSession) {
  // No X server is a failure, never a skip (the rule of tests/test_device.h):
  // CI must not pass without opening the viewer.
  ASSERT_TRUE(on_path("Xvfb")) << "Xvfb is not installed (apt-get install xvfb): no X server to open the viewer on";
  const fs::path dir = fs::temp_directory_path() / ("viewer_e2e_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Phantom ph = make_phantom(0.25);
  Scene scene = figure1_scene(ph, write_phantom_files(ph, (dir / "data").string(), false));
  scene.image = {256, 192};
  const fs::path session = dir / "scene.session.json";
  save_session(scene, session.string());

  // Where things are on the first frame, to aim the recorded input.
  FrameRenderer fr(test_context());
  const SceneVolumes vols = load_scene_volumes(scene);
  const Frame f = fr.render(scene, vols);
  auto center = [&](int i) { return *f.closeups[size_t(i)].center_px + 0.25; };
  auto id_at = [&](glm::dvec2 p) { return f.ids[size_t(p.y) * 256 + size_t(p.x)]; };
  for (int i : {0, 2, 3}) ASSERT_EQ(id_at(center(i)), i);
  glm::dvec2 hot(0.0);
  for (const Lesion& l : ph.lesions)
    if (l.name == "abdomen") hot = glm::floor(f.camera.project(l.center_mm)) + 0.5;
  ASSERT_EQ(id_at(hot), -1);

  std::string ev;
  ev += event("scroll", center(0), ",\"dy\":1");                       // magnify the throat closeup
  ev += event("press", center(0), ",\"button\":\"right\"");           // and turn it
  ev += event("move", center(0) + glm::dvec2(6, 3));
  ev += event("release", center(0) + glm::dvec2(6, 3), ",\"button\":\"right\"");
  ev += event("press", center(2), ",\"button\":\"left\"");            // select the abdomen closeup
  ev += event("release", center(2), ",\"button\":\"left\"");
  ev += "{\"type\":\"key\",\"key\":\"s\"}\n";                         // next style
  ev += "{\"type\":\"key\",\"key\":\"Enter\"}\n{\"type\":\"text\",\"text\":\" lesion 1\"}\n{\"type\":\"key\",\"key\":\"Enter\"}\n";
  ev += "{\"type\":\"key\",\"key\":\"h\"}\n{\"type\":\"wait_frames\",\"n\":2}\n{\"type\":\"key\",\"key\":\"h\"}\n";
  ev += event("press", center(3), ",\"button\":\"left\"");            // drag the bladder closeup
  for (int k = 1; k <= 4; ++k) ev += event("move", center(3) + glm::dvec2(0, -5.0 * k));
  ev += event("release", center(3) + glm::dvec2(0, -20), ",\"button\":\"left\"");
  ev += event("double_click", hot);                                    // a new PET closeup
  // The cine: three frames of the window's loop turn the overview three steps.
  ev += "{\"type\":\"key\",\"key\":\"Space\"}\n{\"type\":\"wait_frames\",\"n\":3}\n{\"type\":\"key\",\"key\":\"Space\"}\n";
  ev += "{\"type\":\"wait_frames\",\"n\":1}\n";
  const fs::path events = dir / "events.jsonl";
  { std::ofstream(events) << ev; }

  Xvfb x(dir);
  ASSERT_FALSE(x.display().empty()) << "Xvfb did not start: " << read_text(dir / "xvfb.err");
  const fs::path shot = dir / "shot.png", saved = dir / "saved.session.json", ref = dir / "ref.png";
  const Ran view = run({CLOSEUP_BINARY, "view", session.string(), "--replay", events.string(), "--screenshot",
                        shot.string(), "--save-session", saved.string()},
                       {"DISPLAY=" + x.display()}, dir, "view");
  ASSERT_EQ(view.exit_code, 0) << view.err;
  EXPECT_EQ(view.err, "");
  const Ran render = run({CLOSEUP_BINARY, "render", saved.string(), "--out", ref.string()}, {}, dir, "render");
  ASSERT_EQ(render.exit_code, 0) << render.err;

  // The session holds the replayed edits.
  const Scene s = load_session(saved.string());
  ASSERT_EQ(s.closeups.size(), scene.closeups.size() + 1);  // the demo's and the new one
  EXPECT_NEAR(s.closeups[0].size_mm, scene.closeups[0].size_mm * 0.85, 1e-9);
  EXPECT_NE(s.closeups[0].rotation, scene.closeups[0].rotation);
  EXPECT_NE(s.closeups[2].style3d, scene.closeups[2].style3d);
  EXPECT_EQ(s.closeups[2].annotation, scene.closeups[2].annotation + " lesion 1");
  EXPECT_TRUE(s.closeups[3].pinned);
  EXPECT_EQ(s.closeups.back().volumes, std::vector<std::string>{"PET"});  // the double-clicked one
  EXPECT_NEAR(s.overview.azimuth_deg, scene.overview.azimuth_deg + 3 * kCineStepDeg, 1e-9);

  int w = 0, h = 0, rw = 0, rh = 0;
  const std::vector<uint8_t> a = read_rgba(shot, w, h), b = read_rgba(ref, rw, rh);
  ASSERT_EQ(w, 256);
  ASSERT_EQ(h, 192);
  ASSERT_EQ(rw, w);
  ASSERT_EQ(rh, h);
  double sum = 0;
  int off = 0;
  for (size_t i = 0; i < size_t(w) * h; ++i) {
    int m = 0;
    for (int c = 0; c < 3; ++c) {
      const int d = std::abs(int(a[4 * i + c]) - int(b[4 * i + c]));
      sum += d;
      m = std::max(m, d);
    }
    off += m > 8;
  }
  const double mean = sum / (3.0 * w * h);
  EXPECT_LT(mean, 2.0) << "mean absolute difference (of 255)";
  EXPECT_LE(off, w * h / 100) << "pixels off by more than 8/255";
  if (!HasFailure()) {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
}

}  // namespace
}  // namespace closeup
