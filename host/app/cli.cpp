#include "host/app/cli.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <future>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <new>
#include <set>
#include <string>

#include "host/analysis/hotspots.h"
#include "host/analysis/quantitation.h"
#include "host/scene/camera.h"
#include "host/gpu/cl_runtime.h"
#include "host/app/cli_args.h"
#include "host/app/cli_common.h"
#include "host/gpu/device_volumes.h"
#include "host/scene/display.h"
#include "host/core/error.h"
#include "host/io/suv.h"
#include "host/io/image_io.h"
#include "host/io/nifti_io.h"
#include "host/gpu/overview_pass.h"
#include "host/phantom/phantom.h"
#include "host/scene/scene.h"
#include "host/io/volume_io.h"
#include "host/frame/frame.h"
#include "host/phantom/demo_scene.h"
#include "host/phantom/follow_up.h"
#include "host/io/dicom/series.h"
#include "host/io/transform_io.h"
#include "host/scene/session.h"
#include "host/scene/window_preset.h"
#include "layout/quality.h"
#include "ui/viewer_window.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

const char* kUsage = R"(usage: closeup COMMAND [options]

commands:
  demo [--out DIR] [--device D] [--follow-up]
      Renders the paper's Figure-1 scene on the built-in phantom into DIR
      (default out/): demo.png, demo.session.json, raw outputs, the phantom.
      --follow-up: the phantom's baseline and follow-up compared (as closeup
      compare) and rendered as the paired view: follow_up.png,
      follow_up.session.json, response.csv.
  compare BASELINE.session.json --volume FU_PET=PATH --volume FU_CT=PATH --out S.json
          [--csv response.csv] [--transform FILE] [--affine] [--tolerance MM]
      Follow-up reading: registers the follow-up CT to the baseline's (rigid,
      Mattes MI; --affine; --transform FILE uses a given ITK transform),
      measures each lesion at both times (SULpeak, SULmax, MTV, TLG) with its
      PERCIST 1.0 category and the patient's, and writes a session of two
      time points: each baseline closeup with its twin on the follow-up, new
      lesions with their own, the response table (and --csv).
  render SESSION.json --out IMAGE [--raw-out DIR] [--save-session OUT.json] [--stats]
      Renders a session (the interactive report), laying out its closeups.
      --stats prints what the frame cost per pass: dispatches, bytes up and
      back, rays, samples taken and skipped (bricks, early termination).
  layout SESSION.json [--out OUT.json] [--report]
      Runs the closeup layout alone and writes the session with screen domains.
  render --volume NAME=PATH [--volume NAME=PATH ...] --reference NAME
         [--view V] [--azimuth DEG] [--elevation DEG] [--size WxH]
         [--fov-mm F] [--center-mm X,Y,Z] [--step S] [--window LO,HI|PRESET]
         [--lut L] [--perspective] [--mip sampled|refined|exact] [--transform NAME=FILE] --out IMAGE [--raw-out DIR] [--device D]
         [--stats]
      Overview MIP of the reference volume. Views: anterior posterior left
      right superior inferior. LUTs: gray inverted-gray hot rainbow.
      Windows in data units (a PET with an SUV factor: the --suv unit) or a preset:
      CT soft-tissue lung bone brain liver, PT suv-0-5 suv-0-10 suv-0-15,
      any auto (the MIP's 1st-99.5th percentile, the default but for PET).
      --mip: each ray's max of its samples (sampled, at --step), or of the
      trilinear interpolant, within 0.05% of the range (refined, the default)
      or exact (exact).
  view [SESSION.json | --volume NAME=PATH ... --reference NAME [--transform NAME=FILE]]
       [--replay EVENTS.jsonl [--screenshot OUT.png] [--save-session OUT.json]] [--stats]
      Opens the interactive viewer (a window of the scene's image size; h or F1
      lists the keys; Ctrl+S saves to SESSION.json, else view.session.json).
      --stats: the stats toggle (t) also counts samples taken and skipped.
      Without a scene: the demo's Figure-1 scene (phantom written to out/data).
      --replay plays recorded input (one JSON event a line, window pixels),
      writes the window's image and the session, and exits.
  measure SESSION.json [--csv FILE] [--mtv-threshold 41%|SUV]
      Quantitation of the lesion each closeup shows (never a physiological
      organ's): SUVmax, SUVpeak, SUVmean, MTV (ml), TLG, and the maximum over
      all it shows (domain max).
  hotspots SESSION.json|--volume NAME=PATH ... [--pet NAME] [--threshold SUV|percist]
           [--liver X,Y,Z] [--merge-mm D] [--mtv-threshold 41%|SUV] [--csv FILE]
           [--out SESSION.json [--size WxH]] [--device D]
      Candidate lesions in the PET; --out writes a session with one closeup each.
  report SESSION.json --out REPORT.pdf [--dicom OUT.dcm] [--mtv-threshold 41%|SUV] [--device D]
      A PDF of the rendered frame and the closeups' table; --dicom writes the
      frame as a DICOM Secondary Capture of the source study.
  cine SESSION.json --out FILE.mp4|FILE.gif [--frames N] [--degrees D] [--fps F] [--size WxH] [--png-dir DIR] [--device D]
      The overview turning about the long axis, the closeups following: an H.264
      MP4 (presentation software plays it) or a GIF with one shared palette.
  series DIR
      Lists the DICOM series in a folder (load one as --volume NAME=DIR#UID),
      and for each PET how its SUV is derived.
  phantom --out DIR [--scale S] [--follow-up]
      Writes the phantom's CT, PET and MRI as NIfTI (ct.nii.gz, pet.nii.gz,
      mr.nii.gz) and the MRI's registration transform (mr_to_ct.tfm).
      --follow-up: also the same patient's follow-up PET/CT (fu_ct.nii.gz,
      fu_pet.nii.gz: shifted and turned, another dose and uptake time, lesions
      shrunk, grown, new and gone), its true registration to the baseline
      (fu_true_transform.tfm) and the truth table (fu_truth.csv).
  devices
      Lists OpenCL platforms and devices, and the packet width each would use.

options of every command that renders:
  --device cpu|gpu|P:D   the OpenCL device (or CLOSEUP_DEVICE; default: a GPU, else the CPU)
  --packet 1|4|8|16      rays per work-item (or CLOSEUP_PACKET; default: the device's
                         float vector width on CPUs, 1 on GPUs)
  --verbose              print the OpenCL compiler's log of successful builds on stderr
                         (otherwise it goes to the build log file, see 'closeup devices')

option of every command that shows a PET (render, view, layout, measure, hotspots, report, cine):
  --suv bw|lbm|lbm-james|bsa  the SUV: body weight (default), SUL (lean body mass,
                         Janmahasatian; lbm-james: James), SUVbsa (Du Bois); the
                         session key "suv". SUL and SUVbsa need PatientSize and PatientSex.
)";

