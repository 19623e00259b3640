// closeup-bench accuracy --out DIR: run time against error for the
// overview MIP; the closeup passes are in bench_accuracy_closeups.cpp.
// --style overview runs only this part, --style closeups only the
// closeups, --style S only closeup style S. For the phantom's CT and PET, a
// real MRI (Colin27, mricron-data) and nibabel's small sharp test volumes
// (python3-nibabel: standard.nii.gz, 4x5x7; anatomical.nii), it sweeps what
// trades time for error — the step (0.125 to 4 voxels), the MIP mode
// (sampled, refined, exact), packet width, brick skipping — and measures
// each setting's median frame time, its time against `sampled` at the same
// step (the two run alternately, so that a changing load weighs on both
// alike) and its error against an exact double-precision
// reference. Writes one CSV per volume and, through bench/plot_accuracy.py
// (matplotlib), one plot per volume: error (log) against time, the Pareto
// front marked, the default circled.
//
// The reference, at a fixed random set of pixels: tests/reference's
// reference_pixel_exact (its own camera, box clipping and trilinear), the
// maximum of the trilinear interpolant along the ray found piece by piece
// between the ray's crossings of the voxel-centre planes, in closed form.
// It needs no step, so it holds on sharp volumes too, where dense samples
// converge only linearly at the creases on cell faces (a reference made of
// halved steps can settle while it is still below such a crease). Each run
// prints how far dense samples at 1/64 voxel rise above it (they lie on the
// interpolant, so by no more than rounding).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/bench_common.h"
#include "host/core/error.h"
#include "host/gpu/device_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/io/volume_io.h"
#include "host/phantom/phantom.h"
#include "host/phantom/random.h"
#include "host/scene/camera.h"
#include "host/scene/display.h"
#include "tests/reference/overview_reference.h"

