#include "host/scene/session.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "host/core/error.h"
#include "host/io/suv.h"
#include "host/io/file_io.h"
#include "host/scene/window_preset.h"

namespace closeup {

namespace fs = std::filesystem;
// ordered_json keeps the file's key order, so warnings come in reading order,
// and lets the writer choose a fixed, readable key order.
using Json = nlohmann::ordered_json;

namespace {

// A session file is a few kilobytes of JSON; one over this is not a session
// (and nlohmann would hold it several times over in memory).
constexpr size_t kMaxSessionBytes = size_t(64) << 20;

// Largest image side a session may ask for; bigger is almost surely a typo
// and would try to allocate gigabytes.
constexpr long long kMaxImageSide = 16384;
constexpr int kMaxDepth = 64;
// Closeups per session, and image pixels times closeups: the layout's cost
// and the frame's per-closeup decorations grow with both (1000 closeups
// took minutes; docs/usage.md "Hostile input"); a 1024 x 1024 image
// holds at most 256 closeups, a 4096 x 4096 one 16.
constexpr size_t kMaxCloseups = 256;
constexpr double kMaxPixelCloseups = 1024.0 * 1024.0 * 256.0;
// Overview step, in voxels: below this a ray samples more than a thousand
// times per voxel and its sample count can leave the kernels' 32-bit lattice.
constexpr double kMinStepVoxels = 1e-3;

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}
std::string at(const std::string& path, size_t i) { return path + "[" + std::to_string(i) + "]"; }

std::string got(const Json& j) { return std::string(" (got ") + j.type_name() + ")"; }

// Turns key-path messages into Errors that name the file.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& message) const { closeup::fail(ErrorKind::Session, source_, message); }
  void warn_unknown(const std::string& path) const { warn(source_ + ": unknown key " + path); }

  std::string as_string(const Json& j, const std::string& path) const {
    if (!j.is_string()) fail(path + " must be a string" + got(j));
    return j.get<std::string>();
  }
  double as_number(const Json& j, const std::string& path) const {
    if (!j.is_number()) fail(path + " must be a number" + got(j));
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(path + " must be finite");
    return v;
  }
  long long as_integer(const Json& j, const std::string& path) const {
    if (!j.is_number_integer()) fail(path + " must be an integer" + got(j));
    if (j.is_number_unsigned() && j.get<unsigned long long>() > 1ull << 62) fail(path + " is too large");
    return j.get<long long>();
  }
  bool as_bool(const Json& j, const std::string& path) const {
    if (!j.is_boolean()) fail(path + " must be true or false" + got(j));
    return j.get<bool>();
  }
  template <int N>
  glm::vec<N, double> as_vec(const Json& j, const std::string& path) const {
    if (!j.is_array()) fail(path + " must be an array of " + std::to_string(N) + " numbers" + got(j));
    if (j.size() != size_t(N))
      fail(path + " must be an array of " + std::to_string(N) + " numbers (got " + std::to_string(j.size()) +
           ")");
    glm::vec<N, double> v;
    for (int i = 0; i < N; ++i) v[i] = as_number(j[size_t(i)], at(path, size_t(i)));
    return v;
  }
  glm::dvec2 as_window(const Json& j, const std::string& path) const {
    const glm::dvec2 w = as_vec<2>(j, path);
    if (!(w.x < w.y)) fail(path + " must be [lo, hi] with lo < hi");
    return w;
  }
  // Parses an enum name, re-throwing parse_*'s message with the key path.
  template <class Parse>
  auto as_name(const Json& j, const std::string& path, Parse parse) const {
    const std::string s = as_string(j, path);
    try {
      return parse(s);
    } catch (const Error& e) {
      fail(path + ": " + e.what());
    }
  }

 private:
  std::string source_;
};

// A JSON object being read: remembers which keys were asked for, so that
// finish() can warn about the others.
class Object {
 public:
  Object(const Reader& r, const Json& j, std::string path) : r_(r), j_(j), path_(std::move(path)) {
    if (!j_.is_object()) r_.fail((path_.empty() ? std::string("the top level") : path_) + " must be an object" + got(j_));
  }

  std::string path(const std::string& key) const { return join(path_, key); }
  bool has(const std::string& key) const { return j_.contains(key); }
  const Json* get(const std::string& key) {
    known_.insert(key);
    auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  const Json& need(const std::string& key) {
    const Json* j = get(key);
    if (!j) r_.fail(path(key) + " is required");
    return *j;
  }
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!known_.count(it.key())) r_.warn_unknown(path(it.key()));
  }

  std::optional<std::string> opt_string(const std::string& key) {
    const Json* j = get(key);
    return j ? std::optional(r_.as_string(*j, path(key))) : std::nullopt;
  }
  std::string req_string(const std::string& key) { return r_.as_string(need(key), path(key)); }
  std::optional<double> opt_number(const std::string& key) {
    const Json* j = get(key);
    return j ? std::optional(r_.as_number(*j, path(key))) : std::nullopt;
  }
  std::optional<bool> opt_bool(const std::string& key) {
    const Json* j = get(key);
    return j ? std::optional(r_.as_bool(*j, path(key))) : std::nullopt;
  }
  template <int N>
  std::optional<glm::vec<N, double>> opt_vec(const std::string& key) {
    const Json* j = get(key);
    return j ? std::optional(r_.template as_vec<N>(*j, path(key))) : std::nullopt;
  }
  template <class Parse>
  auto opt_name(const std::string& key, Parse parse) -> std::optional<decltype(parse(std::string()))> {
    const Json* j = get(key);
    if (!j) return std::nullopt;
    return r_.as_name(*j, path(key), parse);
  }

 private:
  const Reader& r_;
  const Json& j_;
  std::string path_;
  std::set<std::string> known_;
};

// nlohmann quotes the bytes it last read, which may be binary or broken
// UTF-8: escape them so the message stays one printable line.
std::string printable(const std::string& s) {
  std::string out;
  for (unsigned char ch : s) {
    if (ch >= 0x20 && ch < 0x7f) {
      out += char(ch);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", ch);
      out += buf;
    }
  }
  return out;
}

// Line and column (both 1-based) of a byte offset (0-based).
std::pair<size_t, size_t> line_column(const std::string& text, size_t pos) {
  pos = std::min(pos, text.size());
  const size_t line = 1 + size_t(std::count(text.begin(), text.begin() + ptrdiff_t(pos), '\n'));
  const size_t nl = pos == 0 ? std::string::npos : text.rfind('\n', pos - 1);
  const size_t column = nl == std::string::npos ? pos + 1 : pos - nl;
  return {line, column};
}

