// closeup-bench accuracy, closeup passes: for each
// 3D closeup style (mip, dvr, iso, fusion, pet-modulated-ct, ghosting) and
// the 2D slab styles (slab MIP, slab mean), time against colour error over
// the settings the closeup pass has: the step (3D: along the ray; 2D: the
// slab sampling along the normal), brick skipping on/off, the packet width
// (1/4/8/16 on CPUs: time, and the largest colour difference between widths
// for the same frame), and for the compositing styles the early
// termination threshold (CuCloseup::opacity_cutoff, set per closeup).
//
// No knob: the brick size (CU_BRICK_SHIFT, a compile-time constant shared by
// host and kernels) and the voxel storage (the device pool is 16-bit only;
// a float pool would mean a second sampling path in every kernel): neither
// is a small, clean change, so neither is swept.
//
// The converged reference, per sampled pixel: tests/reference's
// closeup_pixel (double precision, front-to-back compositing, its own axes
// and lattice) at steps halved from 1/4 voxel until halving changes no colour
// channel by more than 1e-4 (or 1/512 voxel, counted as unconverged); its
// MIP styles take the interpolant's exact max (no step error). That
// reference is the one place where a shading term enters the styles'
// definitions (its render3d); the bench only calls it. Errors: colour 0-1
// per channel, RMSE over channels, 99th percentile and max of each pixel's
// largest channel error, PSNR = 10 log10(1 / MSE). Times: the wall and the
// process CPU medians of warm runs; "x fix" is the CPU time over the fixed
// step 0.5's (the steadier of the two on a shared machine).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/bench_common.h"
#include "host/core/error.h"
#include "host/gpu/closeup_pass.h"
#include "host/gpu/device_volumes.h"
#include "host/phantom/random.h"
#include "host/scene/display.h"
#include "host/scene/transfer_function.h"
#include "kernels/shared/classify.h"
#include "kernels/shared/params.h"
#include "tests/reference/closeup_reference.h"

namespace closeup::bench {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr double kDefaultStep = 0.5;
const glm::dvec3 kBackground(CU_CLOSEUP_BACKGROUND_R, CU_CLOSEUP_BACKGROUND_G, CU_CLOSEUP_BACKGROUND_B);

struct StyleCase {
  bool is3d;
  int style;
  std::vector<int> dev;  // device volumes: 0 CT, 1 PET
  std::string name() const {
    return is3d ? style3d_name(Style3D(style)) : std::string("slab-") + style2d_name(Style2D(style));
  }
  // The styles that composite front to back (an early-termination threshold).
  bool composites() const {
    return is3d && (style == int(Style3D::Dvr) || style == int(Style3D::Fusion) ||
                    style == int(Style3D::PetModulatedCt) || style == int(Style3D::Ghosting));
  }
};

// Four closeups on a 2x2 grid over the lesions, 62.5 mm (64 CT voxel)
// domains; 2D: 10 mm slabs, axial, coronal, sagittal and oblique.
std::vector<Closeup> closeups_for(const StyleCase& sc, const Phantom& ph, int size) {
  std::vector<Closeup> out;
  const double cell = 0.5 * size, r = 0.5 * cell - 2.0;
  for (int i = 0; i < 4; ++i) {
    Closeup c;
    c.volumes = sc.dev.size() == 2 ? std::vector<std::string>{"CT", "PET"} : std::vector<std::string>{"CT"};
    c.center_mm = ph.lesions[size_t(i) % ph.lesions.size()].center_mm;
    c.size_mm = 64 * ph.ct.min_spacing();
    c.center_px = glm::dvec2((i % 2 + 0.5) * cell, (i / 2 + 0.5) * cell);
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
      c.normal = glm::normalize(glm::dvec3(0.2, -0.3, 0.9));
      c.thickness_mm = 10.0;
    }
    out.push_back(c);
  }
  return out;
}

struct RefPixel {
  int x, y, id;
  glm::dvec3 rgb;
};

struct Converged {
  std::vector<RefPixel> pixels;
  int unconverged = 0;
  double finest_step = 1;
};

