#include "host/frame/scene_volumes.h"

#include <algorithm>
#include <exception>
#include <future>

#include "host/core/error.h"
#include "host/io/suv.h"
#include "host/io/transform_io.h"
#include "host/io/volume_io.h"

namespace closeup {

int scene_index(const Scene& s, const std::string& name) {
  for (size_t i = 0; i < s.volumes.size(); ++i)
    if (s.volumes[i].name == name) return int(i);
  return -1;
}

const Volume* SceneVolumes::get(const Scene& s, const std::string& name) const {
  const int i = scene_index(s, name);
  return i < 0 || size_t(i) >= by_index.size() ? nullptr : by_index[size_t(i)].get();
}

std::vector<size_t> used_volumes(const Scene& scene) {
  std::vector<bool> used(scene.volumes.size(), false);
  auto mark = [&](const std::string& name) {
    const int i = scene_index(scene, name);
    if (i < 0) throw Error("scene names no volume '" + name + "'");
    used[size_t(i)] = true;
  };
  mark(scene.overview.reference);
  for (const Closeup& c : scene.closeups)
    for (const std::string& n : c.volumes) mark(n);
  std::vector<size_t> out;
  for (size_t i = 0; i < used.size(); ++i)
    if (used[i]) out.push_back(i);
  return out;
}

SceneVolumes load_scene_volumes(const Scene& scene, const std::function<void(const Volume&)>& loaded) {
  SceneVolumes sv;
  sv.by_index.resize(scene.volumes.size());
  auto load_one = [&](size_t i) {
    const VolumeStyle& st = scene.volumes[i];
    const std::string& path = st.resolved_path.empty() ? st.path : st.resolved_path;
    auto v = std::make_unique<Volume>(load_volume(path, st.name, st.modality));
    v->modality = st.modality;
    // A PET with a known SUV factor is shown in the scene's SUV everywhere (docs/design.md).
    express_in_suv(*v, parse_suv_choice(scene.suv, "suv"));
    if (!st.transform.empty())
      v->registration = load_transform(st.resolved_transform.empty() ? st.transform : st.resolved_transform);
    if (loaded) loaded(*v);
    sv.by_index[i] = std::move(v);
  };
  // Each volume on a thread of its own (decoding and the brick grid are CPU
  // work, the files independent): the first here, the others beside it. An
  // error is the first volume's in the scene's order, whatever finished first.
  const std::vector<size_t> used = used_volumes(scene);
  std::vector<std::future<void>> others;
  for (size_t k = 1; k < used.size(); ++k) others.push_back(std::async(std::launch::async, load_one, used[k]));
  std::exception_ptr failed;
  try {
    if (!used.empty()) load_one(used[0]);
  } catch (...) {
    failed = std::current_exception();
  }
  for (std::future<void>& f : others) {
    try {
      f.get();
    } catch (...) {
      if (!failed) failed = std::current_exception();
    }
  }
  if (failed) std::rethrow_exception(failed);
  return sv;
}

std::vector<std::string> unit_notes(const Scene& scene, const SceneVolumes& vols) {
  std::vector<std::string> notes;
  for (size_t i = 0; i < scene.volumes.size() && i < vols.by_index.size(); ++i) {
    const Volume* v = vols.by_index[i].get();
    if (!v || v->modality != Modality::PT || v->units == "SUVbw") continue;
    const std::string u = value_units(*v);
    if (is_suv_unit(u)) {
      notes.push_back("PET '" + scene.volumes[i].name + "' is shown in " + u +
                      ": its values, windows, iso values, raw outputs and labels");
      continue;
    }
    notes.push_back("PET '" + scene.volumes[i].name + "' has no SUV factor" +
                    (v->suv_problem.empty() ? std::string() : " (" + v->suv_problem + ")") +
                    ": its values, windows and labels are in " + u + ", not SUV");
  }
  return notes;
}

}  // namespace closeup