// Parses JSON, refusing duplicate keys (nlohmann would silently keep the
// last one, hiding an edit) and turning syntax errors into file:line:column.
Json parse_json(const std::string& text, const Reader& r, const std::string& source) {
  struct Frame {
    bool object;
    std::string path;
    std::string last_key;
    size_t next_index = 0;
    std::set<std::string> keys;
  };
  std::vector<Frame> stack;
  auto slot = [&]() -> std::string {
    if (stack.empty()) return "";
    Frame& parent = stack.back();
    return parent.object ? join(parent.path, parent.last_key) : at(parent.path, parent.next_index++);
  };
  Json::parser_callback_t cb = [&](int depth, Json::parse_event_t event, Json& parsed) {
    // A session nests 5 deep; refusing far deeper input keeps the key paths
    // (one per level) from growing quadratically on a hostile file.
    if (depth > kMaxDepth) r.fail("JSON nests deeper than " + std::to_string(kMaxDepth) + " levels");
    switch (event) {
      case Json::parse_event_t::object_start: {
        std::string p = slot();
        stack.push_back({true, std::move(p), "", 0, {}});
        break;
      }
      case Json::parse_event_t::array_start: {
        std::string p = slot();
        stack.push_back({false, std::move(p), "", 0, {}});
        break;
      }
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        stack.pop_back();
        break;
      case Json::parse_event_t::key: {
        Frame& f = stack.back();
        f.last_key = parsed.get<std::string>();
        if (!f.keys.insert(f.last_key).second) r.fail(join(f.path, f.last_key) + " is given twice");
        break;
      }
      case Json::parse_event_t::value:
        if (!stack.empty() && !stack.back().object) stack.back().next_index++;
        break;
    }
    return true;
  };
  try {
    return Json::parse(text, cb);
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann's byte is the 1-based offset of the last character read.
    const auto [line, column] = line_column(text, e.byte == 0 ? 0 : e.byte - 1);
    std::string why = e.what();
    const size_t col = why.find("column ");
    const size_t colon = why.find(": ", col == std::string::npos ? 0 : col);
    if (colon != std::string::npos) why = why.substr(colon + 2);
    why = printable(why);
    throw Error(source + ":" + std::to_string(line) + ":" + std::to_string(column) +
                ": JSON syntax error: " + why);
  } catch (const nlohmann::json::exception& e) {
    // For example out_of_range 406 "number overflow parsing '1e400'", which
    // carries no position.
    std::string why = e.what();
    const size_t bracket = why.find("] ");
    if (bracket != std::string::npos) why = why.substr(bracket + 2);
    throw Error(source + ": JSON error: " + why);
  }
}

fs::path absolute_dir(const std::string& dir) {
  return (dir.empty() ? fs::current_path() : fs::absolute(dir)).lexically_normal();
}

// [[value, r, g, b, a], ...] sorted by value, colours in [0, 1].
// "shading": {"on", "ambient", "diffuse", "specular", "shininess",
// "gradient_scale"}, each optional (Shading in host/scene/scene.h).
Shading read_shading(const Reader& r, const Json& j, const std::string& path) {
  Object o(r, j, path);
  Shading s;
  s.on = o.opt_bool("on");
  auto non_negative = [&](const char* key) {
    const std::optional<double> v = o.opt_number(key);
    if (v && !(*v >= 0.0)) r.fail(o.path(key) + " must be >= 0");
    return v;
  };
#define CLOSEUP_SHADING_READ(name, value) s.name = non_negative(#name);
  CLOSEUP_SHADING_TERMS(CLOSEUP_SHADING_READ)
#undef CLOSEUP_SHADING_READ
  o.finish();
  return s;
}

