// closeup-bench table1: the paper's Table 1 reproduced,
// and how the cost grows.
//
// Table 1: a 1024x1024 frame of the phantom's PET/CT (CT 512x512x162, PET
// 128x128x162 at scale 1; the overview is the PET MIP, as in figure1_scene)
// with 1, 2, 4, 8, 16, 32 and 64 3D closeups (CT + PET fusion by default,
// --style picks another 3D style) of the largest size that fits. Two
// columns: the full re-cast (overview + layout + closeups + composite, every
// pass re-run) and the closeup pass alone; fps beside the paper's (GeForce
// 8800GTX; it has 1..16 only).
//
// "The largest size that fits" is measured with the frame's own layout pass
// (lay_out, the Box2D force layout around the overview's silhouette, the
// hull of the foreground mask the frame computes): N closeups of one
// importance whose size is set to a radius r; r fits when the layout keeps
// every closeup at r (no crowding factor, no jam squeeze), inside the image,
// with at most kForegroundTolerance of their pixels over the overview's
// foreground. The largest such r is found by bisection to 1 px. The layout
// is not monotone in r, so this is the largest r the bisection found, not a
// proof that no larger one fits.
//
// Growth, each fitted as a power law t = a x^b by least squares on log-log:
// closeup count at a fixed radius (the one at which 64 fit) and at the
// largest fitting radius (the table), image size (a 16-closeup scene scaled
// with the image) and volume size (the phantom at 1/4, 1/2, 1x voxels per
// axis, the 16-closeup scene at 1024).
//
// --out DIR writes table1.csv (every measured row), table1_fits.csv (the
// exponents) and, through bench/plot_table1.py, table1.png (log-log, fits).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/bench_common.h"
#include "host/core/error.h"
#include "host/frame/frame.h"
#include "host/frame/layout_pass.h"
#include "host/phantom/phantom.h"
#include "host/scene/scene.h"

namespace closeup::bench {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The paper's Table 1 (frames per second, GeForce 8800GTX, 1024x1024).
struct PaperRow {
  int closeups;
  double fps;
};
constexpr PaperRow kPaper[] = {{1, 33}, {2, 29}, {4, 27}, {8, 18}, {16, 11}};
double paper_fps(int n) {
  for (const PaperRow& p : kPaper)
    if (p.closeups == n) return p.fps;
  return 0;
}

// A closeup "fits" when at most this fraction of its pixels cover the
// overview's foreground (the layout keeps closeups off the silhouette, but
// its final separation may push them onto it where space runs out).
constexpr double kForegroundTolerance = 0.02;
constexpr double kDomainMm = 100.0;  // each closeup's volume domain, as the old table1 rows

// Where the N closeups look: the phantom's lesions and organs in turn (so
// the anchors spread over the body as a reader's would), shifted a little
// on each further round.
std::vector<glm::dvec3> anchor_points(const Phantom& ph, int n) {
  std::vector<glm::dvec3> base;
  for (const Lesion& l : ph.lesions) base.push_back(l.center_mm);
  for (const char* o : {"heart", "lung_right", "lung_left", "liver", "stomach", "spleen", "kidney_right",
                        "kidney_left", "bladder", "aorta", "vertebra", "brain"})
    base.push_back(phantom_organ_center_mm(o));
  std::vector<glm::dvec3> out;
  for (int i = 0; i < n; ++i) {
    const int round = i / int(base.size());
    out.push_back(base[size_t(i) % base.size()] + glm::dvec3(9.0 * round, -6.0 * round, 11.0 * round));
  }
  return out;
}

struct Sample {
  double frame_ms = 0, closeups_ms = 0;
  double overview_ms = 0, composite_ms = 0;  // of the same frames: where the rest of the frame goes
  size_t tiles = 0;
};

class Bench {
 public:
  Bench(ClContext& cl, const Phantom& ph, Style3D style) : ph_(ph), pf_(ph), style_(style) {
    pf_.renderer = std::make_unique<FrameRenderer>(cl);
  }

  // The scene at `size` px with n closeups sized by the layout to radius r
  // (no screen domain yet).
  Scene scene(int size, int n, double r) const {
    Scene s = pf_.scene;
    s.image = {size, size};
    s.closeups.clear();
    s.layout.min_size_frac = s.layout.max_size_frac = 2.0 * r / size;  // diameter at any importance
    const auto pts = anchor_points(ph_, n);
    for (int i = 0; i < n; ++i) {
      Closeup c;
      c.kind = CloseupKind::Volume3D;
      c.style3d = style_;
      c.volumes = {"CT", "PET"};
      c.center_mm = pts[size_t(i)];
      c.size_mm = kDomainMm;
      c.rotation = overview_rotation(s.overview);
      c.importance = 1.0;
      c.iso_value = 300.0;
      s.closeups.push_back(c);
    }
    return s;
  }

