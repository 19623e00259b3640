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
  s.ambient = non_negative("ambient");
  s.diffuse = non_negative("diffuse");
  s.specular = non_negative("specular");
  s.shininess = non_negative("shininess");
  s.gradient_scale = non_negative("gradient_scale");
  o.finish();
  return s;
}

Json shading_json(const Shading& s) {
  Json j = Json::object();
  if (s.on) j["on"] = *s.on;
  if (s.ambient) j["ambient"] = *s.ambient;
  if (s.diffuse) j["diffuse"] = *s.diffuse;
  if (s.specular) j["specular"] = *s.specular;
  if (s.shininess) j["shininess"] = *s.shininess;
  if (s.gradient_scale) j["gradient_scale"] = *s.gradient_scale;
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
  if (auto t = o.opt_string("transform")) {
    if (t->empty() || t->find('\0') != std::string::npos) r.fail(o.path("transform") + " must be a file path");
    v.transform = *t;
    const fs::path tg(*t);
    v.resolved_transform = (tg.is_absolute() ? tg : base / tg).lexically_normal().string();
    std::error_code ec;
    if (check_files && !fs::exists(v.resolved_transform, ec))
      r.fail(o.path("transform") + ": no such file " + v.resolved_transform);
  }
  if (const Json* w = o.get("window")) read_window(r, *w, o.path("window"), v.modality, v.window, v.window_preset);
  v.lut = o.opt_name("lut", parse_lut);
  v.fused_lut = o.opt_name("fused_lut", parse_lut);
  if (const Json* tf = o.get("tf")) v.tf = read_tf(r, *tf, o.path("tf"));
  if (const Json* sh = o.get("shading")) v.shading = read_shading(r, *sh, o.path("shading"));
  o.finish();
  fill_style_defaults(v);
  return v;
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

template <class E, class Name>
std::string name_list(int count, Name name) {
  std::string s;
  for (int i = 0; i < count; ++i) {
    if (i) s += i + 1 == count ? " or " : ", ";
    s += name(E(i));
  }
  return s;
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

Closeup read_closeup(const Reader& r, const Json& j, const std::string& where, const Scene& scene) {
  Object o(r, j, where);
  Closeup c;
  c.kind = r.as_name(o.need("kind"), o.path("kind"), parse_closeup_kind);
  const bool is3d = c.kind == CloseupKind::Volume3D;

  const Json& vols = o.need("volumes");
  const std::string vp = o.path("volumes");
  if (!vols.is_array()) r.fail(vp + " must be an array of volume names" + got(vols));
  if (vols.empty()) r.fail(vp + " must name at least one volume");
  for (size_t i = 0; i < vols.size(); ++i) {
    const std::string name = r.as_string(vols[i], at(vp, i));
    if (!find_volume(scene, name)) r.fail(at(vp, i) + ": no volume named '" + name + "'");
    if (std::find(c.volumes.begin(), c.volumes.end(), name) != c.volumes.end())
      r.fail(at(vp, i) + ": '" + name + "' is listed twice");
    c.volumes.push_back(name);
  }

  // Keys of the other kind are errors rather than unknown keys: they mean
  // the kind or the key is wrong, and ignoring them would lose an edit.
  static const std::vector<std::string> kOnly2D = {"alignment", "normal", "thickness_mm", "slab", "size_px"};
  static const std::vector<std::string> kOnly3D = {"rotation", "iso_value", "radius_px", "ghosting"};
  for (const std::string& key : is3d ? kOnly2D : kOnly3D)
    if (o.has(key)) r.fail(o.path(key) + " applies to " + (is3d ? "2D" : "3D") + " closeups only");

  if (const Json* s = o.get("style")) {
    const std::string sp = o.path("style");
    const std::string name = r.as_string(*s, sp);
    try {
      if (is3d)
        c.style3d = parse_style3d(name);
      else
        c.style2d = parse_style2d(name);
    } catch (const Error& e) {
      bool other_kind = true;
      try {
        is3d ? void(parse_style2d(name)) : void(parse_style3d(name));
      } catch (const Error&) {
        other_kind = false;
      }
      if (!other_kind) r.fail(sp + ": " + e.what());
      r.fail(sp + " '" + name + "' is a " + (is3d ? "2D" : "3D") + " style; a " + (is3d ? "3D" : "2D") +
             " closeup takes " +
             (is3d ? name_list<Style3D>(6, style3d_name) : name_list<Style2D>(4, style2d_name)));
    }
  }

  c.center_mm = r.as_vec<3>(o.need("center_mm"), o.path("center_mm"));
  if (auto s = o.opt_number("size_mm")) {
    if (!(*s > 0.0)) r.fail(o.path("size_mm") + " must be > 0");
    c.size_mm = *s;
  }
  if (auto i = o.opt_number("importance")) {
    if (!(*i > 0.0 && *i <= 1.0)) r.fail(o.path("importance") + " must be in (0, 1]");
    c.importance = *i;
  }
  c.center_px = o.opt_vec<2>("center_px");
  if (auto p = o.opt_bool("pinned")) c.pinned = *p;
  if (auto a = o.opt_string("annotation")) c.annotation = *a;
  if (auto h = o.opt_string("hotspot")) {
    if (*h == "candidate") c.hotspot = HotspotReview::Candidate;
    else if (*h == "accepted") c.hotspot = HotspotReview::Accepted;
    else r.fail(o.path("hotspot") + ": unknown hotspot review '" + *h + "' (expected candidate or accepted)");
  }
  if (const Json* f = o.get("figures")) {
    const std::string fp = o.path("figures");
    if (!f->is_array()) r.fail(fp + " must be an array of figure names" + got(*f));
    c.figures.emplace();
    for (size_t i = 0; i < f->size(); ++i) {
      const std::string name = r.as_string((*f)[i], at(fp, i));
      if (std::find(kLabelFigures.begin(), kLabelFigures.end(), name) == kLabelFigures.end())
        r.fail(at(fp, i) + ": unknown figure '" + name + "' (expected suvmax, suvpeak, suvmean, mtv, tlg or domain_suvmax)");
      c.figures->push_back(name);
    }
  }

  if (is3d) {
    if (auto q = o.opt_vec<4>("rotation")) {
      const double n = glm::length(*q);
      if (!(n > 1e-12)) r.fail(o.path("rotation") + " must not be the zero quaternion");
      c.rotation = unit(*q, n);
    } else {
      c.rotation = overview_rotation(scene.overview);
    }
    c.iso_value = o.opt_number("iso_value");
    if (const Json* g = o.get("ghosting")) {
      Object go(r, *g, o.path("ghosting"));
      c.ghosting.kappa = go.opt_number("kappa");
      if (c.ghosting.kappa && !(*c.ghosting.kappa >= 0.0)) r.fail(go.path("kappa") + " must be >= 0");
      c.ghosting.falloff_mm = go.opt_number("falloff_mm");
      if (c.ghosting.falloff_mm && !(*c.ghosting.falloff_mm > 0.0)) r.fail(go.path("falloff_mm") + " must be > 0");
      go.finish();
    }
    if (auto rad = o.opt_number("radius_px")) {
      if (!(*rad > 0.0)) r.fail(o.path("radius_px") + " must be > 0");
      c.radius_px = *rad;
    }
  } else {
    if (auto a = o.opt_name("alignment", parse_alignment)) c.alignment = *a;
    const auto n = o.opt_vec<3>("normal");
    if (c.alignment == Alignment::Oblique) {
      if (!n) r.fail(o.path("normal") + " is required for an oblique closeup");
      const double len = glm::length(*n);
      if (!(len > 1e-12)) r.fail(o.path("normal") + " must not be zero");
      c.normal = unit(*n, len);
    } else {
      c.normal = alignment_normal(c.alignment);
      // A given normal may only restate the derived one.
      if (n && !(glm::length(*n) > 1e-12 && glm::length(*n / glm::length(*n) - c.normal) < 1e-9))
        r.fail(o.path("normal") + " must be (" + std::to_string(int(c.normal.x)) + "," +
               std::to_string(int(c.normal.y)) + "," + std::to_string(int(c.normal.z)) + ") for " +
               (c.alignment == Alignment::Axial ? "an " : "a ") + alignment_name(c.alignment) +
               " closeup; use alignment 'oblique' for another normal");
    }
    if (auto t = o.opt_number("thickness_mm")) {
      if (!(*t >= 0.0)) r.fail(o.path("thickness_mm") + " must be >= 0");
      c.thickness_mm = *t;
    }
    if (const Json* slab = o.get("slab")) {
      const std::string sp = o.path("slab");
      const std::string s = r.as_string(*slab, sp);
      Style2D mode;
      if (s == "mip")
        mode = Style2D::Mip;
      else if (s == "mean")
        mode = Style2D::Mean;
      else
        r.fail(sp + ": unknown slab '" + s + "' (expected mip or mean)");
      if (c.style2d == Style2D::Slice)
        c.style2d = mode;
      else if (c.style2d != mode)
        r.fail(sp + " '" + s + "' does not fit style '" + style2d_name(c.style2d) +
               "' (a slab applies to style 'slice')");
    }
    if (auto sz = o.opt_vec<2>("size_px")) {
      if (!(sz->x > 0.0 && sz->y > 0.0)) r.fail(o.path("size_px") + " must be > 0 in both axes");
      c.size_px = *sz;
    }
  }
  if (const Json* d = o.get("display")) {
    Object dobj(r, *d, o.path("display"));
    for (const std::string& name : c.volumes) {
      const Json* vj = dobj.get(name);
      if (!vj) continue;
      Object vo(r, *vj, dobj.path(name));
      DisplayOverride ov;
      const Modality m = find_volume(scene, name)->modality;
      if (const Json* w = vo.get("window")) read_window(r, *w, vo.path("window"), m, ov.window, ov.window_preset);
      ov.lut = vo.opt_name("lut", parse_lut);
      if (const Json* tf = vo.get("tf")) ov.tf = read_tf(r, *tf, vo.path("tf"));
      if (const Json* sh = vo.get("shading")) ov.shading = read_shading(r, *sh, vo.path("shading"));
      if (const Json* iso = vo.get("iso")) {
        if (!is3d) r.fail(vo.path("iso") + " applies to 3D closeups only");
        if (name != c.volumes.front()) r.fail(vo.path("iso") + " applies to the closeup's first volume only");
        if (c.iso_value) r.fail(vo.path("iso") + " and " + o.path("iso_value") + " are the same value: give one");
        c.iso_value = r.as_number(*iso, vo.path("iso"));
      }
      vo.finish();
      c.display[name] = ov;
    }
    // A key that names no volume of this closeup is an error, not an
    // unknown key: the edit it holds would be lost.
    for (auto it = d->begin(); it != d->end(); ++it)
      if (std::find(c.volumes.begin(), c.volumes.end(), it.key()) == c.volumes.end())
        r.fail(dobj.path(it.key()) + ": the closeup shows no volume named '" + it.key() + "'");
  }
  check_style_volumes(r, o, c, scene);
  o.finish();
  return c;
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
  if (version.get<long long>() != kSessionVersion)
    r.fail("unsupported session version " + version.dump());

  Scene scene;
  const fs::path base = absolute_dir(base_dir);
  const Json& vols = top.need("volumes");
  if (!vols.is_array()) r.fail("volumes must be an array" + got(vols));
  if (vols.empty()) r.fail("volumes must list at least one volume");
  for (size_t i = 0; i < vols.size(); ++i) {
    VolumeStyle v = read_volume(r, vols[i], at("volumes", i), base, check_files);
    for (size_t k = 0; k < scene.volumes.size(); ++k)
      if (scene.volumes[k].name == v.name)
        r.fail(at("volumes", i) + ".name: '" + v.name + "' is already used by " + at("volumes", k));
    scene.volumes.push_back(std::move(v));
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
  root["closeup_session"] = kSessionVersion;

  Json vols = Json::array();
  for (const VolumeStyle& v : scene.volumes) {
    Json j;
    j["name"] = v.name;
    j["path"] = path_for_file(v, base_dir);
    j["modality"] = modality_name(v.modality);
    if (!v.transform.empty()) {
      VolumeStyle t;
      t.path = v.transform;
      t.resolved_path = v.resolved_transform;
      j["transform"] = path_for_file(t, base_dir);
    }
    if (Json w = window_json(v.window, v.window_preset); !w.is_null()) j["window"] = w;
    if (v.lut) j["lut"] = lut_name(*v.lut);
    if (v.fused_lut) j["fused_lut"] = lut_name(*v.fused_lut);
    if (!v.tf.empty()) j["tf"] = tf_json(v.tf);
    if (!v.shading.empty()) j["shading"] = shading_json(v.shading);
    vols.push_back(j);
  }
  root["volumes"] = vols;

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
  for (const Closeup& c : scene.closeups) {
    const bool is3d = c.kind == CloseupKind::Volume3D;
    Json j;
    j["kind"] = closeup_kind_name(c.kind);
    j["volumes"] = c.volumes;
    j["style"] = is3d ? style3d_name(c.style3d) : style2d_name(c.style2d);
    j["center_mm"] = vec_json(c.center_mm);
    j["size_mm"] = c.size_mm;
    if (is3d) {
      j["rotation"] = vec_json(c.rotation);
      if (c.iso_value) j["iso_value"] = *c.iso_value;
      Json g = Json::object();
      if (c.ghosting.kappa) g["kappa"] = *c.ghosting.kappa;
      if (c.ghosting.falloff_mm) g["falloff_mm"] = *c.ghosting.falloff_mm;
      if (!g.empty()) j["ghosting"] = g;
    } else {
      j["alignment"] = alignment_name(c.alignment);
      if (c.alignment == Alignment::Oblique) j["normal"] = vec_json(c.normal);
      j["thickness_mm"] = c.thickness_mm;
    }
    j["importance"] = c.importance;
    if (c.center_px) j["center_px"] = vec_json(*c.center_px);
    if (is3d && c.radius_px) j["radius_px"] = *c.radius_px;
    if (!is3d && c.size_px) j["size_px"] = vec_json(*c.size_px);
    j["pinned"] = c.pinned;
    if (!c.annotation.empty()) j["annotation"] = c.annotation;
    if (c.hotspot != HotspotReview::None) j["hotspot"] = c.hotspot == HotspotReview::Accepted ? "accepted" : "candidate";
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
    if (!display.empty()) j["display"] = display;
    if (c.figures) j["figures"] = *c.figures;
    cs.push_back(j);
  }
  root["closeups"] = cs;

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