Json shading_json(const Shading& s) {
  Json j = Json::object();
  if (s.on) j["on"] = *s.on;
#define CLOSEUP_SHADING_WRITE(name, value) \
  if (s.name) j[#name] = *s.name;
  CLOSEUP_SHADING_TERMS(CLOSEUP_SHADING_WRITE)
#undef CLOSEUP_SHADING_WRITE
  return j;
}

std::vector<TfPoint> read_tf(const Reader& r, const Json& tf, const std::string& tp) {
  std::vector<TfPoint> out;
  if (!tf.is_array()) r.fail(tp + " must be an array of [value, r, g, b, a]" + got(tf));
  for (size_t i = 0; i < tf.size(); ++i) {
    const std::string pp = at(tp, i);
    const Json& pj = tf[i];
    if (!pj.is_array() || pj.size() != 5) r.fail(pp + " must be [value, r, g, b, a]");
    const double value = r.as_number(pj[0], at(pp, 0));
    float rgba[4];
    for (size_t c = 0; c < 4; ++c) {
      const double x = r.as_number(pj[c + 1], at(pp, c + 1));
      if (x < 0.0 || x > 1.0) r.fail(at(pp, c + 1) + " must be in [0, 1]");
      rgba[c] = float(x);
    }
    if (!out.empty() && !(value > out.back().value))
      r.fail(pp + " value must be greater than " + at(tp, i - 1) + "'s (control points sorted by value)");
    out.push_back({value, rgba[0], rgba[1], rgba[2], rgba[3]});
  }
  return out;
}

// A window: [lo, hi] in data units, or the name of a preset for modality m
// (window_preset.h). A fixed preset sets both; auto leaves `window` empty.
void read_window(const Reader& r, const Json& j, const std::string& path, Modality m,
                 std::optional<glm::dvec2>& window, std::string& preset) {
  if (j.is_string()) {
    const std::string name = j.get<std::string>();
    try {
      const WindowPreset& p = window_preset(name, m);
      preset = p.name;
      window = p.from_data ? std::nullopt : std::optional(p.range);
    } catch (const Error& e) {
      r.fail(path + ": " + e.what());
    }
    return;
  }
  if (!j.is_array()) r.fail(path + " must be [lo, hi] or a window preset name" + got(j));
  window = r.as_window(j, path);
  preset.clear();
}

// A transform file's path as given and resolved against `base`.
void read_transform(const Reader& r, const std::string& t, const std::string& path, const fs::path& base,
                    bool check_files, std::string& given, std::string& resolved) {
  if (t.empty() || t.find('\0') != std::string::npos) r.fail(path + " must be a file path");
  given = t;
  const fs::path tg(t);
  resolved = (tg.is_absolute() ? tg : base / tg).lexically_normal().string();
  std::error_code ec;
  if (check_files && !fs::exists(resolved, ec)) r.fail(path + ": no such file " + resolved);
}

VolumeStyle read_volume(const Reader& r, const Json& j, const std::string& where, const fs::path& base,
                        bool check_files) {
  Object o(r, j, where);
  VolumeStyle v;
  v.name = o.req_string("name");
  if (v.name.empty()) r.fail(o.path("name") + " must not be empty");
  v.path = o.req_string("path");
  if (v.path.empty()) r.fail(o.path("path") + " must not be empty");
  if (v.path.find('\0') != std::string::npos) r.fail(o.path("path") + " must not contain a NUL character");
  const fs::path given(v.path);
  v.resolved_path = (given.is_absolute() ? given : base / given).lexically_normal().string();
  if (check_files) {
    std::error_code ec;
    const bool exists = fs::exists(v.resolved_path, ec);
    if (ec) r.fail(o.path("path") + ": cannot check " + v.resolved_path + ": " + ec.message());
    if (!exists) r.fail(o.path("path") + ": no such file or folder " + v.resolved_path);
  }
  v.modality = r.as_name(o.need("modality"), o.path("modality"), parse_modality);
  if (auto t = o.opt_string("transform")) read_transform(r, *t, o.path("transform"), base, check_files, v.transform, v.resolved_transform);
  if (const Json* w = o.get("window")) read_window(r, *w, o.path("window"), v.modality, v.window, v.window_preset);
  v.lut = o.opt_name("lut", parse_lut);
  v.fused_lut = o.opt_name("fused_lut", parse_lut);
  if (const Json* tf = o.get("tf")) v.tf = read_tf(r, *tf, o.path("tf"));
  if (const Json* sh = o.get("shading")) v.shading = read_shading(r, *sh, o.path("shading"));
  o.finish();
  fill_style_defaults(v);
  return v;
}

// The volumes of one study (time point `tp`), appended to the scene's;
// names are unique across all studies (closeups name their volumes).
void read_volume_list(const Reader& r, const Json& vols, const std::string& where, const fs::path& base,
                      bool check_files, Scene& scene, size_t tp = 0) {
  if (!vols.is_array()) r.fail(where + " must be an array" + got(vols));
  if (vols.empty()) r.fail(where + " must list at least one volume");
  for (size_t i = 0; i < vols.size(); ++i) {
    VolumeStyle v = read_volume(r, vols[i], at(where, i), base, check_files);
    v.timepoint = tp;
    std::vector<size_t> index_in_study(scene.timepoints.size() + 1, 0);
    for (const VolumeStyle& other : scene.volumes) {
      const size_t k = index_in_study[other.timepoint]++;
      if (other.name != v.name) continue;
      const std::string other_where =
          scene.timepoints.empty() ? where : at("timepoints", other.timepoint) + ".volumes";
      r.fail(at(where, i) + ".name: '" + v.name + "' is already used by " + at(other_where, k));
    }
    if (tp < scene.timepoints.size() && !scene.timepoints[tp].transform.empty()) {
      if (!v.transform.empty())
        r.fail(at(where, i) + ".transform: the time point's transform applies to its volumes: give one");
      v.transform = scene.timepoints[tp].transform;
      v.resolved_transform = scene.timepoints[tp].resolved_transform;
    }
    scene.volumes.push_back(std::move(v));
  }
}

// "timepoints": [{name, transform?, volumes}], the first without transform.
void read_timepoints(const Reader& r, const Json& tps, const fs::path& base, bool check_files, Scene& scene) {
  if (!tps.is_array()) r.fail("timepoints must be an array" + got(tps));
  if (tps.empty()) r.fail("timepoints must list at least one time point");
  for (size_t i = 0; i < tps.size(); ++i) {
    Object o(r, tps[i], at("timepoints", i));
    TimePoint tp;
    tp.name = o.req_string("name");
    if (tp.name.empty()) r.fail(o.path("name") + " must not be empty");
    for (const TimePoint& other : scene.timepoints)
      if (other.name == tp.name) r.fail(o.path("name") + ": '" + tp.name + "' is already used by another time point");
    if (auto t = o.opt_string("transform")) {
      if (i == 0) r.fail(o.path("transform") + ": the first time point is the reference world and has no transform");
      read_transform(r, *t, o.path("transform"), base, check_files, tp.transform, tp.resolved_transform);
    }
    scene.timepoints.push_back(tp);
    read_volume_list(r, o.need("volumes"), o.path("volumes"), base, check_files, scene, i);
    o.finish();
  }
}

void read_overview(const Reader& r, const Json& j, Scene& scene) {
  Object o(r, j, "overview");
  OverviewSettings& ov = scene.overview;
  if (auto ref = o.opt_string("reference")) {
    if (!find_volume(scene, *ref)) r.fail(o.path("reference") + ": no volume named '" + *ref + "'");
    ov.reference = *ref;
  }
  if (auto v = o.opt_name("view", parse_view)) ov.view = *v;
  if (auto a = o.opt_number("azimuth")) ov.azimuth_deg = *a;
  if (auto e = o.opt_number("elevation")) {
    if (*e < -90.0 || *e > 90.0) r.fail(o.path("elevation") + " must be in [-90, 90] degrees");
    ov.elevation_deg = *e;
  }
  if (auto f = o.opt_number("fov_mm")) {
    if (!(*f > 0.0)) r.fail(o.path("fov_mm") + " must be > 0");
    ov.fov_mm = *f;
  }
  ov.center_mm = o.opt_vec<3>("center_mm");
  if (auto s = o.opt_number("step")) {
    if (!(*s >= kMinStepVoxels) || !std::isfinite(*s))
      r.fail(o.path("step") + " must be >= 0.001 voxels and finite");
    ov.step = *s;
  }
  ov.lut = o.opt_name("lut", parse_lut);
  if (const Json* w = o.get("window"))
    read_window(r, *w, o.path("window"), find_volume(scene, ov.reference)->modality, ov.window, ov.window_preset);
  if (auto p = o.opt_bool("perspective")) ov.perspective = *p;
  // "exact_mip": true, the older key, reads as "mip": "exact".
  if (auto e = o.opt_bool("exact_mip"); e && *e) ov.mip = MipMode::Exact;
  if (auto m = o.opt_name("mip", parse_mip_mode)) ov.mip = *m;
  o.finish();
}

// ---- writing ---------------------------------------------------------------

// A float as the shortest decimal that reads back as the same float, so that
// 0.05f is written 0.05 rather than 0.05000000074505806.
double tidy(float f) {
  char buf[64];
  const auto end = std::to_chars(buf, buf + sizeof buf, f).ptr;
  double d = f;
  std::from_chars(buf, end, d);
  return d;
}

template <int N>
Json vec_json(const glm::vec<N, double>& v) {
  Json a = Json::array();
  for (int i = 0; i < N; ++i) a.push_back(v[i]);
  return a;
}

// A window as the user gave it: the preset's name while the window is still
// that preset's, else the numbers (a window edited after choosing a preset).
Json window_json(const std::optional<glm::dvec2>& window, const std::string& preset) {
  for (const WindowPreset& p : window_presets())
    if (p.name == preset && (p.from_data ? !window : window && *window == p.range)) return preset;
  return window ? vec_json(*window) : Json();
}

Json tf_json(const std::vector<TfPoint>& tf) {
  Json a = Json::array();
  for (const TfPoint& p : tf) a.push_back({p.value, tidy(p.r), tidy(p.g), tidy(p.b), tidy(p.a)});
  return a;
}

// Styles that blend modalities need the modalities they blend.
void check_style_volumes(const Reader& r, const Object& o, const Closeup& c, const Scene& scene) {
  const bool blends = c.kind == CloseupKind::Volume3D ? c.style3d == Style3D::Fusion : c.style2d == Style2D::Fused;
  const char* style = c.kind == CloseupKind::Volume3D ? style3d_name(c.style3d) : style2d_name(c.style2d);
  if (blends && c.volumes.size() < 2)
    r.fail(o.path("style") + " '" + style + "' needs at least 2 volumes (got " + std::to_string(c.volumes.size()) +
           ")");
  if (c.kind == CloseupKind::Volume3D && c.style3d == Style3D::PetModulatedCt) {
    bool ct = false, pt = false;
    for (const std::string& n : c.volumes) {
      const Modality m = find_volume(scene, n)->modality;
      ct |= m == Modality::CT;
      pt |= m == Modality::PT;
    }
    if (!ct || !pt) r.fail(o.path("style") + " 'pet-modulated-ct' needs a CT and a PT volume");
  }
}

// v / length, except that a vector already of unit length (to rounding) is
// kept as written: dividing again can flip the last bit, and a saved session
// would then not read back as the same text.
template <class V>
V unit(const V& v, double length) {
  return std::abs(length - 1.0) <= 1e-14 ? v : v / length;
}

// ---- closeups: one key table for reader, writer and messages --------------

// One closeup being read: the reader, its JSON object and the scene so far.
struct CloseupReading {
  const Reader& r;
  Object& o;
  Closeup& c;
  const Scene& scene;
  bool is3d() const { return c.kind == CloseupKind::Volume3D; }
  std::string path(const char* key) const { return o.path(key); }
};

// Which closeups a key applies to. A key of the other kind is an error
// rather than an unknown key: it means the kind or the key is wrong, and
// ignoring it would lose an edit.
enum class KeyScope { Common, Only3D, Only2D };

// One closeup key: its reader (called with the key's value, nullptr when
// absent, in table order, so a key may use those above it) and its writer
// (null Json: not written; no writer: the key folds into another one).
struct CloseupKey {
  const char* key;
  KeyScope scope;
  void (*read)(CloseupReading& cr, const Json* j);
  Json (*write)(const Closeup& c);
};

// Common keys.
void read_volumes(CloseupReading& cr, const Json* j) {
  const std::string vp = cr.path("volumes");
  if (!j) cr.r.fail(vp + " is required");
  if (!j->is_array()) cr.r.fail(vp + " must be an array of volume names" + got(*j));
  if (j->empty()) cr.r.fail(vp + " must name at least one volume");
  for (size_t i = 0; i < j->size(); ++i) {
    const std::string name = cr.r.as_string((*j)[i], at(vp, i));
    if (!find_volume(cr.scene, name)) cr.r.fail(at(vp, i) + ": no volume named '" + name + "'");
    if (std::find(cr.c.volumes.begin(), cr.c.volumes.end(), name) != cr.c.volumes.end())
      cr.r.fail(at(vp, i) + ": '" + name + "' is listed twice");
    cr.c.volumes.push_back(name);
  }
}

void read_style(CloseupReading& cr, const Json* j) {
  if (!j) return;
  const std::string sp = cr.path("style");
  const std::string name = cr.r.as_string(*j, sp);
  const bool is3d = cr.is3d();
  try {
    if (is3d)
      cr.c.style3d = parse_style3d(name);
    else
      cr.c.style2d = parse_style2d(name);
  } catch (const Error& e) {
    bool other_kind = true;
    try {
      is3d ? void(parse_style2d(name)) : void(parse_style3d(name));
    } catch (const Error&) {
      other_kind = false;
    }
    if (!other_kind) cr.r.fail(sp + ": " + e.what());
    cr.r.fail(sp + " '" + name + "' is a " + (is3d ? "2D" : "3D") + " style; a " + (is3d ? "3D" : "2D") +
              " closeup takes " + (is3d ? style3d_names() : style2d_names()));
  }
}

void read_center(CloseupReading& cr, const Json* j) {
  if (!j) cr.r.fail(cr.path("center_mm") + " is required");
  cr.c.center_mm = cr.r.as_vec<3>(*j, cr.path("center_mm"));
}

// An optional number that must pass `ok`, else fails with "<key> <why>".
template <class Ok>
std::optional<double> checked_number(CloseupReading& cr, const Json* j, const char* key, Ok ok, const char* why) {
  if (!j) return std::nullopt;
  const double v = cr.r.as_number(*j, cr.path(key));
  if (!ok(v)) cr.r.fail(cr.path(key) + " " + why);
  return v;
}

void read_size(CloseupReading& cr, const Json* j) {
  if (auto s = checked_number(cr, j, "size_mm", [](double v) { return v > 0.0; }, "must be > 0")) cr.c.size_mm = *s;
}

void read_importance(CloseupReading& cr, const Json* j) {
  if (auto i = checked_number(cr, j, "importance", [](double v) { return v > 0.0 && v <= 1.0; },
                              "must be in (0, 1]"))
    cr.c.importance = *i;
}

void read_hotspot(CloseupReading& cr, const Json* j) {
  if (!j) return;
  const std::string h = cr.r.as_string(*j, cr.path("hotspot"));
  if (h == "candidate")
    cr.c.hotspot = HotspotReview::Candidate;
  else if (h == "accepted")
    cr.c.hotspot = HotspotReview::Accepted;
  else
    cr.r.fail(cr.path("hotspot") + ": unknown hotspot review '" + h + "' (expected candidate or accepted)");
}

std::string figure_names() {
  std::string s;
  for (size_t i = 0; i < kLabelFigures.size(); ++i)
    s += (i == 0 ? "" : i + 1 == kLabelFigures.size() ? " or " : ", ") + kLabelFigures[i];
  return s;
}

void read_figures(CloseupReading& cr, const Json* f) {
  if (!f) return;
  const std::string fp = cr.path("figures");
  if (!f->is_array()) cr.r.fail(fp + " must be an array of figure names" + got(*f));
  cr.c.figures.emplace();
  for (size_t i = 0; i < f->size(); ++i) {
    const std::string name = cr.r.as_string((*f)[i], at(fp, i));
    if (std::find(kLabelFigures.begin(), kLabelFigures.end(), name) == kLabelFigures.end())
      cr.r.fail(at(fp, i) + ": unknown figure '" + name + "' (expected " + figure_names() + ")");
    cr.c.figures->push_back(name);
  }
}

// 3D keys.
void read_rotation(CloseupReading& cr, const Json* j) {
  if (!j) {
    cr.c.rotation = overview_rotation(cr.scene.overview);
    return;
  }
  const glm::dvec4 q = cr.r.as_vec<4>(*j, cr.path("rotation"));
  const double n = glm::length(q);
  if (!(n > 1e-12)) cr.r.fail(cr.path("rotation") + " must not be the zero quaternion");
  cr.c.rotation = unit(q, n);
}

void read_ghosting(CloseupReading& cr, const Json* j) {
  if (!j) return;
  Object go(cr.r, *j, cr.path("ghosting"));
  Ghosting& g = cr.c.ghosting;
  g.kappa = go.opt_number("kappa");
  if (g.kappa && !(*g.kappa >= 0.0)) cr.r.fail(go.path("kappa") + " must be >= 0");
  g.falloff_mm = go.opt_number("falloff_mm");
  if (g.falloff_mm && !(*g.falloff_mm > 0.0)) cr.r.fail(go.path("falloff_mm") + " must be > 0");
  go.finish();
}

// 2D keys.
void read_normal(CloseupReading& cr, const Json* j) {
  Closeup& c = cr.c;
  const std::optional<glm::dvec3> n = j ? std::optional(cr.r.as_vec<3>(*j, cr.path("normal"))) : std::nullopt;
  if (c.alignment == Alignment::Oblique) {
    if (!n) cr.r.fail(cr.path("normal") + " is required for an oblique closeup");
    const double len = glm::length(*n);
    if (!(len > 1e-12)) cr.r.fail(cr.path("normal") + " must not be zero");
    c.normal = unit(*n, len);
    return;
  }
  c.normal = alignment_normal(c.alignment);
  // A given normal may only restate the derived one.
  if (n && !(glm::length(*n) > 1e-12 && glm::length(*n / glm::length(*n) - c.normal) < 1e-9))
    cr.r.fail(cr.path("normal") + " must be (" + std::to_string(int(c.normal.x)) + "," +
              std::to_string(int(c.normal.y)) + "," + std::to_string(int(c.normal.z)) + ") for " +
              (c.alignment == Alignment::Axial ? "an " : "a ") + alignment_name(c.alignment) +
              " closeup; use alignment 'oblique' for another normal");
}

// "slab": "mip" | "mean" folds into the style (slice + slab mip = style mip).
void read_slab(CloseupReading& cr, const Json* slab) {
  if (!slab) return;
  const std::string sp = cr.path("slab");
  const std::string s = cr.r.as_string(*slab, sp);
  Style2D mode;
  if (s == "mip")
    mode = Style2D::Mip;
  else if (s == "mean")
    mode = Style2D::Mean;
  else
    cr.r.fail(sp + ": unknown slab '" + s + "' (expected mip or mean)");
  if (cr.c.style2d == Style2D::Slice)
    cr.c.style2d = mode;
  else if (cr.c.style2d != mode)
    cr.r.fail(sp + " '" + s + "' does not fit style '" + style2d_name(cr.c.style2d) +
              "' (a slab applies to style 'slice')");
}

void read_size_px(CloseupReading& cr, const Json* j) {
  if (!j) return;
  const glm::dvec2 sz = cr.r.as_vec<2>(*j, cr.path("size_px"));
  if (!(sz.x > 0.0 && sz.y > 0.0)) cr.r.fail(cr.path("size_px") + " must be > 0 in both axes");
  cr.c.size_px = sz;
}

// Display: per volume of the closeup, its own window, lut, tf, shading, iso.
DisplayOverride read_display_volume(CloseupReading& cr, const Object& dobj, const Json& vj, const std::string& name) {
  const Reader& r = cr.r;
  Object vo(r, vj, dobj.path(name));
  DisplayOverride ov;
  const Modality m = find_volume(cr.scene, name)->modality;
  if (const Json* w = vo.get("window")) read_window(r, *w, vo.path("window"), m, ov.window, ov.window_preset);
  ov.lut = vo.opt_name("lut", parse_lut);
  if (const Json* tf = vo.get("tf")) ov.tf = read_tf(r, *tf, vo.path("tf"));
  if (const Json* sh = vo.get("shading")) ov.shading = read_shading(r, *sh, vo.path("shading"));
  if (const Json* iso = vo.get("iso")) {
    if (!cr.is3d()) r.fail(vo.path("iso") + " applies to 3D closeups only");
    if (name != cr.c.volumes.front()) r.fail(vo.path("iso") + " applies to the closeup's first volume only");
    if (cr.c.iso_value) r.fail(vo.path("iso") + " and " + cr.path("iso_value") + " are the same value: give one");
    cr.c.iso_value = r.as_number(*iso, vo.path("iso"));
  }
  vo.finish();
  return ov;
}

void read_display(CloseupReading& cr, const Json* d) {
  if (!d) return;
  Object dobj(cr.r, *d, cr.path("display"));
  for (const std::string& name : cr.c.volumes)
    if (const Json* vj = dobj.get(name)) cr.c.display[name] = read_display_volume(cr, dobj, *vj, name);
  // A key that names no volume of this closeup is an error, not an
  // unknown key: the edit it holds would be lost.
  for (auto it = d->begin(); it != d->end(); ++it)
    if (std::find(cr.c.volumes.begin(), cr.c.volumes.end(), it.key()) == cr.c.volumes.end())
      cr.r.fail(dobj.path(it.key()) + ": the closeup shows no volume named '" + it.key() + "'");
}

Json display_json(const Closeup& c) {
  Json display = Json::object();
  for (const auto& [name, d] : c.display) {
    if (d.empty()) continue;
    Json dj = Json::object();
    if (Json w = window_json(d.window, d.window_preset); !w.is_null()) dj["window"] = w;
    if (d.lut) dj["lut"] = lut_name(*d.lut);
    if (!d.tf.empty()) dj["tf"] = tf_json(d.tf);
    if (!d.shading.empty()) dj["shading"] = shading_json(d.shading);
    display[name] = dj;
  }
  return display.empty() ? Json() : display;
}

template <class T>
Json opt_json(const std::optional<T>& v) {
  return v ? Json(*v) : Json();
}

Json ghosting_json(const Closeup& c) {
  Json g = Json::object();
  if (c.ghosting.kappa) g["kappa"] = *c.ghosting.kappa;
  if (c.ghosting.falloff_mm) g["falloff_mm"] = *c.ghosting.falloff_mm;
  return g.empty() ? Json() : g;
}

// The closeup keys in the order they are read and written (the order of the
// format in session.h). "kind" is read before the table, as it decides the
// scope of the others.
const CloseupKey kCloseupKeys[] = {
    {"kind", KeyScope::Common, nullptr, [](const Closeup& c) { return Json(closeup_kind_name(c.kind)); }},
    {"volumes", KeyScope::Common, read_volumes, [](const Closeup& c) { return Json(c.volumes); }},
    {"style", KeyScope::Common, read_style,
     [](const Closeup& c) {
       return Json(c.kind == CloseupKind::Volume3D ? style3d_name(c.style3d) : style2d_name(c.style2d));
     }},
    {"center_mm", KeyScope::Common, read_center, [](const Closeup& c) { return vec_json(c.center_mm); }},
    {"size_mm", KeyScope::Common, read_size, [](const Closeup& c) { return Json(c.size_mm); }},
    {"rotation", KeyScope::Only3D, read_rotation, [](const Closeup& c) { return vec_json(c.rotation); }},
    {"iso_value", KeyScope::Only3D,
     [](CloseupReading& cr, const Json* j) {
       if (j) cr.c.iso_value = cr.r.as_number(*j, cr.path("iso_value"));
     },
     [](const Closeup& c) { return opt_json(c.iso_value); }},
    {"ghosting", KeyScope::Only3D, read_ghosting, ghosting_json},
    {"alignment", KeyScope::Only2D,
     [](CloseupReading& cr, const Json* j) {
       if (j) cr.c.alignment = cr.r.as_name(*j, cr.path("alignment"), parse_alignment);
     },
     [](const Closeup& c) { return Json(alignment_name(c.alignment)); }},
    {"normal", KeyScope::Only2D, read_normal,
     [](const Closeup& c) { return c.alignment == Alignment::Oblique ? vec_json(c.normal) : Json(); }},
    {"thickness_mm", KeyScope::Only2D,
     [](CloseupReading& cr, const Json* j) {
       if (auto t = checked_number(cr, j, "thickness_mm", [](double v) { return v >= 0.0; }, "must be >= 0"))
         cr.c.thickness_mm = *t;
     },
     [](const Closeup& c) { return Json(c.thickness_mm); }},
    {"slab", KeyScope::Only2D, read_slab, nullptr},
    {"importance", KeyScope::Common, read_importance, [](const Closeup& c) { return Json(c.importance); }},
    {"center_px", KeyScope::Common,
     [](CloseupReading& cr, const Json* j) {
       if (j) cr.c.center_px = cr.r.as_vec<2>(*j, cr.path("center_px"));
     },
     [](const Closeup& c) { return c.center_px ? vec_json(*c.center_px) : Json(); }},
    {"radius_px", KeyScope::Only3D,
     [](CloseupReading& cr, const Json* j) {
       cr.c.radius_px = checked_number(cr, j, "radius_px", [](double v) { return v > 0.0; }, "must be > 0");
     },
     [](const Closeup& c) { return opt_json(c.radius_px); }},
    {"size_px", KeyScope::Only2D, read_size_px,
     [](const Closeup& c) { return c.size_px ? vec_json(*c.size_px) : Json(); }},
    {"squeeze", KeyScope::Common,
     [](CloseupReading& cr, const Json* j) {
       if (auto q = checked_number(cr, j, "squeeze", [](double v) { return v > 0.0 && v <= 1.0; },
                                   "must be in (0, 1]"))
         cr.c.squeeze = *q;
     },
     [](const Closeup& c) { return c.squeeze < 1.0 ? Json(c.squeeze) : Json(); }},
    {"pinned", KeyScope::Common,
     [](CloseupReading& cr, const Json* j) {
       if (j) cr.c.pinned = cr.r.as_bool(*j, cr.path("pinned"));
     },
     [](const Closeup& c) { return Json(c.pinned); }},
    {"annotation", KeyScope::Common,
     [](CloseupReading& cr, const Json* j) {
       if (j) cr.c.annotation = cr.r.as_string(*j, cr.path("annotation"));
     },
     [](const Closeup& c) { return c.annotation.empty() ? Json() : Json(c.annotation); }},
    {"hotspot", KeyScope::Common, read_hotspot,
     [](const Closeup& c) {
       return c.hotspot == HotspotReview::None       ? Json()
              : c.hotspot == HotspotReview::Accepted ? Json("accepted")
                                                     : Json("candidate");
     }},
    {"display", KeyScope::Common, read_display, display_json},
    {"figures", KeyScope::Common, read_figures, [](const Closeup& c) { return c.figures ? Json(*c.figures) : Json(); }},
    {"lesion", KeyScope::Common,
     [](CloseupReading& cr, const Json* j) {
       if (j) cr.c.lesion = cr.r.as_string(*j, cr.path("lesion"));
     },
     [](const Closeup& c) { return c.lesion.empty() ? Json() : Json(c.lesion); }},
};

bool in_scope(KeyScope s, bool is3d) { return s == KeyScope::Common || (s == KeyScope::Only3D) == is3d; }

Closeup read_closeup(const Reader& r, const Json& j, const std::string& where, const Scene& scene) {
  Object o(r, j, where);
  Closeup c;
  c.kind = r.as_name(o.need("kind"), o.path("kind"), parse_closeup_kind);
  CloseupReading cr{r, o, c, scene};
  const bool is3d = cr.is3d();
  for (const CloseupKey& k : kCloseupKeys)
    if (!in_scope(k.scope, is3d) && o.has(k.key))
      r.fail(o.path(k.key) + " applies to " + (is3d ? "2D" : "3D") + " closeups only");
  for (const CloseupKey& k : kCloseupKeys)
    if (k.read && in_scope(k.scope, is3d)) k.read(cr, o.get(k.key));
  check_style_volumes(r, o, c, scene);
  o.finish();
  return c;
}

Json closeup_json(const Closeup& c) {
  Json j;
  for (const CloseupKey& k : kCloseupKeys)
    if (k.write && in_scope(k.scope, c.kind == CloseupKind::Volume3D))
      if (Json v = k.write(c); !v.is_null()) j[k.key] = std::move(v);
  return j;
}

void read_layout(const Reader& r, const Json& j, LayoutConstants& l) {
  Object o(r, j, "layout");
  for (auto [key, field] : {std::pair{"c_c", &l.c_c}, std::pair{"c_d", &l.c_d}, std::pair{"c_a", &l.c_a}})
    if (auto v = o.opt_number(key)) {
      if (*v < 0.0) r.fail(o.path(key) + " must be >= 0");
      *field = *v;
    }
  for (auto [key, field] : {std::pair{"min_size", &l.min_size_frac}, std::pair{"max_size", &l.max_size_frac}})
    if (auto v = o.opt_number(key)) {
      if (!(*v > 0.0 && *v <= 1.0)) r.fail(o.path(key) + " must be in (0, 1] (a fraction of the image size)");
      *field = *v;
    }
  if (l.min_size_frac > l.max_size_frac) r.fail("layout.min_size must be <= layout.max_size");
  o.finish();
}

std::string path_for_file(const VolumeStyle& v, const std::string& base_dir) {
  const fs::path p = (v.resolved_path.empty() ? fs::absolute(v.path) : fs::path(v.resolved_path)).lexically_normal();
  if (base_dir.empty()) return p.string();
  fs::path base = absolute_dir(base_dir);
  if (!base.has_filename()) base = base.parent_path();  // "/a/b/" -> "/a/b"
  const fs::path rel = p.lexically_relative(base);
  if (rel.empty() || *rel.begin() == "..") return p.string();
  return rel.generic_string();
}

// Pretty-prints with two-space indents but keeps arrays of plain values on
// one line: [x, y, z] and TF points read as rows.
void write_pretty(std::string& out, const Json& j, int indent) {
  auto dump = [](const Json& v) { return v.dump(-1, ' ', false, Json::error_handler_t::replace); };
  const bool flat = j.is_array() && std::all_of(j.begin(), j.end(), [](const Json& e) { return e.is_primitive(); });
  if (!j.is_structured()) {
    out += dump(j);
  } else if (j.empty()) {
    out += j.is_object() ? "{}" : "[]";
  } else if (flat) {
    out += "[";
    for (size_t i = 0; i < j.size(); ++i) out += (i ? ", " : "") + dump(j[i]);
    out += "]";
  } else {
    out += j.is_object() ? "{\n" : "[\n";
    size_t i = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++i) {
      out.append(size_t(indent + 2), ' ');
      if (j.is_object()) out += dump(Json(it.key())) + ": ";
      write_pretty(out, *it, indent + 2);
      out += i + 1 < j.size() ? ",\n" : "\n";
    }
    out.append(size_t(indent), ' ');
    out += j.is_object() ? "}" : "]";
  }
}