Converged converged_reference(const std::vector<Closeup>& cs, const std::vector<const Volume*>& vols,
                              const std::vector<const ShownVolume*>& shown, int size, int count) {
  SplitMix64 rng(11);
  Converged c;
  int tries = 0;
  while (int(c.pixels.size()) < count && tries++ < 50 * count) {
    RefPixel p;
    p.x = rng.uniform_int(0, size - 1);
    p.y = rng.uniform_int(0, size - 1);
    p.id = reference::closeup_id(cs, p.x, p.y);
    if (p.id < 0) continue;
    const Closeup& cu = cs[size_t(p.id)];
    double step = 0.25;
    glm::dvec3 prev(reference::closeup_pixel(cu, vols, shown, step, p.x, p.y, kBackground));
    bool ok = false;
    while (step > 1.0 / 512.0) {
      step *= 0.5;
      const glm::dvec3 v(reference::closeup_pixel(cu, vols, shown, step, p.x, p.y, kBackground));
      const glm::dvec3 d = glm::abs(v - prev);
      prev = v;
      if (std::max({d.x, d.y, d.z}) <= 1e-4) {
        ok = true;
        break;
      }
    }
    if (!ok) ++c.unconverged;
    c.finest_step = std::min(c.finest_step, step);
    p.rgb = prev;
    c.pixels.push_back(p);
  }
  return c;
}

struct Errors {
  double rmse = 0, p99 = 0, max = 0, psnr = 0;
};

Errors errors(const std::vector<glm::vec4>& rgba, int size, const Converged& ref) {
  std::vector<double> e;
  double sq = 0;
  for (const RefPixel& p : ref.pixels) {
    const glm::dvec3 d = glm::abs(glm::dvec3(rgba[size_t(p.y) * size + p.x]) - p.rgb);
    e.push_back(std::max({d.x, d.y, d.z}));
    sq += glm::dot(d, d);
  }
  Errors out;
  if (e.empty()) return out;
  std::sort(e.begin(), e.end());
  const double mse = sq / (3.0 * double(e.size()));
  out.rmse = std::sqrt(mse);
  out.p99 = e[size_t(0.99 * double(e.size() - 1))];
  out.max = e.back();
  out.psnr = mse > 0 ? 10.0 * std::log10(1.0 / mse) : 999.0;
  return out;
}

struct Setting {
  std::string knob;  // "step" (fixed), "adaptive", "skip", "packet", "cutoff"
  double step = kDefaultStep;
  bool skip = true;
  int packet = 0;    // 0: the device's choice
  float cutoff = kOpacityCutoff;
  float refine = CU_DEFAULT_REFINE_BOUND;  // CuCloseup::refine_bound (0: the fixed step; only styles that composite)
  bool is_default(bool composites) const {
    return step == default_step(composites) && skip && packet == 0 && cutoff == kOpacityCutoff &&
           refine == CU_DEFAULT_REFINE_BOUND;
  }
  // The lattice step a frame at step kDefaultStep casts a style at
  // (closeup_step: the compositing styles' adaptive lattice is coarser).
  static double default_step(bool composites) { return composites ? kAdaptiveLatticeOfStep * kDefaultStep : kDefaultStep; }
};

struct Row {
  Setting s;
  int packet = 0;
  double ms = 0, cpu_ms = 0;  // wall and process CPU medians (bench_common.h warm_median_wall_cpu)
  Errors err;
  double packet_diff = 0;  // largest colour difference from the device's packet width (same settings)
  // Largest colour difference from the reference at the row's own step, at
  // the reference pixels: what is not the step's error (float rounding, or a
  // kernel that departs from the style's definition). Step rows only.
  double same_step_diff = -1;
  bool front = false;
};


// The shown volumes of the closeups: CT with a soft-tissue window and its
// default TF, PET inverted gray (hot when fused) over its data window.
std::vector<ShownVolume> shown_volumes(const Phantom& ph) {
  std::vector<ShownVolume> shown(2);
  shown[0].modality = Modality::CT;
  shown[0].window = {-160, 240};
  shown[0].tf = make_tf_table(default_tf(Modality::CT, shown[0].window));
  shown[1].modality = Modality::PT;
  shown[1].window = data_window(ph.pet);
  shown[1].lut = Lut::InvertedGray;
  shown[1].fused_lut = Lut::Hot;
  shown[1].tf = make_tf_table(default_tf(Modality::PT, shown[1].window));
  return shown;
}