  // The overview's camera and foreground mask at this size (one frame
  // without closeups), for the layout.
  void overview_at(int size) {
    if (size == fg_size_) return;
    Scene s = scene(size, 0, 10);
    FrameOptions fo;
    const Frame f = pf_.renderer->render(s, pf_.vols, fo);
    camera_ = f.camera;
    foreground_ = pf_.renderer->foreground();
    fg_size_ = size;
  }

  // The frame's layout pass on n closeups of radius r: the closeups with
  // their screen domains, and whether all kept r and stayed off the body.
  bool lay_out_at(int size, int n, double r, std::vector<Closeup>* out) {
    overview_at(size);
    const Scene s = scene(size, n, r);
    LayoutPassInput in;
    in.scene = &s;
    in.camera = &camera_;
    in.foreground = &foreground_;
    const LaidOut lo = lay_out(in);
    bool fits = lo.quality.outside_image == 0 && lo.quality.overlap_area_px2 <= 1e-6 &&
                !(lo.quality.foreground_fraction > kForegroundTolerance);
    for (const ScreenDomain& d : lo.screen_domains) fits = fits && *d.radius_px >= r * (1.0 - 1e-6);
    if (out) *out = with_screen_domains(s.closeups, lo);
    return fits;
  }

  // The largest radius (1 px) at which n closeups fit, by bisection.
  double largest_radius(int size, int n) {
    double lo = 2.0, hi = 0.5 * size;
    if (!lay_out_at(size, n, lo, nullptr)) return lo;
    while (hi - lo > 1.0) {
      const double mid = 0.5 * (lo + hi);
      (lay_out_at(size, n, mid, nullptr) ? lo : hi) = mid;
    }
    return std::floor(lo);
  }

  // Medians over `runs` full re-casts (every pass re-run) of the scene with
  // these laid-out closeups; the closeup pass's own time from the same frames.
  Sample measure(int size, const std::vector<Closeup>& cs, int runs) {
    Scene s = pf_.scene;
    s.image = {size, size};
    s.closeups = cs;
    FrameOptions fo;
    fo.run_layout = false;  // the screen domains are given: time the casts
    pf_.renderer->invalidate();
    pf_.renderer->render(s, pf_.vols, fo);  // warm-up (local sizes, uploads)
    std::vector<double> frame, cu, ov, comp;
    Sample out;
    for (int r = 0; r < runs; ++r) {
      pf_.renderer->invalidate();
      const auto t0 = Clock::now();
      const Frame f = pf_.renderer->render(s, pf_.vols, fo);
      frame.push_back(ms_since(t0));
      cu.push_back(f.stats.closeups_ms);
      ov.push_back(f.stats.overview_ms);
      comp.push_back(f.stats.composite_ms);  // decorations, text and composite
      out.tiles = f.stats.closeup_tiles;
    }
    out.frame_ms = median(frame);
    out.closeups_ms = median(cu);
    out.overview_ms = median(ov);
    out.composite_ms = median(comp);
    return out;
  }

