// `closeup measure SESSION.json [--csv FILE] [--mtv-threshold 41%|SUV] [--suv KIND]`:
// the quantitation table (host/analysis/closeup_table.h), one row per closeup,
// in the session's SUV (the header's names stay, the unit line says which).
#include <cstdio>

#include "host/analysis/closeup_table.h"
#include "host/app/cli_common.h"
#include "host/core/error.h"
#include "host/frame/scene_volumes.h"
#include "host/io/file_io.h"
#include "host/scene/session.h"

namespace closeup {

int cmd_measure(int argc, char** argv) {
  CliArgs a(argc, argv, 2, {"csv", "mtv-threshold", "suv"}, {});
  if (a.positional().size() != 1) throw Error("measure needs one SESSION.json");
  MtvThreshold t;
  if (auto s = a.get("mtv-threshold")) t = parse_mtv_threshold(*s, "--mtv-threshold");
  Scene scene = load_session(a.positional()[0]);
  apply_suv_option(a, scene);
  const SceneVolumes vols = load_scene_volumes(scene);
  const std::vector<CloseupRow> rows =
      closeup_rows(scene, [&](const std::string& n) { return vols.get(scene, n); }, t);
  std::fputs(rows_table(rows).c_str(), stdout);
  std::string units;
  for (const CloseupRow& r : rows)
    if (r.measured && units.find(r.q.units.units) == std::string::npos)
      units += (units.empty() ? "" : ", ") + (r.q.units.units.empty() ? std::string("stored units") : r.q.units.units);
  if (!units.empty()) std::printf("figures in %s\n", units.c_str());
  std::printf("the lesion each closeup shows: the uptake basin at its centre, or the nearest one in it (never a "
              "physiological organ); MTV and TLG: voxels 6-connected to its maximum at or above %s\n",
              mtv_threshold_name(t).c_str());
  if (auto csv = a.get("csv")) {
    write_file_atomic(*csv, rows_csv(rows));
    std::printf("wrote %s\n", csv->c_str());
  }
  return 0;
}

}  // namespace closeup