std::string mib(size_t b) { return std::to_string(b / (1024 * 1024)) + " MiB"; }

}  // namespace

// The options every rendering command shares (see kUsage).
ClOptions cl_options(const CliArgs& a) {
  ClOptions o;
  o.device = a.get("device").value_or("");
  if (auto p = a.get("packet")) o.packet = parse_packet(*p, "--packet");
  o.verbose = a.has("verbose");
  return o;
}

namespace {

int cmd_devices(int argc, char** argv) {
  CliArgs a(argc, argv, 2, {"packet"}, {"verbose"});
  const auto devs = list_devices();
  if (devs.empty()) throw Error("no OpenCL device found (install an OpenCL driver, e.g. pocl-opencl-icd)");
  const DeviceInfo chosen = choose_device("");
  for (const auto& d : devs) {
    const bool is_default = d.platform_index == chosen.platform_index && d.device_index == chosen.device_index;
    std::printf("%d:%d  %s  [%s]%s\n", d.platform_index, d.device_index, d.name.c_str(),
                d.is_gpu ? "gpu" : d.is_cpu ? "cpu" : "other", is_default ? "  (default)" : "");
    std::printf("     platform %s, %s\n", d.platform.c_str(), d.version.c_str());
    std::printf("     %u compute units, %s global memory, %s max allocation, work-group %zu, image2d %zux%zu, fp64 %s, gl sharing %s\n",
                d.compute_units, mib(d.global_mem).c_str(), mib(d.max_alloc).c_str(), d.max_work_group,
                d.image2d_max_width, d.image2d_max_height, d.fp64 ? "yes" : "no", d.gl_sharing ? "yes" : "no");
    ClOptions o = cl_options(a);
    o.device = std::to_string(d.platform_index) + ":" + std::to_string(d.device_index);
    const ClContext cl(o);
    std::printf("     packet %d ray%s per work-item (%s; native float vector width %u)\n", cl.packet(),
                cl.packet() == 1 ? "" : "s", cl.packet_choice().reason.c_str(), d.native_float_width);
  }
  const std::string log = build_log_path();
  std::printf("build log: %s\n", log.empty() ? "(none: set CLOSEUP_BUILD_LOG)" : log.c_str());
  return 0;
}

}  // namespace