// What a style sweeps: the fixed step; for the compositing styles the
// adaptive step (kernels/shared/classify.h) on lattices of 0.5, 1 (the
// default, closeup_step) and 2 at a few bounds, the default among them, and
// the early termination threshold; skipping off; the other packet widths
// (after the default, whose colours they are compared with).
std::vector<Setting> settings_for(const Options& opt, const ClContext& cl, bool composites) {
  std::vector<Setting> settings;
  const double base = Setting::default_step(composites);
  for (double st : opt.quick ? std::vector<double>{0.25, 0.5, 1.0, 2.0}
                             : std::vector<double>{0.125, 0.25, 0.5, 1.0, 2.0, 4.0})
    settings.push_back({"step", st, true, 0, kOpacityCutoff, composites ? 0.0f : CU_DEFAULT_REFINE_BOUND});
  if (composites) {
    for (double st : {0.5, 1.0, 2.0})
      for (float b : {0.0025f, 0.005f, CU_DEFAULT_REFINE_BOUND, 0.02f})
        settings.push_back({"adaptive", st, true, 0, kOpacityCutoff, b});
    for (float c : {0.9f, 0.95f, 0.999f, 1.0f}) settings.push_back({"cutoff", base, true, 0, c});
  }
  settings.push_back({"skip", base, false});
  if (!cl.info().is_gpu)
    for (int p : {1, 4, 8, 16})
      if (p != cl.packet()) settings.push_back({"packet", base, true, p});
  return settings;
}

// One setting of one style: time, colour errors, and its differences from
// the reference at its own step (step rows) and from the default (packet rows).
Row measure(const Options& opt, ClContext& cl, const DeviceVolumes& dv, const std::vector<ShownVolume>& shown,
            const StyleCase& sc, const std::vector<Closeup>& cs, const std::vector<const Volume*>& vols,
            const std::vector<const ShownVolume*>& sh, const Converged& ref, int size, const Setting& st,
            std::vector<glm::vec4>& base_rgba) {
  CloseupPass pass(cl, st.skip, st.packet);
  std::vector<CuCloseup> cus;
  for (const Closeup& c : cs) {
    cus.push_back(make_cu_closeup(c, sc.dev, dv, shown, st.step));
    cus.back().opacity_cutoff = st.cutoff;
    cus.back().refine_bound = sc.composites() ? st.refine : 0.0f;
  }
  Row row;
  const WallCpu t = warm_median_wall_cpu(opt.runs, [&] { pass.run(cus, dv, shown, size, size); });
  row.ms = t.wall;
  row.cpu_ms = t.cpu;
  const auto rgba = pass.read_rgba();
  row.s = st;
  row.packet = pass.packet();
  row.err = errors(rgba, size, ref);
  if (st.is_default(sc.composites())) base_rgba = rgba;
  if (st.knob == "step")
    for (const RefPixel& p : ref.pixels) {
      const glm::dvec3 v(reference::closeup_pixel(cs[size_t(p.id)], vols, sh, st.step, p.x, p.y, kBackground));
      const glm::dvec3 d = glm::abs(glm::dvec3(rgba[size_t(p.y) * size + p.x]) - v);
      row.same_step_diff = std::max({row.same_step_diff, d.x, d.y, d.z});
    }
  if (st.knob == "packet" && !base_rgba.empty())
    for (size_t i = 0; i < rgba.size(); ++i) {
      const glm::vec4 d = glm::abs(rgba[i] - base_rgba[i]);
      row.packet_diff = std::max({row.packet_diff, double(d.x), double(d.y), double(d.z)});
    }
  return row;
}

// The table on stdout and DIR/closeup_<style>.csv; each row's CPU time
// also as a ratio to the fixed step kDefaultStep's (cpu_x_fixed).
void write_rows(const Options& opt, const StyleCase& sc, const std::vector<Row>& rows) {
  CsvWriter csv((fs::path(opt.out) / ("closeup_" + sc.name() + ".csv")).string(),
                "pass,style,knob,mode,step,refine,packet,skip,cutoff,ms_median,rmse,p99,max,psnr_db,rmse_pct,p99_pct,"
                "max_pct,packet_diff,same_step_diff,front,default,cpu_ms,cpu_x_fixed");
  double fixed_cpu = 0;
  for (const Row& r : rows)
    if (r.s.knob == "step" && r.s.step == kDefaultStep) fixed_cpu = r.cpu_ms;
  for (const Row& r : rows) {
    const std::string same = r.same_step_diff < 0 ? "" : fmt(r.same_step_diff);
    const double x = fixed_cpu > 0 ? r.cpu_ms / fixed_cpu : 0.0;
    const bool is_default = r.s.is_default(sc.composites());
    std::printf("%-8s %6.3f %6.3f %5s %6d %7.3f %10.1f %8.1f %6.2f %10.3g %10.3g %10.3g %8.1f %12.3g %10s %6s%s\n", r.s.knob.c_str(),
                r.s.step, sc.composites() ? double(r.s.refine) : 0.0, r.s.skip ? "on" : "off", r.packet, double(r.s.cutoff), r.ms, r.cpu_ms, x, r.err.rmse, r.err.p99,
                r.err.max, r.err.psnr, r.packet_diff, same.c_str(), r.front ? "yes" : "", is_default ? "  (default)" : "");
    csv.row({"closeup", sc.name(), r.s.knob, r.s.knob, fmt(r.s.step), fmt(sc.composites() ? r.s.refine : 0.0f), std::to_string(r.packet),
             r.s.skip ? "1" : "0", fmt(r.s.cutoff), fmt(r.ms), fmt(r.err.rmse), fmt(r.err.p99), fmt(r.err.max),
             fmt(r.err.psnr), fmt(100 * r.err.rmse), fmt(100 * r.err.p99), fmt(100 * r.err.max),
             fmt(r.packet_diff), same, r.front ? "1" : "0", is_default ? "1" : "0", fmt(r.cpu_ms), fmt(x)});
  }
}

}  // namespace

