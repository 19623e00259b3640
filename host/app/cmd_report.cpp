// `closeup report SESSION.json --out REPORT.pdf [--dicom OUT.dcm]
// [--mtv-threshold 41%|SUV]`: the rendered frame, the closeups' table and the
// study's identifiers as a PDF, and the frame as a DICOM Secondary Capture
// of the source study (host/analysis/report.h).
#include <cstdio>

#include "host/analysis/report.h"
#include "host/app/cli_common.h"
#include "host/core/error.h"
#include "host/frame/frame.h"
#include "host/frame/scene_volumes.h"
#include "host/io/file_io.h"
#include "host/scene/session.h"

namespace closeup {

int cmd_report(int argc, char** argv) {
  CliArgs a(argc, argv, 2, {"out", "dicom", "mtv-threshold", "suv", "device", "packet"}, {"verbose"});
  if (a.positional().size() != 1) throw Error("report needs one SESSION.json");
  const auto out = a.get("out");
  if (!out) throw Error("report needs --out REPORT.pdf");
  MtvThreshold t;
  if (auto s = a.get("mtv-threshold")) t = parse_mtv_threshold(*s, "--mtv-threshold");
  const std::string session = a.positional()[0];
  Scene scene = load_session(session);
  apply_suv_option(a, scene);
  const StudyIdentifiers study = scene_study_identifiers(scene);

  ClContext cl(cl_options(a));
  check_frame_fits(cl.info(), scene.image.width, scene.image.height);
  const SceneVolumes vols = load_scene_volumes(scene);
  FrameRenderer fr(cl);
  const Frame f = fr.render(scene, vols);

  ReportContent r;
  r.session_name = session;
  r.study = study;
  r.frame = {scene.image.width, scene.image.height, f.rgba};
  Scene laid = scene;
  laid.closeups = f.closeups;  // the 2D slabs' heights as shown
  r.rows = closeup_rows(laid, [&](const std::string& n) { return vols.get(scene, n); }, t);
  r.mtv_threshold = mtv_threshold_name(t);
  r.response = scene.response;
  write_report_pdf(r, *out);
  std::printf("wrote %s (%zu closeups; study identifiers %s)\n", out->c_str(), r.rows.size(),
              study.known() ? ("from " + study.source).c_str() : "not known");
  if (auto dcm = a.get("dicom")) {
    constexpr size_t kSessionLimit = size_t(64) << 20;
    write_secondary_capture(r.frame, study, read_file(session, kSessionLimit, "session file"), *dcm);
    std::printf("wrote %s (DICOM Secondary Capture, a new series%s)\n", dcm->c_str(),
                study.study_uid.empty() ? " in a study of its own: the source study is not known" : " of the source study");
  }
  return 0;
}

}  // namespace closeup