// A file path as the session writes it (path_for_file).
std::string file_json(const std::string& given, const std::string& resolved, const std::string& base_dir) {
  VolumeStyle t;
  t.path = given;
  t.resolved_path = resolved;
  return path_for_file(t, base_dir);
}

// The volumes of time point `tp` (all of them in a scene of one study); a
// volume's transform is written only where it is not its time point's.
Json volumes_json(const Scene& scene, const std::string& base_dir, size_t tp, const TimePoint* timepoint) {
  Json vols = Json::array();
  for (const VolumeStyle& v : scene.volumes) {
    if (timepoint && v.timepoint != tp) continue;
    Json j;
    j["name"] = v.name;
    j["path"] = path_for_file(v, base_dir);
    j["modality"] = modality_name(v.modality);
    const bool inherited = timepoint && !timepoint->transform.empty() && v.transform == timepoint->transform;
    if (!v.transform.empty() && !inherited) j["transform"] = file_json(v.transform, v.resolved_transform, base_dir);
    if (Json w = window_json(v.window, v.window_preset); !w.is_null()) j["window"] = w;
    if (v.lut) j["lut"] = lut_name(*v.lut);
    if (v.fused_lut) j["fused_lut"] = lut_name(*v.fused_lut);
    if (!v.tf.empty()) j["tf"] = tf_json(v.tf);
    if (!v.shading.empty()) j["shading"] = shading_json(v.shading);
    vols.push_back(j);
  }
  return vols;
}

