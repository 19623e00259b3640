#include "host/frame/frame_stats.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <unistd.h>

namespace closeup {

PassCost& PassCost::operator+=(const PassCost& o) {
  dispatches += o.dispatches;
  uploaded_bytes += o.uploaded_bytes;
  read_back_bytes += o.read_back_bytes;
  return *this;
}

PassCost FrameStats::total() const {
  PassCost t = volumes;
  t += overview;
  t += closeups;
  t += composite;
  return t;
}

namespace {

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

std::string bytes(size_t n) {
  if (n < 1024) return format("%zu B", n);
  if (n < 1024 * 1024) return format("%.1f KiB", double(n) / 1024.0);
  return format("%.1f MiB", double(n) / (1024.0 * 1024.0));
}

std::string cost(const char* name, const PassCost& c) {
  return format("%-10s %zu dispatch%s, %s up, %s back", name, c.dispatches, c.dispatches == 1 ? "" : "es", bytes(c.uploaded_bytes).c_str(),
                bytes(c.read_back_bytes).c_str());
}

double pct(uint64_t part, uint64_t whole) { return whole > 0 ? 100.0 * double(part) / double(whole) : 0.0; }

// "N rays, T samples: t taken, b skipped in bricks, s stopped early (x% skipped)".
std::string samples(const char* unit, const SampleCounts& c) {
  return format("  %" PRIu64 " rays, %" PRIu64 " %s: %" PRIu64 " taken, %" PRIu64 " skipped in bricks (%.1f%%), %" PRIu64
                " stopped early (%.1f%%); %.1f%% skipped",
                c.rays, c.total, unit, c.taken, c.brick, pct(c.brick, c.total), c.stopped(), pct(c.stopped(), c.total),
                100.0 * c.skipped_fraction());
}

}  // namespace

std::vector<std::string> format_frame_stats(const FrameStats& s) {
  std::vector<std::string> out;
  const PassCost t = s.total();
  out.push_back(format("frame: %zu dispatches, %s uploaded, %s read back", t.dispatches,
                       bytes(t.uploaded_bytes).c_str(), bytes(t.read_back_bytes).c_str()));
  out.push_back(cost("volumes", s.volumes));
  out.push_back(cost("overview", s.overview) + (s.overview_cast ? "" : " (not re-cast)"));
  if (s.samples_counted && s.overview_cast)
    out.push_back(samples("samples", s.overview_samples));
  out.push_back(cost("closeups", s.closeups) +
                (s.closeups_cast ? format(", %zu tiles", s.closeup_tiles) : std::string(" (not re-cast)")));
  if (s.samples_counted && s.closeups_cast) {
    const SampleCounts& c = s.closeup_samples;
    out.push_back(samples("samples (3D)", c));
    out.push_back(format("  2D: %" PRIu64 " pixels, %" PRIu64 " slab samples, %" PRIu64 " inside their volume",
                         c.pixels_2d, c.total_2d, c.taken_2d));
  }
  out.push_back(cost("composite", s.composite));
  return out;
}

std::string format_startup(const StartupCost& s) {
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "startup: kernels %.0f ms, volumes loaded %.0f ms, bricked and uploaded %.0f ms, first frame %.0f ms",
                s.kernels_ms, s.volumes_load_ms, s.volumes_upload_ms, s.first_frame_ms);
  std::string line = buf;
  if (s.refine_ms > 0) {
    std::snprintf(buf, sizeof buf, ", full quality %.0f ms after it", s.refine_ms);
    line += buf;
  }
  if (s.shown_ms > 0) {
    std::snprintf(buf, sizeof buf, ", shown %.0f ms after the process started", s.shown_ms);
    line += buf;
  }
  return line;
}

double ms_since_process_start() {
  // Field 22 of /proc/self/stat: the start in clock ticks after boot; the
  // command name (field 2) may hold spaces, so fields count from its ')'.
  std::ifstream in("/proc/self/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t close = stat.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream fields(stat.substr(close + 2));
  std::string field;
  for (int i = 3; i <= 22 && fields >> field; ++i) {
    if (i < 22) continue;
    timespec now{};
    const long ticks = sysconf(_SC_CLK_TCK);
    if (ticks <= 0 || clock_gettime(CLOCK_BOOTTIME, &now) != 0) return 0;
    const double start_s = std::strtod(field.c_str(), nullptr) / double(ticks);
    return std::max(0.0, 1000.0 * (double(now.tv_sec) + 1e-9 * double(now.tv_nsec) - start_s));
  }
  return 0;
}

std::string format_frame_percentiles(const std::vector<double>& ms) {
  if (ms.empty()) return "";
  std::vector<double> v = ms;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[std::min(v.size() - 1, size_t(std::ceil(q * double(v.size()))) - 1)]; };
  char buf[160];
  std::snprintf(buf, sizeof buf, "frames: p50 %.1f ms, p95 %.1f ms, max %.1f ms (of the last %zu)", at(0.5), at(0.95),
                v.back(), v.size());
  return buf;
}

}  // namespace closeup
