#include "ui/viewer_window.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <deque>
#include <future>
#include <memory>
#include <optional>
#include <vector>

#include "host/core/error.h"
#include "host/frame/frame.h"
#include "host/io/image_io.h"
#include "host/scene/session.h"
#include "ui/controller.h"
#include "ui/frame_texture.h"
#include "ui/gl_share.h"
#include "ui/gl.h"
#include "ui/help_overlay.h"
#include "ui/replay.h"
#include "ui/stats_overlay.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

namespace closeup::ui {

namespace {

// GLFW reports errors through a callback; keep the last one for the Error
// we throw rather than printing it.
std::string g_glfw_error;
void on_glfw_error(int, const char* description) { g_glfw_error = description ? description : "unknown error"; }

// A second left press this soon and this close is a double click.
constexpr double kDoubleClickS = 0.35;
constexpr double kDoubleClickPx = 4.0;

Mods mods_of(int m) { return {(m & GLFW_MOD_SHIFT) != 0, (m & GLFW_MOD_CONTROL) != 0, (m & GLFW_MOD_ALT) != 0}; }

// The key names of input_event.h; empty for keys the viewer does not use.
std::string key_name(int key) {
  if (key >= GLFW_KEY_A && key <= GLFW_KEY_Z) return std::string(1, char('a' + (key - GLFW_KEY_A)));
  if (key >= GLFW_KEY_0 && key <= GLFW_KEY_9) return std::string(1, char('0' + (key - GLFW_KEY_0)));
  switch (key) {
    case GLFW_KEY_DELETE: return "Delete";
    case GLFW_KEY_ENTER:
    case GLFW_KEY_KP_ENTER: return "Enter";
    case GLFW_KEY_ESCAPE: return "Escape";
    case GLFW_KEY_BACKSPACE: return "Backspace";
    case GLFW_KEY_F1: return "F1";
    case GLFW_KEY_LEFT_BRACKET: return "[";
    case GLFW_KEY_RIGHT_BRACKET: return "]";
    case GLFW_KEY_SPACE: return "Space";
    default: return "";
  }
}

std::string utf8(unsigned cp) {
  std::string s;
  if (cp < 0x80) {
    s += char(cp);
  } else if (cp < 0x800) {
    s += char(0xC0 | (cp >> 6));
    s += char(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    s += char(0xE0 | (cp >> 12));
    s += char(0x80 | ((cp >> 6) & 0x3F));
    s += char(0x80 | (cp & 0x3F));
  } else {
    s += char(0xF0 | (cp >> 18));
    s += char(0x80 | ((cp >> 12) & 0x3F));
    s += char(0x80 | ((cp >> 6) & 0x3F));
    s += char(0x80 | (cp & 0x3F));
  }
  return s;
}

class ViewerWindow {
 public:
  // The window opens and the kernels build while `volumes` load.
  ViewerWindow(ClContext& cl, Scene scene, std::future<LoadedVolumes> volumes, const ViewerOptions& opt)
      : opt_(opt), cl_(&cl) {
    const Scene& s = scene;
    glfwSetErrorCallback(on_glfw_error);
    if (!glfwInit()) throw Error("cannot open the viewer window: " + g_glfw_error);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);  // the client area is the image
    glfwWindowHint(GLFW_SCALE_TO_MONITOR, GLFW_FALSE);
    window_ = glfwCreateWindow(s.image.width, s.image.height, "closeup", nullptr, nullptr);
    if (!window_) {
      glfwTerminate();
      throw Error("cannot open a " + std::to_string(s.image.width) + "x" + std::to_string(s.image.height) +
                  " OpenGL 3.3 window: " + g_glfw_error);
    }
    glfwMakeContextCurrent(window_);
    glfwSwapInterval(1);
    glfwSetWindowUserPointer(window_, this);
    install_callbacks();
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini in the working directory
    ImGui::StyleColorsDark();
    // ImGui only draws (NoInputs windows): the controller gets every event.
    ImGui_ImplGlfw_InitForOpenGL(window_, false);
    ImGui_ImplOpenGL3_Init("#version 330 core");
    texture_ = std::make_unique<FrameTexture>(s.image.width, s.image.height);
    ClContext* render_cl = &cl;
    std::string why_not;
    if (cl.info().gl_sharing) {
      // A context on the same device, made with the window's GL context,
      // so that the composite can write the texture.
      try {
        ClOptions o = cl.options();
        o.packet = cl.packet();
        o.gl = gl_share_of(window_);
        if (!o.gl.glx_context) throw Error("the window has no GLX context");
        shared_cl_ = std::make_unique<ClContext>(o);
        render_cl = shared_cl_.get();
      } catch (const Error& e) {
        why_not = e.what();
      }
    } else {
      why_not = cl.info().name + " has no cl_khr_gl_sharing";
    }
    render_cl_ = render_cl;
    // The kernels build on another thread; when that lasts (a cold cache
    // compiles them from source), the window says so meanwhile.
    // Only the marches the scene's closeups use (the others build in the
    // background once the first frame is shown: start_background).
    first_marches_ = closeup_marches(s.closeups);
    if (first_marches_ == 0) first_marches_ = CU_MARCH_ALL;
    std::future<std::unique_ptr<FrameRenderer>> building =
        std::async(std::launch::async, [render_cl, &opt, m = first_marches_] {
          return make_frame_renderer(*render_cl, opt.count_samples, true, m);
        });
    while (building.wait_for(std::chrono::milliseconds(300)) != std::future_status::ready) {
      draw_notice("building the OpenCL kernels for " + render_cl->info().name + " (once: they are cached)...");
      glfwSwapBuffers(window_);
      glfwPollEvents();
    }
    renderer_ = building.get();
    share_texture();
    if (shared_cl_)
      std::printf("viewer: the composite writes the window's texture (cl_khr_gl_sharing on %s)\n",
                  cl.info().name.c_str());
    else
      std::printf("viewer: frames are read back and uploaded through a pixel-buffer object (%s)\n", why_not.c_str());
    LoadedVolumes loaded = volumes.get();
    for (const std::string& n : loaded.notes) std::printf("note: %s\n", n.c_str());
    std::fflush(stdout);
    volumes_load_ms_ = loaded.load_ms;
    ahead_ = std::move(loaded.ahead);
    controller_.emplace(std::move(scene), std::move(loaded.volumes), opt.session_path);
  }

  ~ViewerWindow() {
    if (background_.valid()) background_.wait();
    renderer_.reset();  // its OpenCL image of the texture goes first
    shared_cl_.reset();
    texture_.reset();
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(window_);
    glfwTerminate();
  }

  void run_interactive() {
    render(true);
    while (!glfwWindowShouldClose(window_)) {
      draw();
      glfwSwapBuffers(window_);
      shown_first();
      // Idle: nothing runs until the next event. The cine plays a frame per
      // loop (its input still stops it). The first frame, a preview, is
      // refined at once; then the background build starts, and once it is
      // done picking is compiled (an event goes first).
      if (!refine_first_) start_background();
      if (refine_first_) {
        glfwPollEvents();
        if (queue_.empty()) render(false);
      } else if (!picking_ready_ && background_.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
        glfwPollEvents();
        if (queue_.empty()) {
          renderer_->prepare_picking();
          picking_ready_ = true;
        }
      } else if (controller_->playing()) {
        glfwPollEvents();
        controller_->cine_tick(shown());
        render(false);
      } else if (controller_->refine_pending()) {
        // Previews shown: the refine follows once no event came for
        // kRestMs; an event first postpones it.
        glfwWaitEventsTimeout(kRestMs / 1000.0);
        if (queue_.empty()) {
          controller_->rest();
          render(false);
        }
      } else if (!picking_ready_) {
        glfwWaitEventsTimeout(0.1);  // until an event or the background build's end
      } else {
        glfwWaitEvents();
      }
      while (!queue_.empty()) {
        InputEvent e = queue_.front();
        queue_.pop_front();
        // A burst of moves is one move: the drag's end point is what counts
        // (the trackball integrates over the jump just as well).
        if (e.type == EventType::Move && !queue_.empty() && queue_.front().type == EventType::Move) continue;
        controller_->handle(e, shown());
        render(false);
      }
    }
  }

  void run_replay(const std::vector<InputEvent>& events) {
    replaying_ = true;
    render(true);
    draw();
    glfwSwapBuffers(window_);
    shown_first();
    for (const InputEvent& e : events) {
      if (e.type == EventType::WaitFrames) {
        controller_->rest();  // waiting is resting: the previews refine
        for (int i = 0; i < e.frames; ++i) {
          controller_->cine_tick(shown());  // a playing cine turns a step a frame
          render(false);
          draw();
          glfwSwapBuffers(window_);
          glfwPollEvents();
        }
        continue;
      }
      controller_->handle(e, shown());
      render(false);  // before the next event, so its picking sees this edit
      glfwPollEvents();
      queue_.clear();  // the user's input does not mix into a replay
    }
    start_background();
    controller_->rest();  // the replay's last previews refine before the screenshot
    render(false);
    draw();
    if (!opt_.screenshot_path.empty()) screenshot(opt_.screenshot_path);
    glfwSwapBuffers(window_);
    if (!opt_.save_session_path.empty()) save_session(controller_->full_scene(), opt_.save_session_path);
  }

 private:
  ShownFrame shown() { return {&frame_, renderer_.get()}; }

  // With GL sharing, the renderer's composite writes the texture.
  void share_texture() {
    if (shared_cl_)
      renderer_->share_output(shared_cl_->image_from_gl_texture(texture_->texture()), texture_->width(),
                              texture_->height());
  }

  // Once the first frame and its refine are shown, on a thread of its own:
  // the closeup program of every march (its kernels compiled by a tiny
  // frame in a context of its own, into the driver's cache, so a restyle to
  // a march the first frame's program lacks finds them built), then the
  // binaries a cold start left unstored (ClOptions::defer_binaries; on
  // PoCL, seconds of compiling that the next start is spared).
  void start_background() {
    if (background_.valid()) return;
    ClOptions o = render_cl_->options();
    o.packet = render_cl_->packet();
    o.gl = GlShare{};
    o.defer_binaries = true;
    background_ = std::async(std::launch::async, [o, all = first_marches_ == CU_MARCH_ALL,
                                                  stats = opt_.count_samples, cl = cl_, shared = shared_cl_.get()] {
      if (!all) {
        ClContext bg(o);
        make_frame_renderer(bg, stats, false, CU_MARCH_ALL);
        bg.store_binaries();
      }
      cl->store_binaries();
      if (shared) shared->store_binaries();
    });
  }

  // A scene whose closeups need a march the first frame's program lacks
  // waits for the background build of them all, saying so meanwhile.
  void wait_for_marches() {
    if (!background_.valid() || (closeup_marches(controller_->scene().closeups) & ~first_marches_) == 0) return;
    while (background_.wait_for(std::chrono::milliseconds(300)) != std::future_status::ready) {
      draw_notice("building the OpenCL kernels of the other styles for " + render_cl_->info().name + "...");
      glfwSwapBuffers(window_);
      glfwPollEvents();
    }
  }

  // The first frame is on screen: when, counted from the process's start.
  void shown_first() {
    if (startup_.shown_ms == 0) startup_.shown_ms = ms_since_process_start();
  }

  // Renders when the scene changed, or the first frame's refine is due. A
  // scene the renderer refuses (a style its volumes cannot show, say) is
  // taken back and the error shown. The first frame is a preview (its
  // closeups at a quarter of the rays): it is on screen sooner, and the
  // next frame refines it.
  void render(bool first) {
    if (!controller_->take_changed() && !first && !refine_first_) return;
    const ImageSettings& im = controller_->scene().image;
    if (im.width != texture_->width() || im.height != texture_->height()) {
      // A session opened with another image size: the window follows it.
      glfwSetWindowSize(window_, im.width, im.height);
      texture_ = std::make_unique<FrameTexture>(im.width, im.height);
      share_texture();
    }
    wait_for_marches();
    if (shared_cl_) glFinish();  // GL is done with the texture before OpenCL takes it
    FrameOptions fo = controller_->frame_options();  // reduced while the overview is dragged round
    if (first) fo.preview_closeups = true;
    const auto t0 = std::chrono::steady_clock::now();
    const PassRuns runs0 = renderer_->runs();
    const size_t dispatches0 = render_cl_->dispatches();
    try {
      renderer_->render_into(frame_, controller_->scene(), controller_->volumes(), fo);
    } catch (const Error& e) {
      if (first) throw;
      controller_->refuse_last_edit(e.what());
      controller_->take_changed();
      renderer_->render_into(frame_, controller_->scene(), controller_->volumes(), fo);
    }
    if (!shared_cl_) texture_->upload(frame_.rgba.data());
    FrameCost cost;
      cost.stats = frame_.stats;
    cost.ran = runs_between(runs0, renderer_->runs());
    cost.dispatches = render_cl_->dispatches() - dispatches0;
    cost.frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (first) {
      startup_.kernels_ms = renderer_->kernels_ms();
      startup_.volumes_load_ms = volumes_load_ms_;
      startup_.volumes_upload_ms = renderer_->volumes_upload_ms();
      startup_.first_frame_ms = cost.frame_ms;
      refine_first_ = true;
    } else if (refine_first_) {
      refine_first_ = false;
      startup_.refine_ms = cost.frame_ms;
      if (opt_.count_samples) {
        std::printf("%s\n", format_startup(startup_).c_str());
        std::fflush(stdout);
      }
    }
    recent_ms_.push_back(cost.frame_ms);
    if (recent_ms_.size() > kRecentFrames) recent_ms_.erase(recent_ms_.begin());
    stats_ = stats_lines(cost);
    stats_.push_back(format_frame_percentiles(recent_ms_));
    stats_.push_back(format_startup(startup_));
  }

  void draw() {
    int w = 0, h = 0;
    glfwGetFramebufferSize(window_, &w, &h);
    glViewport(0, 0, w, h);
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    texture_->draw();
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    draw_overlay(*controller_, frame_, stats_);
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  }

  // One line in the middle of an empty window (before the first frame).
  void draw_notice(const std::string& line) {
    int w = 0, h = 0;
    glfwGetFramebufferSize(window_, &w, &h);
    glViewport(0, 0, w, h);
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    const ImVec2 size = ImGui::GetIO().DisplaySize;
    ImGui::SetNextWindowPos(ImVec2(0.5f * size.x, 0.5f * size.y), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    ImGui::SetNextWindowBgAlpha(0.0f);
    const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoInputs |
                                   ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings;
    if (ImGui::Begin("notice", nullptr, flags)) ImGui::TextUnformatted(line.c_str());
    ImGui::End();
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  }

  // The back buffer as drawn (before the swap), rows flipped to top-down.
  void screenshot(const std::string& path) {
    int w = 0, h = 0;
    glfwGetFramebufferSize(window_, &w, &h);
    std::vector<uint8_t> px(size_t(w) * h * 4), top_down(px.size());
    glReadBuffer(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, px.data());
    for (int y = 0; y < h; ++y)
      std::copy_n(&px[size_t(h - 1 - y) * w * 4], size_t(w) * 4, &top_down[size_t(y) * w * 4]);
    for (size_t i = 3; i < top_down.size(); i += 4) top_down[i] = 255;  // the window is opaque
    write_rgba8(path, w, h, top_down.data());
  }

  void push(const InputEvent& e) {
    if (!replaying_) queue_.push_back(e);
  }

  void install_callbacks() {
    glfwSetMouseButtonCallback(window_, [](GLFWwindow* w, int button, int action, int mods) {
      auto* self = static_cast<ViewerWindow*>(glfwGetWindowUserPointer(w));
      InputEvent e;
      glfwGetCursorPos(w, &e.x, &e.y);
      e.type = action == GLFW_PRESS ? EventType::Press : EventType::Release;
      e.button = button == GLFW_MOUSE_BUTTON_RIGHT ? Button::Right
                 : button == GLFW_MOUSE_BUTTON_MIDDLE ? Button::Middle : Button::Left;
      e.mods = mods_of(mods);
      self->push(e);
      if (action == GLFW_PRESS && e.button == Button::Left) {
        const double t = glfwGetTime();
        const glm::dvec2 p(e.x, e.y);
        if (t - self->last_press_s_ < kDoubleClickS && glm::length(p - self->last_press_px_) < kDoubleClickPx) {
          e.type = EventType::DoubleClick;
          self->push(e);
          self->last_press_s_ = -1e9;
        } else {
          self->last_press_s_ = t;
          self->last_press_px_ = p;
        }
      }
    });
    glfwSetCursorPosCallback(window_, [](GLFWwindow* w, double x, double y) {
      InputEvent e;
      e.type = EventType::Move;
      e.x = x;
      e.y = y;
      static_cast<ViewerWindow*>(glfwGetWindowUserPointer(w))->push(e);
    });
    glfwSetScrollCallback(window_, [](GLFWwindow* w, double, double dy) {
      InputEvent e;
      e.type = EventType::Scroll;
      glfwGetCursorPos(w, &e.x, &e.y);
      e.dy = dy;
      e.mods.shift = glfwGetKey(w, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS || glfwGetKey(w, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS;
      e.mods.ctrl = glfwGetKey(w, GLFW_KEY_LEFT_CONTROL) == GLFW_PRESS ||
                    glfwGetKey(w, GLFW_KEY_RIGHT_CONTROL) == GLFW_PRESS;
      static_cast<ViewerWindow*>(glfwGetWindowUserPointer(w))->push(e);
    });
    glfwSetKeyCallback(window_, [](GLFWwindow* w, int key, int, int action, int mods) {
      if (action == GLFW_RELEASE) return;
      InputEvent e;
      e.type = EventType::Key;
      e.key = key_name(key);
      e.mods = mods_of(mods);
      if (!e.key.empty()) static_cast<ViewerWindow*>(glfwGetWindowUserPointer(w))->push(e);
    });
    glfwSetCharCallback(window_, [](GLFWwindow* w, unsigned cp) {
      InputEvent e;
      e.type = EventType::Text;
      e.text = utf8(cp);
      static_cast<ViewerWindow*>(glfwGetWindowUserPointer(w))->push(e);
    });
  }

  ViewerOptions opt_;
  std::future<void> background_;  // start_background(), waited for before the contexts go
  std::vector<std::future<void>> ahead_;  // LoadedVolumes::ahead
  int first_marches_ = CU_MARCH_ALL;  // of the closeup program the first frame was built with
  std::optional<Controller> controller_;  // once the volumes are loaded
  double volumes_load_ms_ = 0.0;
  GLFWwindow* window_ = nullptr;
  ClContext* cl_ = nullptr;               // the context the viewer was given
  std::unique_ptr<ClContext> shared_cl_;  // the GL-sharing context, where the device has cl_khr_gl_sharing
  ClContext* render_cl_ = nullptr;        // the context the renderer dispatches on
  std::unique_ptr<FrameRenderer> renderer_;
  std::vector<std::string> stats_;        // of the last frame rendered (stats_overlay.h)
  static constexpr size_t kRecentFrames = 120;
  std::vector<double> recent_ms_;         // host time of the last kRecentFrames frames rendered
  StartupCost startup_;
  bool refine_first_ = false;   // the first frame (a preview) is shown, its refine not yet
  bool picking_ready_ = false;  // the picking kernel is compiled (FrameRenderer::prepare_picking)
  std::unique_ptr<FrameTexture> texture_;
  Frame frame_;
  std::deque<InputEvent> queue_;
  bool replaying_ = false;
  double last_press_s_ = -1e9;
  glm::dvec2 last_press_px_{0.0};
};

}  // namespace

void run_viewer(ClContext& cl, Scene scene, std::future<LoadedVolumes> volumes, const ViewerOptions& opt) {
  std::optional<std::vector<InputEvent>> replay;
  if (!opt.replay_path.empty()) replay = load_replay(opt.replay_path);  // a bad file fails before the window opens
  ViewerWindow w(cl, std::move(scene), std::move(volumes), opt);
  if (replay) w.run_replay(*replay);
  else w.run_interactive();
}

}  // namespace closeup::ui