// Modality from the volume's name when its file says nothing.
Modality guess_modality(const std::string& name) {
  std::string n;
  for (char c : name) n += char(std::tolower(static_cast<unsigned char>(c)));
  if (n.find("pet") != std::string::npos || n == "pt" || n.find("suv") != std::string::npos) return Modality::PT;
  if (n.find("ct") != std::string::npos) return Modality::CT;
  if (n.find("mr") != std::string::npos || n.find("t1") != std::string::npos || n.find("t2") != std::string::npos)
    return Modality::MR;
  return Modality::Other;
}

namespace {


void write_raw_outputs(const std::string& dir, const OverviewImage& img) {
  ensure_directory(dir);
  const size_t n = size_t(img.width) * img.height;
  std::vector<float> pos(n * 3), depth(n);
  for (size_t i = 0; i < n; ++i) {
    pos[3 * i] = img.position[i].x;
    pos[3 * i + 1] = img.position[i].y;
    pos[3 * i + 2] = img.position[i].z;
    depth[i] = img.position[i].w;
  }
  write_float_image((fs::path(dir) / "overview_value.exr").string(), img.width, img.height, 1, img.value.data());
  write_float_image((fs::path(dir) / "overview_position.exr").string(), img.width, img.height, 3, pos.data());
  write_float_image((fs::path(dir) / "overview_depth.exr").string(), img.width, img.height, 1, depth.data());
}

void write_closeup_raw(const std::string& dir, const Frame& f, const std::vector<glm::vec4>& rgba, int w, int h) {
  std::vector<float> id(f.ids.size());
  for (size_t i = 0; i < id.size(); ++i) id[i] = float(f.ids[i]);
  write_float_image((fs::path(dir) / "closeup_id.exr").string(), w, h, 1, id.data());
  write_float_image((fs::path(dir) / "closeups_rgba.exr").string(), w, h, 4, &rgba[0].x);
}

}  // namespace

// Refuses an image size the device cannot hold before anything is uploaded or
// allocated. Per pixel, one frame keeps on the device the overview (value,
// position, colour: 24 B), the closeups (ID, colour: 20 B) and the composite
// (text, output: 6 B), and on the host about 70 B more for the read-backs and
// exports; a CPU device's memory is the host's, so there both count.
void check_frame_fits(const DeviceInfo& d, int width, int height) {
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  if (size_t(width) > d.image2d_max_width || size_t(height) > d.image2d_max_height)
    throw Error("image size " + size + " exceeds the device's limits (" + std::to_string(d.image2d_max_width) + "x" +
                std::to_string(d.image2d_max_height) + ")");
  const double px = double(width) * height;
  const double need = px * (d.is_cpu ? 50.0 + 70.0 : 50.0);
  if (px * 16 > double(d.max_alloc) || need > double(d.global_mem))
    throw Error("image size " + size + " exceeds the device's limits (a frame needs about " +
                mib(size_t(need)) + ", " + d.name + " has " + mib(d.global_mem) + ")");
}