// ---- the response ------------------------------------------------------------

// "response": {units, patient, hottest_change_pct, lesions: [{lesion, status,
// category, baseline {present, suvmax, suvpeak, mtv_ml, tlg}, follow_up {...},
// suvmax_change_pct, suvpeak_change_pct, mtv_change_pct, tlg_change_pct}]};
// a change is null where the baseline figure is 0.
const std::pair<const char*, double LesionFigures::*> kFigureKeys[] = {
    {"suvmax", &LesionFigures::suvmax}, {"suvpeak", &LesionFigures::suvpeak},
    {"mtv_ml", &LesionFigures::mtv_ml}, {"tlg", &LesionFigures::tlg}};
const std::pair<const char*, std::optional<double> LesionChange::*> kChangeKeys[] = {
    {"suvmax_change_pct", &LesionChange::suvmax_change_pct}, {"suvpeak_change_pct", &LesionChange::suvpeak_change_pct},
    {"mtv_change_pct", &LesionChange::mtv_change_pct}, {"tlg_change_pct", &LesionChange::tlg_change_pct}};

Json figures_json(const LesionFigures& f) {
  Json j;
  j["present"] = f.present;
  for (const auto& [key, field] : kFigureKeys) j[key] = f.*field;
  return j;
}

Json response_json(const ResponseSummary& rs) {
  Json j;
  j["units"] = rs.units;
  j["patient"] = rs.patient;
  j["hottest_change_pct"] = rs.hottest_change_pct ? Json(*rs.hottest_change_pct) : Json();
  Json ls = Json::array();
  for (const LesionChange& l : rs.lesions) {
    Json lj;
    lj["lesion"] = l.lesion;
    lj["status"] = l.status;
    lj["category"] = l.category;
    lj["baseline"] = figures_json(l.baseline);
    lj["follow_up"] = figures_json(l.follow_up);
    for (const auto& [key, field] : kChangeKeys) lj[key] = (l.*field) ? Json(*(l.*field)) : Json();
    ls.push_back(lj);
  }
  j["lesions"] = ls;
  return j;
}

