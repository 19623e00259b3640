// `closeup measure SESSION.json [--csv FILE] [--mtv-threshold 41%|SUV]`:
// the quantitation table (host/analysis/closeup_table.h), one row per closeup.
#include <cstdio>

#include "host/analysis/closeup_table.h"
#include "host/app/cli_common.h"
#include "host/core/error.h"
#include "host/frame/scene_volumes.h"
#include "host/io/file_io.h"
#include "host/scene/session.h"

namespace closeup {

int cmd_measure(int argc, char** argv) {
  CliArgs a(argc, argv, 2, {"csv", "mtv-threshold"}, {});
  if (a.positional().size() != 1) throw Error("measure needs one SESSION.json");
  MtvThreshold t;
  if (auto s = a.get("mtv-threshold")) t = parse_mtv_threshold(*s, "--mtv-threshold");
  const Scene scene = load_session(a.positional()[0]);
  const SceneVolumes vols = load_scene_volumes(scene);
  const std::vector<CloseupRow> rows =
      closeup_rows(scene, [&](const std::string& n) { return vols.get(scene, n); }, t);
  std::fputs(rows_table(rows).c_str(), stdout);
  std::printf("MTV and TLG: the lesion at each closeup's centre, voxels 6-connected to its maximum at or above %s\n",
              mtv_threshold_name(t).c_str());
  if (auto csv = a.get("csv")) {
    write_file_atomic(*csv, rows_csv(rows));
    std::printf("wrote %s\n", csv->c_str());
  }
  return 0;
}

}  // namespace closeup