namespace closeup::bench {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kColin27 = "/usr/share/mricron/templates/ch2.nii.gz";
constexpr const char* kNibabelData = "/usr/lib/python3/dist-packages/nibabel/tests/data/";
constexpr double kDefaultStep = 0.5;

struct RefPoint {
  int x, y;
  double value;  // the interpolant's max along the ray (NaN: miss)
};

struct Reference {
  std::vector<RefPoint> points;
  double dense_above = 0;  // largest (dense sample - reference) at the same pixels: <= rounding if it holds
};

// The reference at `count` random pixels: the interpolant's exact max along
// each ray (reference_pixel_exact), checked against dense samples at 1/64
// voxel, which lie on the interpolant and so can never exceed it.
Reference exact_reference(const Volume& vol, const OverviewSettings& s, int size, int count) {
  const auto rc = reference::reference_camera(s, vol, size, size);
  SplitMix64 rng(7);
  Reference r;
  for (int i = 0; i < count; ++i) {
    RefPoint p;
    p.x = rng.uniform_int(0, size - 1);
    p.y = rng.uniform_int(0, size - 1);
    p.value = reference::reference_pixel_exact(vol, rc, kDefaultStep, p.x, p.y).value;
    if (!std::isnan(p.value))
      r.dense_above = std::max(r.dense_above, reference::reference_pixel(vol, rc, 1.0 / 64.0, p.x, p.y).value - p.value);
    r.points.push_back(p);
  }
  return r;
}

struct Errors {
  double rmse = 0, p99 = 0, max = 0;
  int misses = 0;  // pixels where one of the two hit and the other did not
};

Errors errors(const OverviewImage& img, const Reference& ref) {
  std::vector<double> e;
  Errors out;
  double sq = 0;
  for (const RefPoint& p : ref.points) {
    const float v = img.value[size_t(p.y) * img.width + p.x];
    if (std::isnan(p.value) && std::isnan(v)) continue;
    if (std::isnan(p.value) != std::isnan(v)) {
      ++out.misses;  // grazing rays at the box outline
      continue;
    }
    const double d = std::abs(double(v) - p.value);
    e.push_back(d);
    sq += d * d;
  }
  if (e.empty()) return out;
  std::sort(e.begin(), e.end());
  out.rmse = std::sqrt(sq / double(e.size()));
  out.p99 = e[size_t(0.99 * double(e.size() - 1))];
  out.max = e.back();
  return out;
}

// Median time of `run` against that of `base`, the two run alternately
// (`runs` each after a warm-up), so that a load changing during the run
// weighs on both alike.
template <class Base, class Run>
double alternating_ratio(int runs, Base&& base, Run&& run) {
  base();
  run();
  std::vector<double> a, b;
  for (int r = 0; r < runs; ++r) {
    auto t0 = Clock::now();
    base();
    a.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    t0 = Clock::now();
    run();
    b.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  return median(b) / median(a);
}

struct Setting {
  MipMode mode;
  double step;
  int packet;        // 0: the device's choice
  bool skip;
};

struct Row {
  Setting s;
  int packet = 0;
  double ms = 0;
  Errors err;
  double packet_diff = 0;  // largest value difference from the device's packet width (same settings)
  double vs_sampled = 1;   // time against sampled at the same step and packet width (skipping on), run alternately
  bool front = false, is_default = false;
};

// --quick: sampled at the default step only.
std::vector<Setting> overview_settings(const ClContext& cl, bool quick) {
  std::vector<Setting> settings;
  for (double st : {0.125, 0.25, 0.5, 1.0, 2.0, 4.0})
    if (!quick || st == kDefaultStep) settings.push_back({MipMode::Sampled, st, 0, true});
  // Refined and exact walk the cells: the step only places the lattice
  // that decides which grazing rays count as misses.
  settings.push_back({MipMode::Refined, kDefaultStep, 0, true});
  settings.push_back({MipMode::Exact, kDefaultStep, 0, true});
  settings.push_back({MipMode::Refined, kDefaultStep, 0, false});
  if (!cl.info().is_gpu)
    for (int p : {1, 4, 8, 16})
      if (p != cl.packet()) settings.push_back({MipMode::Refined, kDefaultStep, p, true});
  return settings;
}

// The overview MIP of the phantom's CT and PET, of Colin27 and of nibabel's
// test volumes: DIR/overview_<volume>.csv.
void overview_accuracy(const Options& opt, ClContext& cl, const Phantom& ph) {
  const std::vector<std::string> names = {"ct", "pet", "mr", "nib_standard", "nib_anatomical"};
  if (!opt.volume.empty() && std::find(names.begin(), names.end(), opt.volume) == names.end())
    throw Error("--volume must be one of ct, pet, mr, nib_standard, nib_anatomical");
  const Volume mr = load_volume(kColin27, "MR", Modality::MR);
  const Volume nib_standard = load_volume(std::string(kNibabelData) + "standard.nii.gz", "standard", Modality::Other);
  const Volume nib_anat = load_volume(std::string(kNibabelData) + "anatomical.nii", "anatomical", Modality::MR);
  std::printf("overview MIP, time against error, on %s (packet %d: %s); %dx%d, azimuth 30, elevation 20, %d runs (median); "
              "x sampled: against sampled at the same step and packet width, skipping on, run alternately\n",
              cl.info().name.c_str(), cl.packet(), cl.packet_choice().reason.c_str(), opt.size, opt.size, opt.runs);
  const std::vector<Setting> settings = overview_settings(cl, opt.quick);

  struct Case {
    const char* name;
    const Volume* vol;
  };
  for (const Case& cs : {Case{"ct", &ph.ct}, Case{"pet", &ph.pet}, Case{"mr", &mr},
                         Case{"nib_standard", &nib_standard}, Case{"nib_anatomical", &nib_anat}}) {
    if (!opt.volume.empty() && opt.volume != cs.name) continue;
    const Volume& vol = *cs.vol;
    OverviewSettings s;
    s.azimuth_deg = 30;
    s.elevation_deg = 20;
    const OverviewCamera cam = make_overview_camera(s, vol, opt.size, opt.size);
    const auto t_ref = Clock::now();
    const Reference ref = exact_reference(vol, s, opt.size, opt.quick ? 300 : 1500);
    const double ref_s = std::chrono::duration<double>(Clock::now() - t_ref).count();
    const double range = vol.max_value() - vol.min_value();
    std::printf("\n%s %dx%dx%d, range %.1f: exact reference at %zu pixels (dense samples at 1/64 voxel above it by at "
                "most %.3g%% of the range, %.1f s)\n",
                cs.name, vol.dims.x, vol.dims.y, vol.dims.z, range, ref.points.size(), 100.0 * ref.dense_above / range,
                ref_s);
    std::printf("%-8s %6s %6s %5s %10s %9s %12s %10s %10s %10s %10s %12s %7s\n", "mode", "step", "packet", "skip",
                "ms/frame", "x sampled", "rmse", "p99", "max", "p99 %", "max %", "packet diff", "front");
    DeviceVolumes dv(cl, {&vol});
    std::vector<Row> rows;
    std::vector<float> base_value;  // the default setting's values (packet differences)
    // The baseline of "x sampled": sampled at the row's packet width, skipping on.
    std::map<int, std::unique_ptr<OverviewPass>> sampled;
    for (const Setting& st : settings) {
      OverviewPass pass(cl, st.packet, st.skip);
      OverviewRequest req;
      req.step = st.step;
      req.mip = st.mode;
      req.window = data_window(vol);
      Row row;
      row.ms = warm_median_ms(opt.runs, [&] { pass.run(cam, dv, req); });
      if (st.mode != MipMode::Sampled || st.packet != 0 || !st.skip) {
        OverviewRequest base_req = req;
        base_req.mip = MipMode::Sampled;
        std::unique_ptr<OverviewPass>& base = sampled[pass.packet()];
        if (!base) base = std::make_unique<OverviewPass>(cl, pass.packet(), true);
        row.vs_sampled = alternating_ratio(opt.runs, [&] { base->run(cam, dv, base_req); }, [&] { pass.run(cam, dv, req); });
      }
      row.s = st;
      row.packet = pass.packet();
      const OverviewImage img = pass.read();
      row.err = errors(img, ref);
      row.is_default = st.mode == MipMode::Refined && st.step == kDefaultStep && st.packet == 0 && st.skip;
      if (row.is_default) base_value = img.value;
      if (st.packet != 0 && st.mode == MipMode::Refined && !base_value.empty())
        for (size_t i = 0; i < img.value.size(); ++i)
          if (!std::isnan(img.value[i]) || !std::isnan(base_value[i]))
            row.packet_diff = std::max(row.packet_diff, double(std::abs(img.value[i] - base_value[i])));
      rows.push_back(row);
    }
    mark_front(rows);
    CsvWriter csv((fs::path(opt.out) / (std::string("overview_") + cs.name + ".csv")).string(),
                  "pass,volume,mode,step,packet,skip,ms_median,vs_sampled,rmse,p99,max,rmse_pct,p99_pct,max_pct,misses,packet_diff,front,"
                  "default");
    for (const Row& r : rows) {
      std::printf("%-8s %6.3f %6d %5s %10.1f %9.2f %12.4g %10.4g %10.4g %10.4f %10.4f %12.4g %7s%s\n",
                  mip_mode_name(r.s.mode), r.s.step, r.packet, r.s.skip ? "on" : "off", r.ms, r.vs_sampled, r.err.rmse,
                  r.err.p99, r.err.max, 100.0 * r.err.p99 / range, 100.0 * r.err.max / range, r.packet_diff,
                  r.front ? "yes" : "", r.is_default ? "  (default)" : "");
      csv.row({"overview", cs.name, mip_mode_name(r.s.mode), fmt(r.s.step), std::to_string(r.packet),
               r.s.skip ? "1" : "0", fmt(r.ms), fmt(r.vs_sampled), fmt(r.err.rmse), fmt(r.err.p99), fmt(r.err.max),
               fmt(100.0 * r.err.rmse / range), fmt(100.0 * r.err.p99 / range), fmt(100.0 * r.err.max / range),
               std::to_string(r.err.misses), fmt(r.packet_diff), r.front ? "1" : "0", r.is_default ? "1" : "0"});
    }
  }
}

}  // namespace

int bench_accuracy(const Options& opt) {
  if (opt.out.empty()) throw Error("accuracy needs --out DIR");
  fs::create_directories(opt.out);
  const Phantom ph = make_phantom(opt.scale);
  ClContext cl(ClOptions{opt.device, opt.packet});
  if (opt.style.empty() || opt.style == "overview") overview_accuracy(opt, cl, ph);
  if (opt.style != "overview") closeup_accuracy(opt, cl, ph);
  // The plots: matplotlib reads the CSVs just written.
  const std::string script = std::string(CLOSEUP_SOURCE_DIR) + "/bench/plot_accuracy.py";
  const std::string cmd = "/usr/bin/python3 '" + script + "' '" + opt.out + "'";
  if (std::system(cmd.c_str()) != 0) throw Error("plotting failed: " + cmd);
  std::printf("\nwrote %s/{overview,closeup}_*.csv and .png\n", opt.out.c_str());
  return 0;
}

}  // namespace closeup::bench
