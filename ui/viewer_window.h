// The viewer's window (GLFW, OpenGL 3.3 core): its client area is the
// scene's image, pixel for pixel. It turns GLFW input into InputEvents for
// the controller, renders the scene with FrameRenderer only when an edit
// changed it (the frame's passes skip what did not change, and an idle
// window waits in glfwWaitEvents, dispatching nothing), shows the frame
// through FrameTexture and draws the ImGui overlay on top.
#pragma once

#include <future>
#include <string>
#include <vector>

#include "host/frame/scene_volumes.h"
#include "host/gpu/cl_runtime.h"
#include "host/scene/scene.h"

namespace closeup::ui {

struct ViewerOptions {
  std::string session_path;       // where Ctrl+S saves
  // With replay_path, the recorded events are played instead of the user's
  // (replay.h); then the screenshot and the session are written (each
  // atomically, when given) and run_viewer returns.
  std::string replay_path;
  std::string screenshot_path;    // the window's image (glReadPixels), as PNG or any write_rgba8 format
  std::string save_session_path;  // the scene of the last frame shown
  // The stats toggle (t) also shows the samples taken and skipped: the
  // kernels' counting build (`closeup view --stats`).
  bool count_samples = false;
};

// The scene's volumes as loaded on another thread while the window opens
// and the kernels build: how long the loading took (the stats, and with
// count_samples stdout after the first frame, show it with the rest of the
// start-up: host/frame/frame_stats.h StartupCost) and the notes on their
// units that the viewer prints once they are in.
struct LoadedVolumes {
  SceneVolumes volumes;
  double load_ms = 0.0;
  std::vector<std::string> notes;
  // Work on the volumes' copies started while they loaded (the labels' PET
  // uptake maps): the viewer keeps it running, and waits for it as it closes.
  std::vector<std::future<void>> ahead;
};

// Runs until the window is closed or the replay ends. Throws Error (one
// line) when no window can be opened, the volumes cannot be loaded (the
// future's error), the scene cannot be rendered or the replay file is bad
// (checked before the window opens).
void run_viewer(ClContext& cl, Scene scene, std::future<LoadedVolumes> volumes, const ViewerOptions& opt);

}  // namespace closeup::ui