 private:
  const Phantom& ph_;
  PhantomFrame pf_;
  Style3D style_;
  OverviewCamera camera_;
  std::vector<uint8_t> foreground_;
  int fg_size_ = -1;
};

struct Row {
  std::string sweep;
  int closeups = 0;
  double radius = 0;
  int image = 0;
  double scale = 0;
  long long ct_voxels = 0, pet_voxels = 0;
  Sample t;
};

const char* kHeader =
    "sweep,closeups,radius_px,image_px,scale,ct_voxels,pet_voxels,frame_ms,closeups_ms,overview_ms,composite_ms,"
    "frame_fps,closeups_fps,tiles,paper_fps";

std::vector<std::string> cells(const Row& r) {
  const double pf = r.sweep == "table1" ? paper_fps(r.closeups) : 0;
  return {r.sweep, std::to_string(r.closeups), fmt(r.radius), std::to_string(r.image), fmt(r.scale),
          std::to_string(r.ct_voxels), std::to_string(r.pet_voxels), fmt(r.t.frame_ms), fmt(r.t.closeups_ms),
          fmt(r.t.overview_ms), fmt(r.t.composite_ms),
          fmt(1000.0 / r.t.frame_ms), fmt(1000.0 / r.t.closeups_ms), std::to_string(r.t.tiles),
          pf > 0 ? fmt(pf) : ""};
}

long long voxels(const Volume& v) { return (long long)v.dims.x * v.dims.y * v.dims.z; }

Style3D parse_style(const std::string& s) {
  if (s.empty()) return Style3D::Fusion;
  for (Style3D st : {Style3D::Mip, Style3D::Dvr, Style3D::Iso, Style3D::Fusion, Style3D::PetModulatedCt,
                     Style3D::Ghosting})
    if (s == style3d_name(st)) return st;
  throw Error("table1: --style must be a 3D style (mip, dvr, iso, fusion, pet-modulated-ct, ghosting), got '" + s +
              "'");
}

// One power law t = a x^b fitted to one sweep's times.
struct FitRow {
  std::string sweep, x, y;
  Fit f;
};

// Fits each sweep's full-frame and closeup times against its variable, and
// prints the exponents.
std::vector<FitRow> fit_power_laws(const std::vector<Row>& rows) {
  std::vector<FitRow> fits;
  auto fit = [&](const std::string& sweep, const std::string& xname, auto xof) {
    for (const char* yname : {"frame_ms", "closeups_ms"}) {
      std::vector<double> x, y;
      for (const Row& r : rows)
        if (r.sweep == sweep) {
          x.push_back(xof(r));
          y.push_back(std::string(yname) == "frame_ms" ? r.t.frame_ms : r.t.closeups_ms);
        }
      fits.push_back({sweep, xname, yname, power_fit(x, y)});
    }
  };
  fit("table1", "closeups", [](const Row& r) { return double(r.closeups); });
  fit("count_fixed_r", "closeups", [](const Row& r) { return double(r.closeups); });
  fit("image_size", "image_px", [](const Row& r) { return double(r.image); });
  fit("volume_size", "ct_voxels", [](const Row& r) { return double(r.ct_voxels); });
  std::printf("\npower-law fits t = a x^b (least squares on log-log)\n");
  for (const FitRow& f : fits)
    std::printf("  %-14s %-12s against %-10s exponent b = %6.3f (a = %.4g)\n", f.sweep.c_str(), f.y.c_str(),
                f.x.c_str(), f.f.b, f.f.a);
  return fits;
}

// The rows and fits as CSV in `out`, then their plot (bench/plot_table1.py).
void write_table1(const std::string& out, const std::vector<Row>& rows, const std::vector<FitRow>& fits) {
  fs::create_directories(out);
  const std::string csv = (fs::path(out) / "table1.csv").string();
  const std::string fcsv = (fs::path(out) / "table1_fits.csv").string();
  {
    CsvWriter w(csv, kHeader);
    for (const Row& r : rows) w.row(cells(r));
    CsvWriter wf(fcsv, "sweep,x,y,exponent,prefactor");
    for (const FitRow& f : fits) wf.row({f.sweep, f.x, f.y, fmt(f.f.b), fmt(f.f.a)});
  }  // written (renamed into place) here, before the plot reads them
  const std::string script = std::string(CLOSEUP_SOURCE_DIR) + "/bench/plot_table1.py";
  const std::string cmd = "/usr/bin/python3 '" + script + "' '" + out + "'";
  if (std::system(cmd.c_str()) != 0) throw Error("plotting failed: " + cmd);
  std::printf("\nwrote %s, %s and table1.png\n", csv.c_str(), fcsv.c_str());
}

}  // namespace

