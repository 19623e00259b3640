// `closeup hotspots SESSION.json|--volume NAME=PATH ... [--pet NAME]
// [--threshold SUV|percist] [--liver X,Y,Z] [--merge-mm D]
// [--mtv-threshold 41%|SUV] [--csv FILE] [--out SESSION.json [--size WxH]]`: candidate
// lesions (host/analysis/hotspots.h), printed, as CSV, and as a session with
// one closeup per candidate laid out by the force layout.
#include <algorithm>
#include <cctype>
#include <cstdio>

#include "host/analysis/hotspots.h"
#include "host/app/cli_common.h"
#include "host/core/error.h"
#include "host/frame/frame.h"
#include "host/frame/scene_volumes.h"
#include "host/io/file_io.h"
#include "host/io/suv.h"
#include "host/scene/session.h"

namespace closeup {

namespace {

const std::vector<std::string> kValued = {"volume", "reference", "transform", "suv",  "pet",  "threshold", "liver",
                                          "merge-mm", "mtv-threshold", "csv", "out", "size", "device", "packet"};

// The command's arguments, with the PET as the overview's reference when
// neither a session nor --reference names one (--pet, else the --volume
// whose name says PET, PT or SUV).
CliArgs hotspot_arguments(int argc, char** argv) {
  const CliArgs a(argc, argv, 2, kValued, {"verbose"}, {"volume", "transform"});
  std::vector<std::string> args(argv, argv + argc);
  if (a.positional().empty() && !a.has("reference")) {
    std::string ref = a.get("pet").value_or("");
    if (ref.empty())
      for (const std::string& spec : a.all("volume")) {
        const std::string name = spec.substr(0, spec.find('='));
        std::string lower;
        for (char ch : name) lower += char(std::tolower(static_cast<unsigned char>(ch)));
        if (ref.empty() && (lower.find("pet") != std::string::npos || lower == "pt" || lower.find("suv") != std::string::npos))
          ref = name;
      }
    if (ref.empty()) throw Error("hotspots needs --pet NAME (which --volume is the PET)");
    args.push_back("--reference");
    args.push_back(ref);
  }
  std::vector<char*> ptrs;
  for (std::string& s : args) ptrs.push_back(s.data());
  return CliArgs(int(ptrs.size()), ptrs.data(), 2, kValued, {"verbose"}, {"volume", "transform"});
}

HotspotOptions hotspot_options(const CliArgs& b) {
  HotspotOptions o;
  if (auto t = b.get("threshold")) {
    if (*t == "percist")
      o.percist = true;
    else {
      o.threshold = parse_number(*t, "--threshold");
      if (!(*o.threshold > 0)) throw Error("--threshold must be > 0 (an SUV) or 'percist'");
    }
  }
  o.liver_mm = b.triple("liver");
  if (auto m = b.number("merge-mm")) {
    if (!(*m >= 0)) throw Error("--merge-mm must be >= 0");
    o.merge_mm = *m;
  }
  if (auto s = b.get("mtv-threshold")) o.mtv = parse_mtv_threshold(*s, "--mtv-threshold");
  return o;
}

// The session of --out: one closeup per candidate, laid out by the frame's
// layout pass (it needs the overview's silhouette).
void write_hotspot_session(const CliArgs& b, const Scene& scene, const HotspotResult& r, const std::string& pet,
                           const std::string& out) {
  Scene s = scene;
  s.closeups = hotspot_closeups(r, scene, pet);
  if (auto size = b.size("size")) {
    if (size->x <= 0 || size->y <= 0) throw Error("--size '" + *b.get("size") + "' must be at least 1x1");
    s.image.width = size->x;
    s.image.height = size->y;
  }
  ClContext cl(cl_options(b));
  check_frame_fits(cl.info(), s.image.width, s.image.height);
  const SceneVolumes all = load_scene_volumes(s);
  FrameRenderer fr(cl);
  const Frame f = fr.render(s, all);
  s.closeups = f.closeups;
  save_session(s, out);
  std::printf("wrote %s (%zu closeups; render it with closeup render %s --out IMAGE)\n", out.c_str(),
              s.closeups.size(), out.c_str());
}

}  // namespace

int cmd_hotspots(int argc, char** argv) {
  const CliArgs b = hotspot_arguments(argc, argv);
  const Scene scene = scene_from_arguments(b, "hotspots");

  std::string pet = b.get("pet").value_or("");
  if (pet.empty())
    for (const VolumeStyle& v : scene.volumes)
      if (v.modality == Modality::PT && pet.empty()) pet = v.name;
  const VolumeStyle* pst = find_volume(scene, pet);
  if (pet.empty() || !pst) throw Error(pet.empty() ? "hotspots: the scene has no PET volume (give --pet NAME)"
                                                   : "--pet '" + pet + "' names no volume");
  const HotspotOptions o = hotspot_options(b);

  // Load the PET (alone: the CT is only named in the session written).
  Scene pet_only = scene;
  pet_only.overview.reference = pet;
  pet_only.closeups.clear();
  const SceneVolumes vols = load_scene_volumes(pet_only);
  const Volume* loaded = vols.get(pet_only, pet);
  if (!loaded) throw Error("hotspots: could not load PET '" + pet + "'");
  if (!pet_units(*loaded).suv)
    warn("PET '" + pet + "' has no SUV factor: hotspots are in its stored units (" +
         (loaded->units.empty() ? std::string("as stored") : loaded->units) + "), threshold included");
  // PERCIST defines its threshold in SUL: without --suv (or a session's
  // "suv"), a PERCIST run reads the PET in SUL when its patient's size and
  // sex allow, and says so when they do not.
  Volume sul;
  const Volume* v = loaded;
  std::string percist_unit_note;
  if (o.percist && !b.has("suv") && scene.suv == "bw" && loaded->units == "SUVbw") {
    sul = *loaded;
    try {
      express_in_suv(sul, parse_suv_choice("lbm", "--suv"));
      v = &sul;
    } catch (const Error& e) {
      percist_unit_note = std::string(" in SUVbw, not SUL: ") + e.what();
    }
  }
  const HotspotResult r = find_hotspots(*v, o);

  std::printf("%zu hotspot%s in %s above %s %.2f%s%s", r.hotspots.size(), r.hotspots.size() == 1 ? "" : "s",
              pet.c_str(), r.units.suv ? r.units.units.c_str() : "", r.threshold,
              o.percist ? " (PERCIST: 1.5 x liver mean + 2 SD)" : "", percist_unit_note.c_str());
  if (r.liver.found)
    std::printf("; liver %s at (%.0f, %.0f, %.0f) mm: mean %.2f SD %.2f", r.liver.estimated ? "found" : "given",
                r.liver.center_mm.x, r.liver.center_mm.y, r.liver.center_mm.z, r.liver.mean, r.liver.sd);
  std::printf("\n%s", hotspots_table(r).c_str());
  if (auto csv = b.get("csv")) {
    write_file_atomic(*csv, hotspots_csv(r));
    std::printf("wrote %s\n", csv->c_str());
  }
  if (auto out = b.get("out")) write_hotspot_session(b, scene, r, pet, *out);
  return 0;
}

}  // namespace closeup
