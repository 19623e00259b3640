// `closeup compare BASELINE.session.json --volume FU_PET=PATH --volume
// FU_CT=PATH --out S.json [--csv response.csv] [--transform FILE] [--affine]
// [--tolerance MM]`: a follow-up reading. Registers the follow-up CT to the
// baseline CT (host/analysis/registration.h; --transform skips it), measures
// the response lesion by lesion (host/analysis/response.h), and writes a
// session of two time points (host/scene/session.h v2) in which each
// baseline closeup has its twin on the follow-up, new lesions a closeup of
// their own, and the response table. `closeup demo --follow-up` runs it on
// the phantom's pair and renders the paired view.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <tuple>

#include "host/analysis/registration.h"
#include "host/analysis/response.h"
#include "host/app/cli_common.h"
#include "host/core/error.h"
#include "host/frame/frame.h"
#include "host/frame/scene_volumes.h"
#include "host/io/image_io.h"
#include "host/io/file_io.h"
#include "host/io/transform_io.h"
#include "host/io/suv.h"
#include "host/io/volume_io.h"
#include "host/phantom/demo_scene.h"
#include "host/phantom/follow_up.h"
#include "host/phantom/phantom.h"
#include "host/scene/session.h"
#include "host/scene/twins.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

struct CompareRequest {
  Scene baseline;                       // one study, as read
  std::vector<VolumeStyle> follow_up;   // --volume NAME=PATH
  std::string transform;                // given (--transform), else registered
  RegistrationKind kind = RegistrationKind::Rigid;
  double tolerance_mm = 20.0;
  std::string out;                      // the session; the registration is saved beside it
};

struct Compared {
  Scene scene;
  ResponseResult response;
};

// The scene's first volume of modality m at time point tp, or throws.
const VolumeStyle& study_volume(const Scene& s, Modality m, size_t tp, const char* what) {
  for (const VolumeStyle& v : s.volumes)
    if (v.timepoint == tp && v.modality == m) return v;
  throw Error(std::string(what) + " has no " + modality_name(m) + " volume");
}

Volume load_style(const VolumeStyle& v) {
  Volume vol = load_volume(v.resolved_path.empty() ? v.path : v.resolved_path, v.name, v.modality);
  if (!v.transform.empty()) vol.registration = load_transform(v.resolved_transform.empty() ? v.transform : v.resolved_transform);
  return vol;
}

std::optional<double> change(double pct) { return std::isfinite(pct) ? std::optional(pct) : std::nullopt; }

LesionFigures figures(const LesionAtTime& t) { return {t.present, t.suvmax, t.suvpeak, t.mtv_ml, t.tlg}; }

ResponseSummary summary(const ResponseResult& r) {
  ResponseSummary s;
  s.units = r.units;
  s.patient = percist_name(r.patient);
  s.hottest_change_pct = change(r.hottest_change_pct);
  for (const LesionResponse& l : r.lesions) {
    LesionChange c;
    c.lesion = "L" + std::to_string(l.id);
    c.status = lesion_status_name(l.status);
    c.baseline = figures(l.baseline);
    c.follow_up = figures(l.follow_up);
    c.suvmax_change_pct = change(l.suvmax_change_pct);
    c.suvpeak_change_pct = change(l.suvpeak_change_pct);
    c.mtv_change_pct = change(l.mtv_change_pct);
    c.tlg_change_pct = change(l.tlg_change_pct);
    c.category = percist_name(l.category);
    s.lesions.push_back(c);
  }
  return s;
}

// Both PETs on one SUV scale: a baseline PET whose window comes from its data
// gets that window fixed, and the follow-up's PET the same.
void fix_pet_windows(Scene& scene) {
  VolumeStyle* bl = nullptr;
  for (VolumeStyle& v : scene.volumes)
    if (v.timepoint == 0 && v.modality == Modality::PT && !bl) bl = &v;
  if (!bl) return;
  if (!bl->window) {
    Volume vol = load_style(*bl);
    express_in_suv(vol, parse_suv_choice(scene.suv, "suv"));
    bl->window = shown_volume(*bl, vol).window;
    bl->window_preset.clear();
  }
  for (VolumeStyle& v : scene.volumes)
    if (v.timepoint == 1 && v.modality == Modality::PT) {
      v.window = bl->window;
      v.window_preset.clear();
    }
}

std::string transform_beside(const std::string& session) {
  fs::path p(session);
  std::string stem = p.filename().string();
  for (const char* ext : {".session.json", ".json"})
    if (stem.size() > std::strlen(ext) && stem.compare(stem.size() - std::strlen(ext), std::string::npos, ext) == 0) {
      stem.resize(stem.size() - std::strlen(ext));
      break;
    }
  return (p.parent_path() / (stem + ".fu_to_bl.tfm")).string();
}

// The registration, given or computed (printed with its time and metric).
glm::dmat4 follow_up_transform(const CompareRequest& q, const Volume& bl_ct, const Volume& fu_ct, std::string& path) {
  if (!q.transform.empty()) {
    path = q.transform;
    return load_transform(q.transform);
  }
  RegistrationOptions o;
  o.kind = q.kind;
  const RegistrationResult r = register_ct(bl_ct, fu_ct, o);
  std::printf("%s\n", registration_summary(r).c_str());
  path = transform_beside(q.out);
  save_itk_transform(r.follow_up_to_baseline, path);
  std::printf("wrote %s (follow-up world -> baseline world)\n", path.c_str());
  return r.follow_up_to_baseline;
}

