// `closeup cine SESSION.json --out FILE.mp4|FILE.gif [--frames N] [--degrees D]
// [--fps F] [--size WxH] [--png-dir DIR]`: the rotating overview MIP about the patient's long
// axis (world z: the azimuth turns), each frame's layout starting from the
// previous frame's screen domains so that closeups glide rather than jump,
// 3D closeups turning with the overview. Progress on stdout; figures: frames
// per second of rendering and the mean closeup displacement between frames.
// The file is an H.264 MP4 or a GIF with one palette for all frames
// (host/analysis/animation.h), by its extension. --png-dir also writes each
// frame as DIR/frame_NNN.png (exact: the GIF's colours are quantised to
// 256, the MP4's compressed).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "host/analysis/animation.h"
#include "host/app/cli_common.h"
#include "host/core/error.h"
#include "host/frame/cine.h"
#include "host/frame/frame.h"
#include "host/frame/scene_volumes.h"
#include "host/io/image_io.h"
#include "host/scene/session.h"

namespace closeup {

int cmd_cine(int argc, char** argv) {
  CliArgs a(argc, argv, 2, {"out", "frames", "degrees", "fps", "size", "png-dir", "suv", "device", "packet"}, {"verbose"});
  if (a.positional().size() != 1) throw Error("cine needs one SESSION.json");
  const auto out = a.get("out");
  if (!out) throw Error("cine needs --out FILE.mp4 or FILE.gif");
  check_animation_path(*out);
  const double frames_d = a.number("frames").value_or(kCineFrames);
  if (!(frames_d >= 2 && frames_d <= 720 && frames_d == std::floor(frames_d)))
    throw Error("--frames must be a whole number in 2..720");
  const int frames = int(frames_d);
  const double degrees = a.number("degrees").value_or(kCineDegrees);
  if (!(std::fabs(degrees) > 0 && std::fabs(degrees) <= 3600)) throw Error("--degrees must be non-zero, at most 3600");
  const double fps_d = a.number("fps").value_or(10);
  if (!(fps_d >= 1 && fps_d <= 100 && fps_d == std::floor(fps_d))) throw Error("--fps must be a whole number in 1..100");
  Scene scene = load_session(a.positional()[0]);
  apply_suv_option(a, scene);
  if (auto v = a.size("size")) {
    if (v->x <= 0 || v->y <= 0) throw Error("--size '" + *a.get("size") + "' must be at least 1x1");
    if (v->x != scene.image.width || v->y != scene.image.height)
      for (Closeup& c : scene.closeups)
        if (!c.pinned) {  // screen domains of another image size: laid out afresh
          c.center_px.reset();
          c.radius_px.reset();
          c.size_px.reset();
        }
    scene.image.width = v->x;
    scene.image.height = v->y;
  }
  ClContext cl(cl_options(a));
  check_frame_fits(cl.info(), scene.image.width, scene.image.height);
  const SceneVolumes vols = load_scene_volumes(scene);
  FrameRenderer fr(cl);

  std::vector<std::vector<uint8_t>> images;
  std::vector<Closeup> previous = scene.closeups;
  double moved = 0, moved_max = 0;
  size_t moves = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < frames; ++i) {
    const double turn = degrees * i / frames;
    const Scene s = cine_scene(scene, previous, turn);
    FrameOptions fo;
    fo.fade_behind = true;
    const Frame f = fr.render(s, vols, fo);
    if (i > 0)
      for (size_t k = 0; k < f.closeups.size(); ++k)
        if (f.closeups[k].center_px && previous[k].center_px) {
          const double d = glm::length(*f.closeups[k].center_px - *previous[k].center_px);
          moved += d;
          moved_max = std::max(moved_max, d);
          ++moves;
        }
    previous = f.closeups;
    images.push_back(f.rgba);
    if (auto dir = a.get("png-dir")) {
      ensure_directory(*dir);
      char name[32];
      std::snprintf(name, sizeof name, "frame_%03d.png", i);
      write_rgba8((std::filesystem::path(*dir) / name).string(), s.image.width, s.image.height, f.rgba.data());
    }
    const int done = (i + 1) * 30 / frames;
    std::printf("\rcine: [%s%s] frame %d/%d", std::string(size_t(done), '#').c_str(),
                std::string(size_t(30 - done), '.').c_str(), i + 1, frames);
    std::fflush(stdout);
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\n");
  write_animation(*out, scene.image.width, scene.image.height, images, int(fps_d));
  std::printf("wrote %s (%d frames, %dx%d, %.0f degrees)\n", out->c_str(), frames, scene.image.width,
              scene.image.height, degrees);
  std::printf("rendering: %.2f frames/s on %s; closeup displacement between frames: mean %.1f px, max %.1f px\n",
              frames / s, cl.info().name.c_str(), moves ? moved / double(moves) : 0.0, moved_max);
  return 0;
}

}  // namespace closeup