std::optional<double> opt_change(const Reader& r, Object& o, const char* key) {
  const Json* j = o.get(key);
  if (!j || j->is_null()) return std::nullopt;
  return r.as_number(*j, o.path(key));
}

LesionFigures read_figures_at(const Reader& r, const Json& j, const std::string& path) {
  Object o(r, j, path);
  LesionFigures f;
  if (auto p = o.opt_bool("present")) f.present = *p;
  for (const auto& [key, field] : kFigureKeys)
    if (auto v = o.opt_number(key)) f.*field = *v;
  o.finish();
  return f;
}

void read_response(const Reader& r, const Json& j, ResponseSummary& rs) {
  Object o(r, j, "response");
  rs.units = o.opt_string("units").value_or("");
  rs.patient = o.opt_string("patient").value_or("");
  rs.hottest_change_pct = opt_change(r, o, "hottest_change_pct");
  if (const Json* ls = o.get("lesions")) {
    if (!ls->is_array()) r.fail(o.path("lesions") + " must be an array" + got(*ls));
    for (size_t i = 0; i < ls->size(); ++i) {
      Object lo(r, (*ls)[i], at(o.path("lesions"), i));
      LesionChange l;
      l.lesion = lo.req_string("lesion");
      if (std::any_of(rs.lesions.begin(), rs.lesions.end(), [&](const LesionChange& x) { return x.lesion == l.lesion; }))
        r.fail(lo.path("lesion") + ": '" + l.lesion + "' is listed twice");
      l.status = lo.opt_string("status").value_or("matched");
      if (l.status != "matched" && l.status != "new" && l.status != "gone")
        r.fail(lo.path("status") + ": unknown lesion status '" + l.status + "' (expected matched, new or gone)");
      l.category = lo.opt_string("category").value_or("");
      if (const Json* b = lo.get("baseline")) l.baseline = read_figures_at(r, *b, lo.path("baseline"));
      if (const Json* f = lo.get("follow_up")) l.follow_up = read_figures_at(r, *f, lo.path("follow_up"));
      for (const auto& [key, field] : kChangeKeys) l.*field = opt_change(r, lo, key);
      lo.finish();
      rs.lesions.push_back(l);
    }
  }
  o.finish();
}

}  // namespace

