// closeup-bench: compute benchmarks that print figures and save CSV.
//   closeup-bench overview [--size N] [--runs N] [--scale S] [--device D] [--packet N] [--csv FILE] [--quick]
#include <cstdio>
#include <string>

#include "bench/bench_common.h"
#include "host/gpu/cl_runtime.h"
#include "host/app/cli_args.h"
#include "host/core/error.h"

int main(int argc, char** argv) {
  using namespace closeup;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // rows appear as they are measured
  try {
    if (argc < 2) {
      std::fprintf(stderr, "usage: closeup-bench overview|closeups|layout|insert|interaction|accuracy|table1|follow-up [--size N] [--runs N] [--scale S] [--device D] [--packet N] [--csv FILE] [--quick] [--style S] [--volume V] [--target] [--shading] [--ct-only] [--camera-out FILE] [--out DIR]\n");
      return 2;
    }
    const std::string what = argv[1];
    CliArgs a(argc, argv, 2, {"size", "runs", "scale", "device", "packet", "csv", "style", "volume", "camera-out", "out"},
              {"quick", "ct-only", "target", "shading"});
    bench::Options opt;
    if (auto v = a.number("size")) opt.size = int(*v);
    if (auto v = a.number("runs")) opt.runs = int(*v);
    if (auto v = a.number("scale")) opt.scale = *v;
    opt.device = a.get("device").value_or("");
    if (auto v = a.get("packet")) opt.packet = parse_packet(*v, "--packet");
    opt.csv = a.get("csv").value_or("");
    opt.quick = a.has("quick");
    opt.style = a.get("style").value_or("");
    opt.volume = a.get("volume").value_or("");
    opt.out = a.get("out").value_or("");
    opt.ct_only = a.has("ct-only");
    opt.target_only = a.has("target");
    opt.shading_only = a.has("shading");
    opt.camera_out = a.get("camera-out").value_or("");
    if (opt.size < 16 || opt.size > 8192) throw Error("--size must be in [16, 8192]");
    if (opt.runs < 1 || opt.runs > 1000) throw Error("--runs must be in [1, 1000]");
    if (what == "overview") return bench::bench_overview(opt);
    if (what == "closeups") return bench::bench_closeups(opt);
    if (what == "layout") return bench::bench_layout(opt);
    if (what == "insert") return bench::bench_insert(opt);
    if (what == "interaction") return bench::bench_interaction(opt);
    if (what == "accuracy") return bench::bench_accuracy(opt);
    if (what == "table1") return bench::bench_table1(opt);
    if (what == "follow-up") return bench::bench_follow_up(opt);
    throw Error("unknown benchmark '" + what + "' (overview, closeups, layout, insert, interaction, accuracy, table1, follow-up)");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "closeup-bench: error: %s\n", e.what());
    return 1;
  }
}