namespace {

// Says once, on stdout, which PET volumes are not in SUV.
void print_unit_notes(const Scene& scene, const SceneVolumes& vols) {
  for (const std::string& n : unit_notes(scene, vols)) std::printf("note: %s\n", n.c_str());
}

// Loads the scene's volumes (load_scene_volumes) and, as soon as a PET that
// a closeup shows is loaded, starts making its physiological uptake map on a
// thread of its own (`ahead`): the labels' PET figures need it (hotspots.h),
// half a second of one core for a whole-body PET, so it runs beside the
// other volumes' loading and the kernel build instead of inside the first
// frame, whose labels then find it made, or wait for it. Each thread works
// on a copy of its PET, so the futures may outlive the volumes (a failed
// load): the caller keeps them until the first frame is made.
SceneVolumes load_volumes_ahead(const Scene& scene, std::vector<std::future<void>>& ahead) {
  std::set<std::string> shown;
  for (const Closeup& c : scene.closeups) shown.insert(c.volumes.begin(), c.volumes.end());
  std::mutex m;
  return load_scene_volumes(scene, [&](const Volume& v) {
    if (v.modality != Modality::PT || !shown.count(v.name) || !pet_units(v).suv) return;
    auto pet = std::make_shared<const Volume>(v);
    std::lock_guard<std::mutex> lock(m);
    ahead.push_back(std::async(std::launch::async, [pet] { physiological_uptake(SuvGrid(*pet)); }));
  });
}

struct RenderOutputs {
  std::string image, raw_dir, session;
  bool stats = false;  // count samples and print the frame's stats (--stats)
};

// Renders the scene's frame and writes what was asked for.
Frame render_scene(ClContext& cl, Scene& scene, const RenderOutputs& out) {
  check_frame_fits(cl.info(), scene.image.width, scene.image.height);
  StartupCost startup;
  // The volumes load while the kernels build.
  std::vector<std::future<void>> ahead;
  std::future<SceneVolumes> loading = std::async(std::launch::async, [&startup, &ahead, s = scene] {
    const auto t_load = std::chrono::steady_clock::now();
    SceneVolumes v = load_volumes_ahead(s, ahead);
    startup.volumes_load_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_load).count();
    return v;
  });
  const std::unique_ptr<FrameRenderer> renderer = make_frame_renderer(cl, out.stats, true);
  const SceneVolumes vols = loading.get();
  print_unit_notes(scene, vols);
  FrameRenderer& fr = *renderer;
  const auto t_frame = std::chrono::steady_clock::now();
  Frame f = fr.render(scene, vols);
  startup.first_frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_frame).count();
  startup.kernels_ms = fr.kernels_ms();
  startup.volumes_upload_ms = fr.volumes_upload_ms();
  if (out.stats) {
    std::printf("%s\n", format_startup(startup).c_str());
    for (const std::string& line : format_frame_stats(f.stats)) std::printf("%s\n", line.c_str());
  }
  write_rgba8(out.image, scene.image.width, scene.image.height, f.rgba.data());
  if (!out.raw_dir.empty()) {
    write_raw_outputs(out.raw_dir, fr.overview());
    write_closeup_raw(out.raw_dir, f, fr.closeup_rgba(), scene.image.width, scene.image.height);
  }
  if (!out.session.empty()) {
    Scene laid = scene;
    laid.closeups = f.closeups;
    save_session(laid, out.session);
  }
  return f;
}

void print_quality(const Frame& f, size_t n) {
  const layout::Quality& q = f.quality;
  std::printf("layout of %zu closeups: overlap %.2f px^2, outside image %d, anchor distance mean %.1f px max %.1f px, "
              "on overview foreground %.1f%%, crossing fans %d, layout %.1f ms\n",
              n, q.overlap_area_px2, q.outside_image, q.mean_anchor_distance_px, q.max_anchor_distance_px,
              100.0 * q.foreground_fraction, q.crossing_fans, q.layout_ms);
}

}  // namespace

// The scene of a command that takes SESSION.json or --volume NAME=PATH ...
// --reference NAME [--transform NAME=FILE] (render, view, hotspots).
void apply_suv_option(const CliArgs& a, Scene& scene) {
  if (auto s = a.get("suv")) scene.suv = suv_choice_name(parse_suv_choice(*s, "--suv"));
}