Scene parse_session(const std::string& json_text, const std::string& base_dir, const std::string& source_name,
                    bool check_files) {
  const Reader r(source_name);
  const Json root = parse_json(json_text, r, source_name);
  Object top(r, root, "");

  // The version first: a newer file should fail on its version, not on the
  // keys it added.
  const Json& version = top.need("closeup_session");
  if (!version.is_number_integer()) r.fail("closeup_session must be an integer" + got(version));
  if (version.get<long long>() != 1 && version.get<long long>() != kSessionVersion)
    r.fail("unsupported session version " + version.dump());

  Scene scene;
  const fs::path base = absolute_dir(base_dir);
  if (version.get<long long>() == 1) {
    if (top.has("timepoints")) r.fail("timepoints needs \"closeup_session\": 2");
    read_volume_list(r, top.need("volumes"), "volumes", base, check_files, scene);
  } else {
    if (top.has("volumes")) r.fail("volumes: a version-2 session lists its volumes in timepoints[].volumes");
    read_timepoints(r, top.need("timepoints"), base, check_files, scene);
  }

  if (const Json* img = top.get("image")) {
    Object o(r, *img, "image");
    for (auto [key, field] : {std::pair{"width", &scene.image.width}, std::pair{"height", &scene.image.height}})
      if (const Json* v = o.get(key)) {
        const long long n = r.as_integer(*v, o.path(key));
        if (n < 1 || n > kMaxImageSide)
          r.fail(o.path(key) + " must be in [1, " + std::to_string(kMaxImageSide) + "] pixels");
        *field = int(n);
      }
    o.finish();
  }

  scene.overview.reference = scene.volumes.front().name;
  if (const Json* ov = top.get("overview")) read_overview(r, *ov, scene);

  if (const Json* cs = top.get("closeups")) {
    if (!cs->is_array()) r.fail("closeups must be an array" + got(*cs));
    if (cs->size() > kMaxCloseups)
      r.fail("closeups: " + std::to_string(cs->size()) + " closeups, more than the limit of " +
             std::to_string(kMaxCloseups));
    const double pixels = double(scene.image.width) * double(scene.image.height);
    if (pixels * double(cs->size()) > kMaxPixelCloseups)
      r.fail("closeups: " + std::to_string(cs->size()) + " closeups in a " + std::to_string(scene.image.width) + "x" +
             std::to_string(scene.image.height) + " image, more than the limit of " +
             std::to_string(size_t(kMaxPixelCloseups / pixels)) + " at that size (image pixels x closeups <= 2^28)");
    for (size_t i = 0; i < cs->size(); ++i) scene.closeups.push_back(read_closeup(r, (*cs)[i], at("closeups", i), scene));
  }

  if (const Json* l = top.get("layout")) read_layout(r, *l, scene.layout);
  if (const Json* rs = top.get("response")) read_response(r, *rs, scene.response);
  if (auto suv = top.opt_string("suv")) {
    try {
      scene.suv = suv_choice_name(parse_suv_choice(*suv, "suv"));
    } catch (const Error& e) {
      r.fail(e.what());
    }
  }
  top.finish();
  return scene;
}