// Writes DIR/closeup_<style>.csv for each style (plots: plot_accuracy.py).
void closeup_accuracy(const Options& opt, ClContext& cl, const Phantom& ph) {
  const int size = std::min(opt.size, opt.quick ? 256 : 512);  // 4 closeups of r = size/4: enough pixels
  DeviceVolumes dv(cl, {&ph.ct, &ph.pet});
  const std::vector<ShownVolume> shown = shown_volumes(ph);
  const StyleCase cases[] = {{true, int(Style3D::Mip), {0}},
                             {true, int(Style3D::Dvr), {0}},
                             {true, int(Style3D::Iso), {0}},
                             {true, int(Style3D::Fusion), {0, 1}},
                             {true, int(Style3D::PetModulatedCt), {0, 1}},
                             {true, int(Style3D::Ghosting), {0, 1}},
                             {false, int(Style2D::Mip), {0}},
                             {false, int(Style2D::Mean), {0}}};
  bool any = false;
  const bool all = opt.style.empty() || opt.style == "closeups";
  for (const StyleCase& sc : cases) any = any || all || opt.style == sc.name();
  if (!any)
    throw Error("accuracy: --style must be overview, closeups, mip, dvr, iso, fusion, pet-modulated-ct, ghosting, slab-mip or "
                "slab-mean, got '" + opt.style + "'");
  std::printf("\ncloseups, time against colour error, %dx%d, 4 closeups of r = %d px over 62.5 mm, %d runs (median)\n",
              size, size, size / 4 - 2, opt.runs);
  for (const StyleCase& sc : cases) {
    if (!all && opt.style != sc.name()) continue;
    const auto cs = closeups_for(sc, ph, size);
    std::vector<const Volume*> vols;
    std::vector<const ShownVolume*> sh;
    for (int d : sc.dev) {
      vols.push_back(d == 0 ? &ph.ct : &ph.pet);
      sh.push_back(&shown[size_t(d)]);
    }
    const auto t_ref = Clock::now();
    const Converged ref = converged_reference(cs, vols, sh, size, opt.quick ? 150 : 500);
    std::printf("\n%s: converged reference at %zu pixels (finest step 1/%.0f voxel, %d unconverged, %.1f s)\n",
                sc.name().c_str(), ref.pixels.size(), 1.0 / ref.finest_step, ref.unconverged,
                std::chrono::duration<double>(Clock::now() - t_ref).count());
    std::printf("%-8s %6s %6s %5s %6s %7s %10s %8s %6s %10s %10s %10s %8s %12s %10s %6s\n", "knob", "step", "refine", "skip", "packet",
                "cutoff", "ms/frame", "cpu ms", "x fix", "rmse", "p99", "max", "psnr dB", "packet diff", "vs ref@step", "front");
    const std::vector<Setting> ss = settings_for(opt, cl, sc.composites());
    std::vector<Row> rows;
    std::vector<glm::vec4> base_rgba;  // the default setting's colours (packet differences)
    for (const Setting& st : ss) rows.push_back(measure(opt, cl, dv, shown, sc, cs, vols, sh, ref, size, st, base_rgba));
    mark_front(rows);
    write_rows(opt, sc, rows);
  }
}

}  // namespace closeup::bench