Scene scene_from_arguments(const CliArgs& a, const char* cmd) {
  Scene scene;
  if (!a.positional().empty()) {
    if (a.positional().size() > 1) throw Error("unexpected argument '" + a.positional()[1] + "'");
    if (a.has("volume") || a.has("reference")) throw Error("give either SESSION.json or --volume/--reference, not both");
    scene = load_session(a.positional()[0]);
  } else {
    const auto specs = a.all("volume");
    if (specs.empty()) throw Error(std::string(cmd) + " needs SESSION.json or at least one --volume NAME=PATH");
    const auto reference = a.get("reference");
    if (!reference) throw Error(std::string(cmd) + " needs --reference NAME (one of the --volume names)");
    for (const auto& spec : specs) {
      const auto eq = spec.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
        throw Error("--volume '" + spec + "' must be NAME=PATH");
      VolumeStyle v;
      v.name = spec.substr(0, eq);
      v.path = v.resolved_path = spec.substr(eq + 1);
      if (find_volume(scene, v.name)) throw Error("--volume name '" + v.name + "' given twice");
      // Volumes that no view uses are never loaded: check them all here, as
      // load_session does, so a mistyped path is not silently ignored.
      std::error_code ec;
      if (!fs::exists(v.path, ec)) throw Error(v.path + ": no such file or directory");
      v.modality = guess_modality(v.name);
      scene.volumes.push_back(v);
    }
    if (!find_volume(scene, *reference)) throw Error("--reference '" + *reference + "' names no --volume");
    for (const auto& spec : a.all("transform")) {
      const auto eq = spec.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
        throw Error("--transform '" + spec + "' must be NAME=FILE");
      VolumeStyle* v = nullptr;
      for (VolumeStyle& vs : scene.volumes)
        if (vs.name == spec.substr(0, eq)) v = &vs;
      if (!v) throw Error("--transform '" + spec + "' names no --volume");
      v->transform = v->resolved_transform = spec.substr(eq + 1);
      load_transform(v->transform);  // a bad file is an error now, not after rendering
    }
    scene.overview.reference = *reference;
    // The file's own modality tag wins over the name's guess.
    for (VolumeStyle& v : scene.volumes)
      if (v.name == *reference) {
        const Volume probe = load_volume(v.path, v.name);
        if (probe.modality != Modality::Other) v.modality = probe.modality;
      }
  }
  apply_suv_option(a, scene);
  return scene;
}

