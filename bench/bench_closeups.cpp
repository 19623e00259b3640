// closeup-bench closeups: the CPU target rows over the phantom's
// CT (512x512x162) and PET (128x128x162) — 16 3D closeups of r = 120 px over
// 62.5 mm per 3D style, 16 2D closeups of 240 px over 62.5 mm per 2D style —
// printing ms per frame for the closeup pass alone and for the whole frame
// (overview + closeups + composite) with the targets beside them, plus the
// error of a few pixels against the reference; then what each skip is worth
// (brick skipping, early ray termination: each off in turn, time and samples
// taken). The paper's Table 1 is closeup-bench table1 (bench_table1.cpp).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "bench/bench_common.h"
#include "host/scene/closeup_geometry.h"
#include "host/gpu/closeup_pass.h"
#include "host/phantom/demo_scene.h"
#include "host/gpu/device_volumes.h"
#include "host/scene/display.h"
#include "host/frame/frame.h"
#include "host/phantom/phantom.h"
#include "host/scene/transfer_function.h"
#include "tests/reference/closeup_reference.h"

namespace closeup::bench {

namespace {
using Clock = std::chrono::steady_clock;

// A style to measure: 3D or 2D, its style enum value, the volumes shown.
struct StyleCase {
  bool is3d;
  int style;  // Style3D or Style2D
  std::vector<std::string> names;
  std::vector<int> dev;
  std::string name() const {
    return is3d ? style3d_name(Style3D(style)) : std::string("2d-") + style2d_name(Style2D(style));
  }
};

// n closeups of radius radius_px on a ceil(sqrt(n)) grid, their volume
// domains spread over the body. 2D closeups are squares
// of the same extent, their alignments cycling through axial, coronal,
// sagittal and oblique; slabs (MIP, mean, fused) are 10 mm thick.
std::vector<Closeup> grid_closeups(int n, int size, const StyleCase& sc, const Phantom& ph, double domain_mm,
                                   double radius_px) {
  const int k = int(std::ceil(std::sqrt(double(n))));
  const double cell = double(size) / k;
  const double r = radius_px;
  std::vector<Closeup> out;
  const std::vector<Lesion>& les = ph.lesions;
  for (int i = 0; i < n; ++i) {
    Closeup c;
    c.volumes = sc.names;
    const Lesion& l = les[size_t(i) % les.size()];
    c.center_mm = l.center_mm + glm::dvec3((i / int(les.size())) * 7.0, 0, -(i / int(les.size())) * 5.0);
    c.size_mm = domain_mm;
    c.center_px = glm::dvec2((i % k + 0.5) * cell, (i / k + 0.5) * cell);
    if (sc.is3d) {
      c.kind = CloseupKind::Volume3D;
      c.style3d = Style3D(sc.style);
      c.rotation = glm::normalize(glm::dvec4(1.0, 0.1 * i, 0.05 * i, 0.2));
      c.radius_px = r;
      c.iso_value = 300.0;
    } else {
      c.kind = CloseupKind::Slice2D;
      c.style2d = Style2D(sc.style);
      c.size_px = glm::dvec2(2 * r, 2 * r);
      c.alignment = Alignment(i % 4);
      c.normal = glm::normalize(glm::dvec3(0.2 + 0.05 * i, -0.3, 0.9));
      c.thickness_mm = sc.style == int(Style2D::Slice) ? 0.0 : 10.0;
    }
    out.push_back(c);
  }
  return out;
}

// The CPU targets (ms): the closeup pass and the whole frame.
constexpr double kTarget3dMs = 100.0, kTarget2dMs = 30.0, kTargetFrameMs = 250.0;

// What each skip is worth: the closeup pass with brick
// skipping and early ray termination each switched off in turn (the
// termination by an opacity cutoff out of reach), its median time and, from
// one run of the counting build, the samples it took and skipped.
void skip_rows(const Options& opt, ClContext& cl, const DeviceVolumes& dv, const std::vector<ShownVolume>& shown,
               const std::vector<CuCloseup>& base, const std::string& style) {
  struct Config {
    const char* name;
    bool bricks, termination;
  };
  const Config configs[] = {{"all skips", true, true}, {"no brick skip", false, true}, {"no early termination", true, false}};
  double ms_all = 0;
  for (const Config& k : configs) {
    std::vector<CuCloseup> cus = base;
    if (!k.termination)
      for (CuCloseup& c : cus) c.opacity_cutoff = 2.0f;  // accumulated opacity never reaches 2
    CloseupPass timed(cl, k.bricks), counted(cl, k.bricks, 0, true);
    const double med = warm_median_ms(opt.runs, [&] { timed.run(cus, dv, shown, opt.size, opt.size); });
    counted.run(cus, dv, shown, opt.size, opt.size);
    const SampleCounts& n = counted.counts();
    if (ms_all == 0) ms_all = med;
    std::printf("skips  16  %-17s %-22s closeups %8.1f ms (%4.2fx of all skips)  samples %6.1f M: taken %6.1f M, "
                "bricks %5.1f%%, stopped %5.1f%%\n",
                style.c_str(), k.name, med, med / ms_all, double(n.total) * 1e-6, double(n.taken) * 1e-6,
                100.0 * double(n.brick) / double(std::max<uint64_t>(1, n.total)),
                100.0 * double(n.stopped()) / double(std::max<uint64_t>(1, n.total)));
  }
}
// What shading costs: the closeup pass of each shaded
// style beside its unshaded form, back to back in one run, on the same 16
// closeups: shading (and gradient modulation) off for every volume; for
// ghosting, whose factor needs the gradient even unshaded, its unshaded form
// is fusion of the same volumes. The target: shaded <= 1.5x unshaded.
constexpr double kShadingTarget = 1.5;
void shading_rows(const Options& opt, ClContext& cl, const DeviceVolumes& dv, const std::vector<ShownVolume>& shown,
                  const Phantom& ph, const std::vector<StyleCase>& styles) {
  std::vector<ShownVolume> flat = shown;
  for (ShownVolume& s : flat) s.shading = ShadingParams{};  // on = false, gradient_scale = 0
  CloseupPass pass(cl);
  for (const StyleCase& sc : styles) {
    if (!opt.style.empty() && opt.style != sc.name()) continue;
    StyleCase plain = sc;
    if (sc.style == int(Style3D::Ghosting)) plain.style = int(Style3D::Fusion);
    std::vector<CuCloseup> lit, unlit;
    const double domain = 64 * ph.ct.min_spacing();
    for (const Closeup& c : grid_closeups(16, opt.size, sc, ph, domain, 120.0))
      lit.push_back(make_cu_closeup(c, sc.dev, dv, shown, closeup_step(c, 0.5)));
    for (const Closeup& c : grid_closeups(16, opt.size, plain, ph, domain, 120.0))
      unlit.push_back(make_cu_closeup(c, plain.dev, dv, flat, closeup_step(c, 0.5)));
    const WallCpu shaded = warm_median_wall_cpu(opt.runs, [&] { pass.run(lit, dv, shown, opt.size, opt.size); });
    const WallCpu unshaded = warm_median_wall_cpu(opt.runs, [&] { pass.run(unlit, dv, flat, opt.size, opt.size); });
    const double ratio = shaded.wall / unshaded.wall, cpu_ratio = shaded.cpu / unshaded.cpu;
    std::printf("shade  16  %-17s shaded %8.1f ms  unshaded (%s) %8.1f ms  %5.2fx; cpu %8.1f / %8.1f ms  %5.2fx "
                "(target %.1fx: %s)\n",
                sc.name().c_str(), shaded.wall, plain.name().c_str(), unshaded.wall, ratio, shaded.cpu, unshaded.cpu,
                cpu_ratio, kShadingTarget, cpu_ratio <= kShadingTarget ? "met" : "over");
  }
}
}  // namespace

int bench_closeups(const Options& opt) {
  const Phantom ph = make_phantom(opt.scale);
  ClContext cl(ClOptions{opt.device, opt.packet});
  std::printf("closeups (CPU targets) on %s; %dx%d, CT %dx%dx%d + PET %dx%dx%d, step 0.5, %d runs (median)\n",
              cl.info().name.c_str(), opt.size, opt.size, ph.ct.dims.x, ph.ct.dims.y, ph.ct.dims.z, ph.pet.dims.x,
              ph.pet.dims.y, ph.pet.dims.z, opt.runs);
  DeviceVolumes dv(cl, {&ph.ct, &ph.pet});
  std::vector<ShownVolume> shown(2);
  shown[0].modality = Modality::CT;
  shown[0].window = {-160, 240};
  shown[0].tf = make_tf_table(default_tf(Modality::CT, shown[0].window));
  shown[1].modality = Modality::PT;
  shown[1].window = data_window(ph.pet);
  shown[1].lut = Lut::InvertedGray;
  shown[1].fused_lut = Lut::Hot;
  shown[1].tf = make_tf_table(default_tf(Modality::PT, shown[1].window));
  CloseupPass pass(cl);
  CsvWriter csv(opt.csv, "table,closeups,style,size_px,domain_mm,closeup_ms,frame_ms,fps,tiles,max_err,target_ms,frame_target_ms");

  // The whole frame, through the frame renderer (overview re-cast each run).
  PhantomFrame pf(ph);
  const StyleCase cases[] = {{true, int(Style3D::Mip), {"CT"}, {0}},
                             {true, int(Style3D::Dvr), {"CT"}, {0}},
                             {true, int(Style3D::Iso), {"CT"}, {0}},
                             {true, int(Style3D::Fusion), {"CT", "PET"}, {0, 1}},
                             {true, int(Style3D::PetModulatedCt), {"CT", "PET"}, {0, 1}},
                             {true, int(Style3D::Ghosting), {"CT", "PET"}, {0, 1}},
                             {false, int(Style2D::Slice), {"CT"}, {0}},
                             {false, int(Style2D::Mip), {"CT"}, {0}},
                             {false, int(Style2D::Mean), {"CT"}, {0}},
                             {false, int(Style2D::Fused), {"CT", "PET"}, {0, 1}}};
  auto run_case = [&](const char* table, int n, const StyleCase& sc, double domain_mm, double radius) {
    if (!opt.style.empty() && opt.style != sc.name()) return;
    const auto cs = grid_closeups(n, opt.size, sc, ph, domain_mm, radius);
    std::vector<CuCloseup> cus;
    for (const Closeup& c : cs) cus.push_back(make_cu_closeup(c, sc.dev, dv, shown, closeup_step(c, 0.5)));
    const double med = warm_median_ms(opt.runs, [&] { pass.run(cus, dv, shown, opt.size, opt.size); });
    // Error of a sample of pixels against the double-precision reference.
    const auto rgba = pass.read_rgba();
    const auto ids = pass.read_ids();
    double max_err = 0;
    for (int i = 0; i < 200; ++i) {
      const int x = int((i * 7919) % opt.size), y = int((i * 104729) % opt.size);
      const int id = ids[size_t(y) * opt.size + x];
      if (id < 0) continue;
      std::vector<const Volume*> vols;
      std::vector<const ShownVolume*> sh;
      for (int d : sc.dev) {
        vols.push_back(d == 0 ? &ph.ct : &ph.pet);
        sh.push_back(&shown[size_t(d)]);
      }
      const glm::dvec4 ref =
          reference::closeup_pixel(cs[size_t(id)], vols, sh, 0.5, x, y, glm::dvec3(0.06, 0.06, 0.07));
      max_err = std::max(max_err, glm::length(glm::dvec3(ref) - glm::dvec3(rgba[size_t(y) * opt.size + x])));
    }
    const double frame = pf.frame_ms(cl, cs, sc.names, opt.size, opt.runs);
    const double size_px = sc.is3d ? cs[0].radius_px.value() : cs[0].size_px->x;
    const bool target = std::string(table) == "target";
    const double goal = sc.is3d ? kTarget3dMs : kTarget2dMs;
    std::printf("%-6s %3d  %-17s %s=%4.0f  %6.1f mm  closeups %8.1f ms", table, n, sc.name().c_str(),
                sc.is3d ? "r" : "w", size_px, domain_mm, med);
    if (target) std::printf(" (target %3.0f: %s)", goal, med <= goal ? "met " : "over");
    std::printf("  frame %8.1f ms (%5.1f fps)", frame, 1000.0 / frame);
    if (target) std::printf(" (target %3.0f: %s)", kTargetFrameMs, frame <= kTargetFrameMs ? "met " : "over");
    std::printf("  tiles %5zu  max err %.4f\n", pass.tile_count(), max_err);
    csv.row({table, std::to_string(n), sc.name(), fmt(size_px), fmt(domain_mm), fmt(med), fmt(frame),
             fmt(1000.0 / frame), std::to_string(pass.tile_count()), fmt(max_err), target ? fmt(goal) : "",
             target ? fmt(kTargetFrameMs) : ""});
  };
  // The CPU target: 16 closeups of radius 120 px (2D: 240 px squares) over
  // 64^3-voxel (62.5 mm) domains.
  if (!opt.shading_only)
    for (const StyleCase& sc : cases) run_case("target", 16, sc, 64 * ph.ct.min_spacing(), 120.0);
  // Shaded against unshaded, for the styles that shade.
  if (!opt.target_only) {
    std::vector<StyleCase> shaded;
    for (const StyleCase& sc : cases)
      if (sc.is3d && sc.style != int(Style3D::Mip) && sc.style != int(Style3D::Iso)) shaded.push_back(sc);
    shading_rows(opt, cl, dv, shown, ph, shaded);
  }
  // The skips, on the target's closeups of the styles that composite.
  for (const StyleCase& sc : cases) {
    if (opt.target_only || opt.shading_only) break;
    if (!sc.is3d || (sc.style != int(Style3D::Dvr) && sc.style != int(Style3D::Fusion))) continue;
    if (!opt.style.empty() && opt.style != sc.name()) continue;
    std::vector<CuCloseup> cus;
    for (const Closeup& c : grid_closeups(16, opt.size, sc, ph, 64 * ph.ct.min_spacing(), 120.0))
      cus.push_back(make_cu_closeup(c, sc.dev, dv, shown, closeup_step(c, 0.5)));
    skip_rows(opt, cl, dv, shown, cus, sc.name());
  }
  if (!opt.csv.empty()) std::printf("wrote %s\n", opt.csv.c_str());
  return 0;
}

PhantomFrame::PhantomFrame(const Phantom& ph) {
  scene = figure1_scene(ph, PhantomFiles{"ct", "pet", "mr", ""});
  vols.by_index.resize(3);
  vols.by_index[0] = std::make_unique<Volume>(ph.ct);
  vols.by_index[1] = std::make_unique<Volume>(ph.pet);
}

double PhantomFrame::frame_ms(ClContext& cl, const std::vector<Closeup>& cs, const std::vector<std::string>& names,
                              int size, int runs) {
  Scene s = scene;
  s.image = {size, size};
  s.closeups = cs;
  for (Closeup& c : s.closeups) c.volumes = names;
  if (!renderer) renderer = std::make_unique<FrameRenderer>(cl);
  FrameOptions fo;
  fo.run_layout = false;
  renderer->render(s, vols, fo);  // warm-up and upload
  std::vector<double> ms;
  for (int r = 0; r < runs; ++r) {
    renderer->invalidate();
    const auto t0 = Clock::now();
    renderer->render(s, vols, fo);
    ms.push_back(ms_since(t0));
  }
  return median(ms);
}

}  // namespace closeup::bench