Scene load_session(const std::string& path) {
  const std::string text = read_file(path, kMaxSessionBytes, "session file");
  return parse_session(text, fs::absolute(path).parent_path().string(), path, true);
}

std::string session_to_json(const Scene& scene, const std::string& base_dir) {
  Json root;
  if (scene.timepoints.empty()) {
    root["closeup_session"] = 1;
    root["volumes"] = volumes_json(scene, base_dir, 0, nullptr);
  } else {
    root["closeup_session"] = kSessionVersion;
    Json tps = Json::array();
    for (size_t i = 0; i < scene.timepoints.size(); ++i) {
      const TimePoint& tp = scene.timepoints[i];
      Json j;
      j["name"] = tp.name;
      if (!tp.transform.empty()) j["transform"] = file_json(tp.transform, tp.resolved_transform, base_dir);
      j["volumes"] = volumes_json(scene, base_dir, i, &tp);
      tps.push_back(j);
    }
    root["timepoints"] = tps;
  }

  root["image"] = {{"width", scene.image.width}, {"height", scene.image.height}};

  const OverviewSettings& o = scene.overview;
  Json ov;
  ov["reference"] = o.reference;
  ov["view"] = view_name(o.view);
  ov["azimuth"] = o.azimuth_deg;
  ov["elevation"] = o.elevation_deg;
  if (o.fov_mm) ov["fov_mm"] = *o.fov_mm;
  if (o.center_mm) ov["center_mm"] = vec_json(*o.center_mm);
  ov["step"] = o.step;
  if (o.lut) ov["lut"] = lut_name(*o.lut);
  if (Json w = window_json(o.window, o.window_preset); !w.is_null()) ov["window"] = w;
  ov["perspective"] = o.perspective;
  ov["mip"] = mip_mode_name(o.mip);
  root["overview"] = ov;
  if (scene.suv != "bw") root["suv"] = scene.suv;

  Json cs = Json::array();
  for (const Closeup& c : scene.closeups) cs.push_back(closeup_json(c));
  root["closeups"] = cs;
  if (!scene.response.empty()) root["response"] = response_json(scene.response);

  const LayoutConstants& l = scene.layout;
  root["layout"] = {{"c_c", l.c_c}, {"c_d", l.c_d}, {"c_a", l.c_a},
                    {"min_size", l.min_size_frac}, {"max_size", l.max_size_frac}};

  std::string out;
  write_pretty(out, root, 0);
  out += "\n";
  return out;
}

void save_session(const Scene& scene, const std::string& path) {
  const fs::path target = fs::absolute(path);
  write_file_atomic(path, session_to_json(scene, target.parent_path().string()));
}

}  // namespace closeup