namespace {

int cmd_render(int argc, char** argv) {
  CliArgs a(argc, argv, 2,
            {"volume", "reference", "suv", "view", "azimuth", "elevation", "size", "fov-mm", "center-mm", "step",
             "window", "lut", "out", "raw-out", "device", "packet", "save-session", "transform", "mip"},
            {"perspective", "exact-mip", "verbose", "stats"}, {"volume", "transform"});
  const auto out = a.get("out");
  if (!out) throw Error("render needs --out IMAGE");
  Scene scene = scene_from_arguments(a, "render");
  OverviewSettings& s = scene.overview;
  if (auto v = a.get("view")) s.view = parse_view(*v);
  if (auto v = a.get("lut")) s.lut = parse_lut(*v);
  if (auto v = a.number("azimuth")) s.azimuth_deg = *v;
  if (auto v = a.number("elevation")) s.elevation_deg = *v;
  if (auto v = a.number("fov-mm")) {
    if (!(*v > 0)) throw Error("--fov-mm must be > 0");
    s.fov_mm = *v;
  }
  if (auto v = a.triple("center-mm")) s.center_mm = *v;
  if (auto v = a.number("step")) {
    // Below 1e-3 voxels a ray's sample count can leave the kernels' 32-bit
    // lattice (--step 1e-9 would sample only ~2 mm of each ray).
    if (!(*v >= 1e-3) || !std::isfinite(*v)) throw Error("--step must be >= 0.001 voxels and finite");
    s.step = *v;
  }
  if (auto w = a.get("window"); w && w->find(',') == std::string::npos) {
    // A preset name (window_preset.h) for the reference volume's modality.
    const WindowPreset& p = [&]() -> const WindowPreset& {
      try {
        return window_preset(*w, find_volume(scene, s.reference)->modality);
      } catch (const Error& e) {
        throw Error(ErrorKind::Option, "--window", e.what());
      }
    }();
    s.window_preset = p.name;
    s.window = p.from_data ? std::nullopt : std::optional(p.range);
  } else if (auto v = a.pair("window")) {
    if (!(v->y > v->x)) throw Error("--window '" + *a.get("window") + "' needs LO < HI");
    s.window = *v;
  }
  if (a.has("perspective")) s.perspective = true;
  if (a.has("exact-mip")) s.mip = MipMode::Exact;  // the older spelling of --mip exact
  if (auto m = a.get("mip")) s.mip = parse_mip_mode(*m);
  if (auto v = a.size("size")) {
    if (v->x <= 0 || v->y <= 0) throw Error("--size '" + *a.get("size") + "' must be at least 1x1");
    scene.image.width = v->x;
    scene.image.height = v->y;
  }
  ClContext cl(cl_options(a));
  const Frame f = render_scene(cl, scene, {*out, a.get("raw-out").value_or(""), a.get("save-session").value_or(""),
                                           a.has("stats")});
  std::printf("wrote %s\n", out->c_str());
  if (auto r = a.get("raw-out")) std::printf("wrote %s/{overview_value,overview_position,overview_depth,closeup_id,closeups_rgba}.exr\n", r->c_str());
  if (auto r = a.get("save-session")) std::printf("wrote %s\n", r->c_str());
  if (!scene.closeups.empty()) print_quality(f, scene.closeups.size());
  return 0;
}

int cmd_layout(int argc, char** argv) {
  CliArgs a(argc, argv, 2, {"out", "suv", "device", "packet"}, {"report", "verbose"});
  if (a.positional().size() != 1) throw Error("layout needs one SESSION.json");
  const auto out = a.get("out");
  if (!out && !a.has("report")) throw Error("layout needs --out OUT.json or --report");
  Scene scene = load_session(a.positional()[0]);
  apply_suv_option(a, scene);
  // The layout needs the anchors' projections and the overview silhouette:
  // the overview (reference volume only) is cast, the closeups are too.
  ClContext cl(cl_options(a));
  check_frame_fits(cl.info(), scene.image.width, scene.image.height);
  const SceneVolumes vols = load_scene_volumes(scene);
  FrameRenderer fr(cl);
  const Frame f = fr.render(scene, vols);
  if (out) {
    Scene laid = scene;
    laid.closeups = f.closeups;
    save_session(laid, *out);
    std::printf("wrote %s\n", out->c_str());
  }
  if (a.has("report")) print_quality(f, scene.closeups.size());
  return 0;
}

int cmd_demo(int argc, char** argv) {
  CliArgs a(argc, argv, 2, {"out", "device", "packet"}, {"verbose", "follow-up"});
  const std::string dir = a.get("out").value_or("out");
  ensure_directory(dir);
  if (a.has("follow-up")) return demo_follow_up(a, dir);
  const auto t0 = std::chrono::steady_clock::now();
  const Phantom ph = make_phantom(1.0);
  // The session refers to files: write the phantom next to it so the report reopens.
  const PhantomFiles files = write_phantom_files(ph, (fs::path(dir) / "data").string(), false);
  Scene scene = figure1_scene(ph, files);
  ClContext cl(cl_options(a));
  const std::string image = (fs::path(dir) / "demo.png").string();
  const std::string raw = (fs::path(dir) / "raw").string();
  const std::string session = (fs::path(dir) / "demo.session.json").string();
  const Frame f = render_scene(cl, scene, {image, raw, session});
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("closeup demo on %s (%.0f ms)\n", cl.info().name.c_str(), ms);
  std::printf("wrote %s\n", image.c_str());
  std::printf("wrote %s (reopen: closeup render %s --out again.png)\n", session.c_str(), session.c_str());
  std::printf("wrote %s/{overview_value,overview_position,overview_depth,closeup_id,closeups_rgba}.exr\n", raw.c_str());
  print_quality(f, scene.closeups.size());
  return 0;
}

int cmd_phantom(int argc, char** argv) {
  CliArgs a(argc, argv, 2, {"out", "scale"}, {"follow-up"});
  const auto dir = a.get("out");
  if (!dir) throw Error("phantom needs --out DIR");
  const double scale = a.number("scale").value_or(1.0);
  if (!(scale > 0.0 && scale <= 2.0)) throw Error("--scale must be in (0, 2]");
  auto wrote = [](const Volume& v, const std::string& path) {
    std::printf("wrote %s (%dx%dx%d %s)\n", path.c_str(), v.dims.x, v.dims.y, v.dims.z, modality_name(v.modality));
  };
  {
    const Phantom ph = make_phantom(scale);
    const PhantomFiles f = write_phantom_files(ph, *dir, true);
    for (const auto& [v, path] : {std::pair{&ph.ct, f.ct}, {&ph.pet, f.pet}, {&ph.mr, f.mr}}) wrote(*v, path);
    std::printf("wrote %s (the MRI's registration: --transform MR=%s)\n", f.mr_transform.c_str(), f.mr_transform.c_str());
  }
  if (!a.has("follow-up")) return 0;
  const Phantom fu = make_follow_up_phantom(scale);
  const FollowUpFiles f = write_follow_up_files(fu, *dir, true);
  wrote(fu.ct, f.ct);
  wrote(fu.pet, f.pet);
  const FollowUpTruth t = follow_up_truth();
  std::printf("wrote %s (the follow-up's true registration: shift %.0f %.0f %.0f mm, turn %.0f %.0f %.0f deg about x y z)\n",
              f.true_transform.c_str(), t.shift_mm.x, t.shift_mm.y, t.shift_mm.z, t.rotation_deg.x, t.rotation_deg.y,
              t.rotation_deg.z);
  std::printf("wrote %s (lesions: the expected changes and PERCIST categories)\n", f.truth_csv.c_str());
  return 0;
}

int cmd_view(int argc, char** argv) {
  CliArgs a(argc, argv, 2,
            {"volume", "reference", "transform", "suv", "device", "packet", "replay", "screenshot", "save-session"},
            {"verbose", "stats"}, {"volume", "transform"});
  ui::ViewerOptions o;
  o.count_samples = a.has("stats");
  o.replay_path = a.get("replay").value_or("");
  o.screenshot_path = a.get("screenshot").value_or("");
  o.save_session_path = a.get("save-session").value_or("");
  if (o.replay_path.empty() && (!o.screenshot_path.empty() || !o.save_session_path.empty()))
    throw Error("--screenshot and --save-session are written after a replay: give --replay EVENTS.jsonl");
  Scene scene;
  if (a.positional().empty() && !a.has("volume") && !a.has("reference")) {
    // The demo's scene, its phantom written where `closeup demo` puts it, so
    // a saved session reopens.
    const Phantom ph = make_phantom(1.0);
    scene = figure1_scene(ph, write_phantom_files(ph, (fs::path("out") / "data").string(), false));
    o.session_path = (fs::path("out") / "view.session.json").string();
  } else {
    scene = scene_from_arguments(a, "view");
    o.session_path = a.positional().empty() ? "view.session.json" : a.positional()[0];
  }
  // The volumes load while the OpenCL context is made (its packet probe is
  // a program build) and the viewer opens its window and builds its kernels.
  std::future<ui::LoadedVolumes> loading = std::async(std::launch::async, [s = scene] {
    const auto t_load = std::chrono::steady_clock::now();
    ui::LoadedVolumes l;
    l.volumes = load_volumes_ahead(s, l.ahead);
    l.load_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_load).count();
    l.notes = unit_notes(s, l.volumes);
    return l;
  });
  ClOptions co = cl_options(a);
  co.defer_binaries = true;  // kept once the first frame is shown (run_viewer)
  ClContext cl(co);
  check_frame_fits(cl.info(), scene.image.width, scene.image.height);
  ui::run_viewer(cl, std::move(scene), std::move(loading), o);
  if (!o.screenshot_path.empty()) std::printf("wrote %s\n", o.screenshot_path.c_str());
  if (!o.save_session_path.empty()) std::printf("wrote %s\n", o.save_session_path.c_str());
  return 0;
}

}  // namespace