int bench_table1(const Options& opt) {
  const Style3D style = parse_style(opt.style);
  const int size = opt.size;
  const std::vector<int> counts = opt.quick ? std::vector<int>{1, 4, 16} : std::vector<int>{1, 2, 4, 8, 16, 32, 64};
  const int n_fixed = counts.back();  // the fixed-radius sweep uses the radius at which the most fit
  const int n_scene = 16;             // image- and volume-size sweeps
  std::vector<int> images;
  for (double f : opt.quick ? std::vector<double>{0.5, 1.0} : std::vector<double>{0.25, 0.375, 0.5, 0.75, 1.0})
    images.push_back(std::max(16, int(std::lround(f * size))));
  const std::vector<double> scales =
      opt.quick ? std::vector<double>{0.5 * opt.scale, opt.scale}
                : std::vector<double>{0.25 * opt.scale, 0.5 * opt.scale, opt.scale};

  ClContext cl(ClOptions{opt.device, opt.packet});
  const Phantom ph = make_phantom(opt.scale);
  std::printf("table1 on %s (packet %d); %dx%d, CT %dx%dx%d + PET %dx%dx%d, PET MIP overview, %s closeups over "
              "%.0f mm, %d runs (median)\n",
              cl.info().name.c_str(), cl.packet(), size, size, ph.ct.dims.x, ph.ct.dims.y, ph.ct.dims.z,
              ph.pet.dims.x, ph.pet.dims.y, ph.pet.dims.z, style3d_name(style), kDomainMm, opt.runs);
  std::printf("largest fitting radius: the frame's layout pass keeps all N at r, inside the image, <= %.0f%% of "
              "their pixels on the overview (bisection, 1 px)\n",
              100 * kForegroundTolerance);
  std::vector<Row> rows;
  Bench b(cl, ph, style);
  auto row = [&](const std::string& sweep, int n, double r, int image, double scale, const Phantom& p,
                 const std::vector<Closeup>& cs, Bench& bench) {
    Row w;
    w.sweep = sweep;
    w.closeups = n;
    w.radius = r;
    w.image = image;
    w.scale = scale;
    w.ct_voxels = voxels(p.ct);
    w.pet_voxels = voxels(p.pet);
    w.t = bench.measure(image, cs, opt.runs);
    rows.push_back(w);
    return w;
  };

  // Table 1: largest fitting radius per count.
  std::printf("\n%-9s %7s %16s %16s %10s %10s %10s   %s\n", "closeups", "r (px)", "full frame ms", "closeups ms",
              "frame fps", "cu fps", "paper fps", "(of the frame: overview, decorations+text+composite ms)");
  std::vector<double> largest;
  for (int n : counts) {
    const double r = b.largest_radius(size, n);
    largest.push_back(r);
    std::vector<Closeup> cs;
    b.lay_out_at(size, n, r, &cs);
    const Row w = row("table1", n, r, size, opt.scale, ph, cs, b);
    const double pf = paper_fps(n);
    std::printf("%-9d %7.0f %16.1f %16.1f %10.2f %10.2f %10s   (%.0f, %.0f)\n", n, r, w.t.frame_ms, w.t.closeups_ms,
                1000.0 / w.t.frame_ms, 1000.0 / w.t.closeups_ms, pf > 0 ? fmt(pf).c_str() : "-", w.t.overview_ms,
                w.t.composite_ms);
  }

  // Closeup count at a fixed radius: the one at which the most fit.
  const double r_fixed = largest.back();
  std::printf("\ncloseup count at a fixed radius r = %.0f px (the largest at which %d fit)\n", r_fixed, n_fixed);
  for (int n : counts) {
    std::vector<Closeup> cs;
    b.lay_out_at(size, n, r_fixed, &cs);
    const Row w = row("count_fixed_r", n, r_fixed, size, opt.scale, ph, cs, b);
    std::printf("  %3d closeups: full frame %8.1f ms, closeups %8.1f ms\n", n, w.t.frame_ms, w.t.closeups_ms);
  }

  // Image size: the 16-closeup scene laid out at the full size, scaled.
  std::vector<Closeup> scene16;
  const double r16 = b.largest_radius(size, n_scene);
  b.lay_out_at(size, n_scene, r16, &scene16);
  std::printf("\nimage size, %d closeups of r = %.0f px at %d px, scaled with the image\n", n_scene, r16, size);
  for (int im : images) {
    const double k = double(im) / size;
    std::vector<Closeup> cs = scene16;
    for (Closeup& c : cs) {
      c.center_px = *c.center_px * k;
      c.radius_px = *c.radius_px * k;
    }
    const Row w = row("image_size", n_scene, r16 * k, im, opt.scale, ph, cs, b);
    std::printf("  %5d px: full frame %8.1f ms, closeups %8.1f ms\n", im, w.t.frame_ms, w.t.closeups_ms);
  }

  // Volume size: the phantom resampled (same mm, fewer voxels per axis).
  std::printf("\nvolume size, the %d-closeup scene at %d px\n", n_scene, size);
  for (double sc : scales) {
    const Phantom p = make_phantom(sc);
    Bench bv(cl, p, style);
    const Row w = row("volume_size", n_scene, r16, size, sc, p, scene16, bv);
    std::printf("  scale %5.3f (CT %dx%dx%d, PET %dx%dx%d): full frame %8.1f ms, closeups %8.1f ms\n", sc,
                p.ct.dims.x, p.ct.dims.y, p.ct.dims.z, p.pet.dims.x, p.pet.dims.y, p.pet.dims.z, w.t.frame_ms,
                w.t.closeups_ms);
  }

  const std::vector<FitRow> fits = fit_power_laws(rows);
  if (!opt.out.empty()) write_table1(opt.out, rows, fits);
  return 0;
}

}  // namespace closeup::bench
