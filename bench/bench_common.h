// Shared by the benchmarks: options, median, CSV output (written to a
// temporary file and renamed when complete).
#pragma once

#include <string>
#include <vector>

namespace closeup::bench {

struct Options {
  int size = 1024;          // image edge (px)
  int runs = 7;             // timed runs after warm-up
  double scale = 1.0;       // phantom scale (1 = the paper's sizes)
  std::string device;       // cpu, gpu, P:D or "" (default)
  std::string csv;          // output CSV path ("" = none)
  bool quick = false;       // fewer variants
};

double median(std::vector<double> v);
std::string fmt(double v);

class CsvWriter {
 public:
  CsvWriter(const std::string& path, const std::string& header);
  ~CsvWriter();
  void row(const std::vector<std::string>& cells);

 private:
  std::string path_, tmp_, text_;
};

int bench_overview(const Options& opt);

}  // namespace closeup::bench