int run_cli(int argc, char** argv) {
  try {
    if (argc < 2) {
      std::fputs(kUsage, stderr);
      return 2;
    }
    const std::string cmd = argv[1];
    if (cmd == "help" || cmd == "--help" || cmd == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (cmd == "devices") return cmd_devices(argc, argv);
    if (cmd == "render") return cmd_render(argc, argv);
    if (cmd == "demo") return cmd_demo(argc, argv);
    if (cmd == "phantom") return cmd_phantom(argc, argv);
    if (cmd == "layout") return cmd_layout(argc, argv);
    if (cmd == "view") return cmd_view(argc, argv);
    if (cmd == "measure") return cmd_measure(argc, argv);
    if (cmd == "hotspots") return cmd_hotspots(argc, argv);
    if (cmd == "report") return cmd_report(argc, argv);
    if (cmd == "cine") return cmd_cine(argc, argv);
    if (cmd == "compare") return cmd_compare(argc, argv);
    if (cmd == "series") {
      if (argc != 3) throw Error("series needs one folder: closeup series DIR");
      std::fputs(format_series_table(argv[2], list_series(argv[2])).c_str(), stdout);
      return 0;
    }
    throw Error("unknown command '" + cmd + "' (see 'closeup help')");
  } catch (const Error& e) {
    std::fprintf(stderr, "closeup: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "closeup: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "closeup: error: %s\n", e.what());
    return 1;
  }
}

}  // namespace closeup
