// closeup-bench overview: the overview MIP on the phantom's CT and PET at
// full size, after warm-up, median of several runs; prints ms per frame,
// samples per second and the error against the double-precision reference
// for each variant (packet width, brick skipping, the stop at the volume's
// max, colour-only floor), with the samples taken and skipped (counted).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "bench/bench_common.h"
#include "host/scene/camera.h"
#include "host/gpu/device_volumes.h"
#include "host/scene/display.h"
#include "host/gpu/overview_pass.h"
#include "host/io/file_io.h"
#include "host/phantom/phantom.h"
#include "host/phantom/random.h"
#include "tests/reference/overview_reference.h"

namespace closeup::bench {

namespace {

struct Variant {
  const char* name;
  int packet;  // 0: the context's choice
  bool skip, raw;
  bool stop_at_max = true;  // OverviewRequest::stop_at_max
  bool coarse = true;       // DeviceVolumes with the brick grid's coarse level
};

// 99th-percentile and max error (percent of the data range) of the kernel's
// values against the reference over a fixed random subset of pixels.
void error_vs_reference(const Volume& vol, const OverviewSettings& s, const OverviewImage& img, double& p99,
                        double& max_err) {
  const auto rc = reference::reference_camera(s, vol, img.width, img.height);
  SplitMix64 rng(42);
  const double range = vol.max_value() - vol.min_value();
  std::vector<double> errs;
  for (int i = 0; i < 3000; ++i) {
    const int x = rng.uniform_int(0, img.width - 1);
    const int y = rng.uniform_int(0, img.height - 1);
    const auto r = reference::reference_pixel(vol, rc, s.step, x, y);
    const float v = img.value[size_t(y) * img.width + x];
    if (std::isnan(r.value) && std::isnan(v)) continue;
    if (std::isnan(r.value) != std::isnan(v)) {
      errs.push_back(100.0);
      continue;
    }
    errs.push_back(100.0 * std::fabs(v - r.value) / range);
  }
  std::sort(errs.begin(), errs.end());
  p99 = errs.empty() ? 0 : errs[size_t(0.99 * double(errs.size() - 1))];
  max_err = errs.empty() ? 0 : errs.back();
}

// Exact count of lattice samples the rays take (without skipping).
double lattice_samples(const Volume& vol, const OverviewCamera& cam, double step) {
  const glm::dmat4 w2i = vol.world_to_voxel();
  const double dt = step * vol.min_spacing();
  double total = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      glm::dvec3 o, d;
      cam.pixel_ray(x, y, o, d);
      const glm::dvec3 oi(w2i * glm::dvec4(o, 1)), di(w2i * glm::dvec4(d, 0));
      double t0 = cam.perspective ? 0 : -1e300, t1 = 1e300;
      bool hit = true;
      for (int a = 0; a < 3 && hit; ++a) {
        const double lo = -0.5, hi = vol.dims[a] - 0.5;
        if (di[a] == 0) {
          hit = oi[a] >= lo && oi[a] <= hi;
          continue;
        }
        double ta = (lo - oi[a]) / di[a], tb = (hi - oi[a]) / di[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      if (hit && t0 <= t1) total += std::max(0.0, std::floor(t1 / dt) - std::ceil(t0 / dt) + 1);
    }
  return total;
}

// The camera, the sample distance and the volume's grid as JSON, for a
// second renderer to cast the same rays (bench/vtk_mip.py): world axes and
// centre (mm), pixel size, and the volume's world-to-index affine (rows).
void write_camera_json(const std::string& path, const OverviewCamera& cam, const Volume& vol, double dt_mm) {
  std::string j = "{\n";
  char buf[512];
  auto vec = [&](const char* name, glm::dvec3 v) {
    std::snprintf(buf, sizeof buf, "  \"%s\": [%.17g, %.17g, %.17g],\n", name, v.x, v.y, v.z);
    j += buf;
  };
  vec("center", cam.center);
  vec("right", cam.right);
  vec("up", cam.up);
  vec("forward", cam.forward);
  std::snprintf(buf, sizeof buf, "  \"width\": %d,\n  \"height\": %d,\n  \"pixel_mm\": %.17g,\n  \"sample_mm\": %.17g,\n",
                cam.width, cam.height, cam.pixel_mm, dt_mm);
  j += buf;
  std::snprintf(buf, sizeof buf, "  \"dims\": [%d, %d, %d],\n", vol.dims.x, vol.dims.y, vol.dims.z);
  j += buf;
  const glm::dmat4 w2i = vol.world_to_voxel();
  j += "  \"world_to_index\": [";
  for (int r = 0; r < 3; ++r) {
    std::snprintf(buf, sizeof buf, "%s[%.17g, %.17g, %.17g, %.17g]", r ? ", " : "", w2i[0][r], w2i[1][r], w2i[2][r],
                  w2i[3][r]);
    j += buf;
  }
  j += "]\n}\n";
  write_file_atomic(path, j);
}

}  // namespace

int bench_overview(const Options& opt) {
  const Phantom ph = make_phantom(opt.scale);
  ClContext cl(ClOptions{opt.device, opt.packet});
  std::printf("overview MIP on %s (packet %d: %s); %dx%d, oblique view (azimuth 30, elevation 20), step 0.5, %d runs (median)\n",
              cl.info().name.c_str(), cl.packet(), cl.packet_choice().reason.c_str(), opt.size, opt.size, opt.runs);
  std::printf("%-4s %-12s %-30s %10s %12s %10s %10s %10s %9s %9s\n", "vol", "dims", "variant", "ms/frame", "Msamples/s",
              "p99 err %", "max err %", "M taken", "skipped", "M lookups");
  CsvWriter csv(opt.csv, "volume,variant,packet,skip,raw,size,ms_median,ms_min,msamples_per_s,p99_err_pct,max_err_pct");
  // The device's own packet width first; the other widths show what the
  // choice is worth on this CPU.
  const Variant variants[] = {{"skip window-floor", 0, true, false}, {"skip raw", 0, true, true},
                              {"skip raw no-max-stop", 0, true, true, false},
                              {"skip raw no-coarse", 0, true, true, true, false},
                              {"no-skip raw", 0, false, true},      {"skip raw", 16, true, true},
                              {"skip raw", 8, true, true},          {"skip raw", 4, true, true},
                              {"skip raw", 1, true, true}};
  std::vector<const Volume*> volumes = {&ph.ct, &ph.pet};
  if (opt.ct_only) volumes.pop_back();
  for (const Volume* vol : volumes) {
    OverviewSettings s;
    s.azimuth_deg = 30;
    s.elevation_deg = 20;
    s.step = 0.5;
    const OverviewCamera cam = make_overview_camera(s, *vol, opt.size, opt.size);
    DeviceVolumes dv(cl, {vol}), dv_bricks_only(cl, {vol}, false);
    const double samples = lattice_samples(*vol, cam, s.step);
    if (vol == &ph.ct && !opt.camera_out.empty()) write_camera_json(opt.camera_out, cam, *vol, s.step * vol->min_spacing());
    const glm::dvec2 window = vol->modality == Modality::CT ? glm::dvec2(100.0, 1500.0) : data_window(*vol);
    for (const Variant& v : variants) {
      // Other widths only where they differ from the choice (and only on CPUs).
      if (v.packet != 0 && (v.packet == cl.packet() || cl.info().is_gpu || (opt.quick && v.packet == 1))) continue;
      OverviewPass pass(cl, v.packet, v.skip);
      const std::string label = "packet" + std::to_string(pass.packet()) + " " + v.name;
      OverviewRequest req;
      req.step = s.step;
      req.window = window;
      req.raw = v.raw;
      req.stop_at_max = v.stop_at_max;
      const DeviceVolumes& vols = v.coarse ? dv : dv_bricks_only;
      pass.run(cam, vols, req);  // warm-up: PoCL compiles per local size on first enqueue
      std::vector<double> ms;
      for (int r = 0; r < opt.runs; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        pass.run(cam, vols, req);
        ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      }
      // The samples taken and skipped, from one run of the counting build.
      OverviewPass counted(cl, v.packet, v.skip, true);
      counted.run(cam, vols, req);
      const SampleCounts& n = counted.counts();
      char taken[48];
      std::snprintf(taken, sizeof taken, " %10.1f %8.1f%% %9.2f", double(n.taken) * 1e-6, 100.0 * n.skipped_fraction(),
                    double(n.lookups) * 1e-6);
      const OverviewImage img = pass.read();
      double p99 = 0, max_err = 0;
      if (v.raw) error_vs_reference(*vol, s, img, p99, max_err);
      const double med = median(ms);
      char dims[32];
      std::snprintf(dims, sizeof dims, "%dx%dx%d", vol->dims.x, vol->dims.y, vol->dims.z);
      const char* name = modality_name(vol->modality);
      if (v.raw)
        std::printf("%-4s %-12s %-30s %10.1f %12.1f %10.3f %10.3f%s\n", name, dims, label.c_str(), med,
                    samples / (med * 1e3), p99, max_err, taken);
      else
        std::printf("%-4s %-12s %-30s %10.1f %12.1f %10s %10s%s\n", name, dims, label.c_str(), med, samples / (med * 1e3),
                    "(colour)", "(colour)", taken);
      csv.row({name, label, std::to_string(pass.packet()), v.skip ? "1" : "0", v.raw ? "1" : "0",
               std::to_string(opt.size), fmt(med), fmt(*std::min_element(ms.begin(), ms.end())),
               fmt(samples / (med * 1e3)), fmt(p99), fmt(max_err)});
    }
  }
  std::printf("Msamples/s counts every lattice sample of every ray (skipped ones included); M taken: the samples\n"
              "evaluated (the counting build, kernels/shared/stats.h), skipped: the rest, by bricks and by the stop at\n"
              "the volume's max; M lookups: the packets' look-ups in the brick grid and its coarse level.\n");
  if (!opt.csv.empty()) std::printf("wrote %s\n", opt.csv.c_str());
  return 0;
}

}  // namespace closeup::bench
