// Shared by the benchmarks: options, median, CSV output (written to a
// temporary file and renamed when complete).
#pragma once

#include <chrono>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "host/frame/frame.h"
#include "host/phantom/phantom.h"

namespace closeup::bench {

struct Options {
  int size = 1024;          // image edge (px)
  int runs = 7;             // timed runs after warm-up
  double scale = 1.0;       // phantom scale (1 = the paper's sizes)
  std::string device;       // cpu, gpu, P:D or "" (default)
  int packet = 0;           // rays per work-item (0 = the device's choice)
  std::string csv;          // output CSV path ("" = none)
  bool quick = false;       // fewer variants
  std::string style;        // closeups, accuracy: only this style ("" = all; accuracy: "overview",
                            // "closeups" or one closeup style); table1: the 3D style (fusion)
  std::string out;          // accuracy, table1: output folder for CSVs and plots
  bool ct_only = false;     // overview: only the CT (the VTK comparison's volume)
  std::string volume;       // accuracy: only this overview volume ("" = all: ct, pet, mr, nib_standard, nib_anatomical)
  bool target_only = false; // closeups: only the target rows (not what each skip is worth)
  bool shading_only = false; // closeups: only the shaded-against-unshaded rows
  std::string camera_out;   // overview: write the CT's camera as JSON here (bench/vtk_mip.py)
};

double median(std::vector<double> v);
// Power law y = a x^b by least squares on (log x, log y); a = b = 0 with
// fewer than two distinct x.
struct Fit {
  double a = 0, b = 0;
};
Fit power_fit(const std::vector<double>& x, const std::vector<double>& y);
// Milliseconds since `t` on the steady clock.
double ms_since(std::chrono::steady_clock::time_point t);
// `run` once untimed (the warm-up: PoCL compiles a kernel per local size at
// its first enqueue, and buffers are made), then `runs` times: the median ms.
template <class Run>
double warm_median_ms(int runs, Run&& run) {
  run();
  std::vector<double> ms;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    run();
    ms.push_back(ms_since(t0));
  }
  return median(ms);
}
std::string fmt(double v);
// Median wall and process CPU time (ms, every thread of the process: PoCL's
// workers run in it) of `runs` warm runs. On a shared machine the CPU time
// is the steadier of the two: another process's load stretches the wall
// time, not the work done.
struct WallCpu {
  double wall, cpu;
};
template <class Run>
WallCpu warm_median_wall_cpu(int runs, Run&& run) {
  run();
  std::vector<double> wall, cpu;
  for (int r = 0; r < runs; ++r) {
    const std::clock_t c0 = std::clock();
    const auto t0 = std::chrono::steady_clock::now();
    run();
    wall.push_back(ms_since(t0));
    cpu.push_back(1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC);
  }
  return {median(wall), median(cpu)};
}

class CsvWriter {
 public:
  CsvWriter(const std::string& path, const std::string& header);
  ~CsvWriter();
  void row(const std::vector<std::string>& cells);

 private:
  std::string path_, tmp_, text_;
};

// Marks the Pareto front of time against error: a row is on it when no
// other row is both at least as fast and at least as accurate (p99), and
// better in one. Row: any sweep row with ms, err.p99 and front.
template <class Row>
void mark_front(std::vector<Row>& rows) {
  for (Row& r : rows) {
    r.front = true;
    for (const Row& o : rows)
      if (&o != &r && o.ms <= r.ms && o.err.p99 <= r.err.p99 && (o.ms < r.ms || o.err.p99 < r.err.p99)) {
        r.front = false;
        break;
      }
  }
}

int bench_overview(const Options& opt);
int bench_closeups(const Options& opt);
int bench_layout(const Options& opt);
int bench_insert(const Options& opt);  // a closeup added to a laid-out set: its start and end
int bench_accuracy(const Options& opt);
// accuracy's closeup passes (bench_accuracy_closeups.cpp): DIR/closeup_<style>.csv.
void closeup_accuracy(const Options& opt, ClContext& cl, const Phantom& ph);
int bench_interaction(const Options& opt);
int bench_table1(const Options& opt);
int bench_follow_up(const Options& opt);  // registration and response on the phantom pair

// Whole frames of the phantom (overview + closeups + composite), every
// pass re-run each time.
struct PhantomFrame {
  explicit PhantomFrame(const Phantom& ph);
  double frame_ms(ClContext& cl, const std::vector<Closeup>& closeups, const std::vector<std::string>& volumes,
                  int size, int runs);
  Scene scene;
  SceneVolumes vols;
  std::unique_ptr<FrameRenderer> renderer;
};

}  // namespace closeup::bench
