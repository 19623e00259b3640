#include "bench/bench_common.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "host/core/error.h"
#include "host/io/file_io.h"

namespace closeup::bench {

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

Fit power_fit(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = x.size();
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < n; ++i) {
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  Fit f;
  const double den = n * sxx - sx * sx;
  if (n < 2 || den <= 0) return f;
  f.b = (n * sxy - sx * sy) / den;
  f.a = std::exp((sy - f.b * sx) / n);
  return f;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

CsvWriter::CsvWriter(const std::string& path, const std::string& header) : path_(path) {
  text_ = header + "\n";
}

void CsvWriter::row(const std::vector<std::string>& cells) {
  for (size_t i = 0; i < cells.size(); ++i) text_ += (i ? "," : "") + cells[i];
  text_ += "\n";
}

CsvWriter::~CsvWriter() {
  if (path_.empty()) return;
  // A destructor must not throw: a failed write is a warning.
  try {
    write_file_atomic(path_, text_);
  } catch (const Error& e) {
    std::fprintf(stderr, "closeup-bench: warning: cannot write %s\n", e.what());
  }
}

}  // namespace closeup::bench
