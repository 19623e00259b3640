#include "host/cli.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <new>
#include <string>

#include "host/camera.h"
#include "host/cl_runtime.h"
#include "host/cli_args.h"
#include "host/device_volumes.h"
#include "host/display.h"
#include "host/error.h"
#include "host/image_io.h"
#include "host/nifti_io.h"
#include "host/overview_pass.h"
#include "host/phantom.h"
#include "host/scene.h"
#include "host/volume_io.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

const char* kUsage = R"(usage: closeup COMMAND [options]

commands:
  demo [--out DIR] [--device D]
      Renders the built-in phantom's PET MIP into DIR (default out/).
  render --volume NAME=PATH [--volume NAME=PATH ...] --reference NAME
         [--view V] [--azimuth DEG] [--elevation DEG] [--size WxH]
         [--fov-mm F] [--center-mm X,Y,Z] [--step S] [--window LO,HI]
         [--lut L] [--perspective] --out IMAGE [--raw-out DIR] [--device D]
      Overview MIP of the reference volume. Views: anterior posterior left
      right superior inferior. LUTs: gray inverted-gray hot rainbow.
  phantom --out DIR [--scale S]
      Writes the phantom's CT, PET and MRI as NIfTI (ct.nii.gz, pet.nii.gz, mr.nii.gz).
  devices
      Lists OpenCL platforms and devices (use --device cpu|gpu|P:D or CLOSEUP_DEVICE).
)";

std::string mib(size_t b) { return std::to_string(b / (1024 * 1024)) + " MiB"; }

int cmd_devices() {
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
  }
  return 0;
}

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

struct OverviewOutputs {
  std::string image, raw_dir;
};

// The overview image as shown: where rays miss, the LUT's own background
// colour (so an inverted-gray MIP is white around the body).
std::vector<uint8_t> shown_rgba(const OverviewImage& img, Lut lut) {
  std::vector<uint8_t> out = img.rgba;
  const uint8_t bg = lut == Lut::InvertedGray ? 255 : 0;
  for (size_t i = 0; i < out.size(); i += 4)
    if (out[i + 3] == 0) out[i] = out[i + 1] = out[i + 2] = bg, out[i + 3] = 255;
  return out;
}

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

// Renders the overview of `ref` and writes the image and raw outputs.
OverviewImage render_overview(ClContext& cl, const Volume& ref, const OverviewSettings& s, int w, int h,
                              const OverviewOutputs& out) {
  const OverviewCamera cam = make_overview_camera(s, ref, w, h);
  DeviceVolumes dv(cl, {&ref});
  OverviewPass pass(cl, default_packet(cl.info()));
  OverviewRequest req;
  req.step = s.step;
  req.window = s.window ? *s.window : data_window(ref);
  req.lut = s.lut ? *s.lut : (ref.modality == Modality::PT ? Lut::InvertedGray : Lut::Gray);
  req.raw = !out.raw_dir.empty();
  pass.run(cam, dv, req);
  OverviewImage img = pass.read();
  const auto rgba = shown_rgba(img, req.lut);
  write_rgba8(out.image, w, h, rgba.data());
  if (!out.raw_dir.empty()) write_raw_outputs(out.raw_dir, img);
  return img;
}

int cmd_render(int argc, char** argv) {
  CliArgs a(argc, argv, 2,
            {"volume", "reference", "view", "azimuth", "elevation", "size", "fov-mm", "center-mm", "step",
             "window", "lut", "out", "raw-out", "device"},
            {"perspective"}, {"volume"});
  if (!a.positional().empty()) throw Error("unexpected argument '" + a.positional()[0] + "'");
  const auto specs = a.all("volume");
  if (specs.empty()) throw Error("render needs at least one --volume NAME=PATH");
  const auto out = a.get("out");
  if (!out) throw Error("render needs --out IMAGE");
  const auto reference = a.get("reference");
  if (!reference) throw Error("render needs --reference NAME (one of the --volume names)");

  std::map<std::string, std::string> paths;
  for (const auto& spec : specs) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
      throw Error("--volume '" + spec + "' must be NAME=PATH");
    const std::string name = spec.substr(0, eq);
    if (paths.count(name)) throw Error("--volume name '" + name + "' given twice");
    paths[name] = spec.substr(eq + 1);
  }
  if (!paths.count(*reference)) throw Error("--reference '" + *reference + "' names no --volume");

  OverviewSettings s;
  s.reference = *reference;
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
    if (!(*v > 0)) throw Error("--step must be > 0");
    s.step = *v;
  }
  if (auto v = a.pair("window")) {
    if (!(v->y > v->x)) throw Error("--window LO,HI needs LO < HI");
    s.window = *v;
  }
  s.perspective = a.has("perspective");
  glm::ivec2 size(1024, 1024);
  if (auto v = a.size("size")) size = *v;
  if (size.x <= 0 || size.y <= 0) throw Error("--size must be at least 1x1");

  // Only the volumes a view uses are loaded and uploaded: the overview shows
  // the reference alone.
  const std::string& path = paths[*reference];
  Volume ref = load_volume(path, *reference);
  if (ref.modality == Modality::Other) ref.modality = guess_modality(*reference);
  ClContext cl(a.get("device").value_or(""));
  render_overview(cl, ref, s, size.x, size.y, {*out, a.get("raw-out").value_or("")});
  std::printf("wrote %s\n", out->c_str());
  if (auto r = a.get("raw-out")) std::printf("wrote %s/overview_{value,position,depth}.exr\n", r->c_str());
  return 0;
}

int cmd_demo(int argc, char** argv) {
  CliArgs a(argc, argv, 2, {"out", "device"}, {});
  const std::string dir = a.get("out").value_or("out");
  ensure_directory(dir);
  const auto t0 = std::chrono::steady_clock::now();
  const Phantom ph = make_phantom(1.0);
  ClContext cl(a.get("device").value_or(""));
  OverviewSettings s;
  s.reference = "PET";
  const std::string image = (fs::path(dir) / "demo.png").string();
  const std::string raw = (fs::path(dir) / "raw").string();
  render_overview(cl, ph.pet, s, 1024, 1024, {image, raw});
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("closeup demo on %s (%.0f ms)\n", cl.info().name.c_str(), ms);
  std::printf("wrote %s\n", image.c_str());
  std::printf("wrote %s/overview_{value,position,depth}.exr\n", raw.c_str());
  return 0;
}

int cmd_phantom(int argc, char** argv) {
  CliArgs a(argc, argv, 2, {"out", "scale"}, {});
  const auto dir = a.get("out");
  if (!dir) throw Error("phantom needs --out DIR");
  const double scale = a.number("scale").value_or(1.0);
  if (!(scale > 0.0 && scale <= 2.0)) throw Error("--scale must be in (0, 2]");
  ensure_directory(*dir);
  const Phantom ph = make_phantom(scale);
  for (const auto& [v, file] : {std::pair{&ph.ct, "ct.nii.gz"}, {&ph.pet, "pet.nii.gz"}, {&ph.mr, "mr.nii.gz"}}) {
    const std::string path = (fs::path(*dir) / file).string();
    save_nifti(*v, path);
    std::printf("wrote %s (%dx%dx%d %s)\n", path.c_str(), v->dims.x, v->dims.y, v->dims.z, modality_name(v->modality));
  }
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
    if (cmd == "devices") return cmd_devices();
    if (cmd == "render") return cmd_render(argc, argv);
    if (cmd == "demo") return cmd_demo(argc, argv);
    if (cmd == "phantom") return cmd_phantom(argc, argv);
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