Compared compare(const CompareRequest& q) {
  if (!q.baseline.timepoints.empty()) throw Error("the baseline session already holds time points");
  Compared out;
  Scene& scene = out.scene;
  scene = q.baseline;
  FollowUpStudy fu;
  fu.volumes = q.follow_up;
  Scene probe = scene;
  add_follow_up(probe, fu);  // names and modalities checked before the long work
  const Volume bl_ct = load_style(study_volume(probe, Modality::CT, 0, "the baseline"));
  const Volume bl_pet = load_style(study_volume(probe, Modality::PT, 0, "the baseline"));
  const Volume fu_ct = load_style(study_volume(probe, Modality::CT, 1, "the follow-up (--volume)"));
  const Volume fu_pet = load_style(study_volume(probe, Modality::PT, 1, "the follow-up (--volume)"));
  std::string transform_path;
  const glm::dmat4 t = follow_up_transform(q, bl_ct, fu_ct, transform_path);
  ResponseOptions ro;
  ro.match_tolerance_mm = q.tolerance_mm;
  out.response = assess_response(bl_pet, fu_pet, t, ro);

  fu.transform = fu.resolved_transform = fs::absolute(transform_path).lexically_normal().string();
  add_follow_up(scene, fu);
  fix_pet_windows(scene);
  std::vector<LesionPlace> places;
  for (const LesionResponse& l : out.response.lesions)
    places.push_back({"L" + std::to_string(l.id), lesion_status_name(l.status),
                      l.status == LesionStatus::New ? l.follow_up_in_baseline_mm : l.baseline.at_mm});
  assign_lesions(scene, places, q.tolerance_mm);
  add_twins(scene);
  scene.response = summary(out.response);
  return out;
}

// --volume NAME=PATH: the follow-up's volumes, modality from the file, else the name.
std::vector<VolumeStyle> follow_up_volumes(const CliArgs& a) {
  std::vector<VolumeStyle> out;
  for (const std::string& spec : a.all("volume")) {
    const size_t eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
      throw Error("--volume '" + spec + "' must be NAME=PATH");
    VolumeStyle v;
    v.name = spec.substr(0, eq);
    v.path = v.resolved_path = fs::absolute(spec.substr(eq + 1)).lexically_normal().string();
    const Volume probe = load_volume(v.path, v.name);
    v.modality = probe.modality != Modality::Other ? probe.modality : guess_modality(v.name);
    fill_style_defaults(v);
    out.push_back(v);
  }
  return out;
}

void write_outputs(const Compared& c, const std::string& out, const std::optional<std::string>& csv) {
  save_session(c.scene, out);
  std::printf("%s", response_table(c.response).c_str());
  std::printf("wrote %s (baseline and follow-up, %zu closeups, patient %s)\n", out.c_str(), c.scene.closeups.size(),
              c.scene.response.patient.c_str());
  if (csv) {
    write_file_atomic(*csv, response_csv(c.response));
    std::printf("wrote %s\n", csv->c_str());
  }
}

}  // namespace

int cmd_compare(int argc, char** argv) {
  CliArgs a(argc, argv, 2, {"volume", "out", "csv", "transform", "tolerance"}, {"affine"}, {"volume"});
  if (a.positional().size() != 1) throw Error("compare needs one BASELINE.session.json");
  const auto out = a.get("out");
  if (!out) throw Error("compare needs --out SESSION.json");
  if (a.all("volume").empty()) throw Error("compare needs the follow-up as --volume FU_PET=PATH --volume FU_CT=PATH");
  if (a.has("transform") && a.has("affine")) throw Error("--affine registers; --transform gives the registration: not both");
  CompareRequest q;
  q.baseline = load_session(a.positional()[0]);
  q.follow_up = follow_up_volumes(a);
  if (auto t = a.get("transform")) {
    load_transform(*t);  // a bad file fails before any work
    q.transform = *t;
  }
  q.kind = a.has("affine") ? RegistrationKind::Affine : RegistrationKind::Rigid;
  if (auto tol = a.number("tolerance")) {
    if (!(*tol > 0.0)) throw Error("--tolerance must be > 0 mm");
    q.tolerance_mm = *tol;
  }
  q.out = *out;
  write_outputs(compare(q), *out, a.get("csv"));
  return 0;
}

int demo_follow_up(const CliArgs& a, const std::string& dir) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string data = (fs::path(dir) / "data").string();
  const Phantom bl = make_phantom_study(follow_up_baseline_study(), 1.0);
  const PhantomFiles bf = write_phantom_files(bl, data, false);
  const FollowUpFiles ff = write_follow_up_files(make_follow_up_phantom(1.0), data, false);
  CompareRequest q;
  q.baseline = figure1_scene(bl, bf);
  q.baseline.image = {1400, 1050};  // twice the closeups: room for the pairs beside the body
  for (const auto& [name, path, m] : {std::tuple{"FU_CT", ff.ct, Modality::CT}, {"FU_PET", ff.pet, Modality::PT}}) {
    VolumeStyle v = default_style(m);
    v.name = name;
    v.path = v.resolved_path = fs::absolute(path).lexically_normal().string();
    q.follow_up.push_back(v);
  }
  q.out = (fs::path(dir) / "follow_up.session.json").string();
  Compared c = compare(q);

  ClContext cl(cl_options(a));
  check_frame_fits(cl.info(), c.scene.image.width, c.scene.image.height);
  const SceneVolumes vols = load_scene_volumes(c.scene);
  FrameRenderer fr(cl);
  const Frame f = fr.render(c.scene, vols);
  const std::string image = (fs::path(dir) / "follow_up.png").string();
  write_rgba8(image, c.scene.image.width, c.scene.image.height, f.rgba.data());
  c.scene.closeups = f.closeups;  // reopens with this layout
  write_outputs(c, q.out, (fs::path(dir) / "response.csv").string());
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("closeup demo --follow-up on %s (%.0f ms)\nwrote %s\n", cl.info().name.c_str(), ms, image.c_str());
  return 0;
}

}  // namespace closeup
