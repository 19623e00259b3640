// Session file v1: round trips, path resolution, defaults, and one clear
// Error (file + key path) for each kind of bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/warning_capture.h"
#include "host/core/error.h"
#include "host/scene/scene.h"
#include "host/scene/session.h"
#include "host/scene/transfer_function.h"

namespace closeup {
namespace {

namespace fs = std::filesystem;

// Tolerance for doubles that went through text: nlohmann writes the
// shortest round-tripping form, so this only allows for normalisation.
constexpr double kTol = 1e-12;


void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary);
  f << text;
  ASSERT_TRUE(f.good()) << p;
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

class SessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) / (std::string("session_test_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Empty placeholder: existence is all load_session checks.
  void touch(const fs::path& rel) { write_file(dir_ / rel, ""); }
  fs::path dir_;
};

// Every feature of the format, with values that differ from the defaults.
const char* kFullSession = R"({
  "closeup_session": 1,
  "volumes": [
    {"name": "CT", "path": "data/ct.nii.gz", "modality": "CT",
     "window": [-1000, 2000], "lut": "rainbow", "fused_lut": "hot",
     "tf": [[-500, 0, 0, 0, 0], [100.5, 0.2, 0.3, 0.4, 0.05], [1200, 1, 1, 1, 1]]},
    {"name": "PET", "path": "data/pet.nii.gz", "modality": "PT", "window": [0, 25000]},
    {"name": "MR", "path": "data/mr.nii", "modality": "MR", "window": "auto"}
  ],
  "image": {"width": 800, "height": 600},
  "overview": {"reference": "PET", "view": "left", "azimuth": 12.5, "elevation": -20,
               "fov_mm": 450, "center_mm": [1, -2, 3.25], "step": 0.25, "lut": "hot",
               "window": [0, 20000], "perspective": true},
  "closeups": [
    {"kind": "3d", "volumes": ["CT", "PET"], "style": "pet-modulated-ct",
     "center_mm": [10, 20, 30], "size_mm": 80, "rotation": [2, 0, 0, 2],
     "iso_value": 300, "importance": 0.9, "center_px": [100, 120], "radius_px": 70,
     "pinned": true, "annotation": "Läsion im Hals, SUVmax 8.1"},
    {"kind": "2d", "volumes": ["CT", "PET"], "style": "fused", "center_mm": [-5, 0, 40],
     "size_mm": 120, "alignment": "coronal", "thickness_mm": 4, "importance": 0.3,
     "center_px": [600, 300], "size_px": [200, 150],
     "display": {"CT": {"window": "lung"},
                 "PET": {"window": [0, 12], "lut": "hot", "tf": [[1, 0, 0, 0, 0], [10, 1, 1, 0, 0.5]]}}},
    {"kind": "2d", "volumes": ["MR"], "style": "slice", "slab": "mean", "center_mm": [0, 0, 0],
     "size_mm": 90, "alignment": "oblique", "normal": [0, 3, 4], "thickness_mm": 10},
    {"kind": "3d", "volumes": ["MR"], "style": "dvr", "center_mm": [0, 5, 0]}
  ],
  "layout": {"c_c": 0.5, "c_d": 2, "c_a": 1.5, "min_size": 0.1, "max_size": 0.3}
})";

void expect_vec_near(const glm::dvec2& a, const glm::dvec2& b, double tol, const std::string& what) {
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(a[i], b[i], tol) << what << "[" << i << "]";
}
void expect_vec_near(const glm::dvec3& a, const glm::dvec3& b, double tol, const std::string& what) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << what << "[" << i << "]";
}
void expect_vec_near(const glm::dvec4& a, const glm::dvec4& b, double tol, const std::string& what) {
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(a[i], b[i], tol) << what << "[" << i << "]";
}
template <class T>
void expect_opt_near(const std::optional<T>& a, const std::optional<T>& b, const std::string& what) {
  ASSERT_EQ(a.has_value(), b.has_value()) << what;
  if (a) {
    expect_vec_near(*a, *b, kTol, what);
  }
}
void expect_opt_near(const std::optional<double>& a, const std::optional<double>& b, const std::string& what) {
  ASSERT_EQ(a.has_value(), b.has_value()) << what;
  if (a) {
    EXPECT_NEAR(*a, *b, kTol) << what;
  }
}

// Field-by-field comparison; the fields a closeup's kind does not use are
// not part of the saved state and are skipped.
void expect_same_scene(const Scene& a, const Scene& b) {
  ASSERT_EQ(a.volumes.size(), b.volumes.size());
  for (size_t i = 0; i < a.volumes.size(); ++i) {
    const VolumeStyle &x = a.volumes[i], &y = b.volumes[i];
    const std::string w = "volumes[" + std::to_string(i) + "]";
    EXPECT_EQ(x.name, y.name) << w;
    EXPECT_EQ(x.resolved_path, y.resolved_path) << w;
    EXPECT_EQ(x.modality, y.modality) << w;
    expect_opt_near(x.window, y.window, w + ".window");
    EXPECT_EQ(x.window_preset, y.window_preset) << w;
    EXPECT_EQ(x.lut, y.lut) << w;
    EXPECT_EQ(x.fused_lut, y.fused_lut) << w;
    ASSERT_EQ(x.tf.size(), y.tf.size()) << w;
    for (size_t k = 0; k < x.tf.size(); ++k) {
      EXPECT_NEAR(x.tf[k].value, y.tf[k].value, kTol) << w << ".tf[" << k << "]";
      // Floats written as their shortest decimal read back as the same float.
      EXPECT_NEAR(x.tf[k].r, y.tf[k].r, 1e-7) << w;
      EXPECT_NEAR(x.tf[k].g, y.tf[k].g, 1e-7) << w;
      EXPECT_NEAR(x.tf[k].b, y.tf[k].b, 1e-7) << w;
      EXPECT_NEAR(x.tf[k].a, y.tf[k].a, 1e-7) << w;
    }
  }
  EXPECT_EQ(a.image.width, b.image.width);
  EXPECT_EQ(a.image.height, b.image.height);
  const OverviewSettings &o = a.overview, &p = b.overview;
  EXPECT_EQ(o.reference, p.reference);
  EXPECT_EQ(o.view, p.view);
  EXPECT_NEAR(o.azimuth_deg, p.azimuth_deg, kTol);
  EXPECT_NEAR(o.elevation_deg, p.elevation_deg, kTol);
  expect_opt_near(o.fov_mm, p.fov_mm, "overview.fov_mm");
  expect_opt_near(o.center_mm, p.center_mm, "overview.center_mm");
  EXPECT_NEAR(o.step, p.step, kTol);
  expect_opt_near(o.window, p.window, "overview.window");
  EXPECT_EQ(o.lut, p.lut);
  EXPECT_EQ(o.perspective, p.perspective);
  ASSERT_EQ(a.closeups.size(), b.closeups.size());
  for (size_t i = 0; i < a.closeups.size(); ++i) {
    const Closeup &c = a.closeups[i], &d = b.closeups[i];
    const std::string w = "closeups[" + std::to_string(i) + "]";
    EXPECT_EQ(c.kind, d.kind) << w;
    EXPECT_EQ(c.volumes, d.volumes) << w;
    expect_vec_near(c.center_mm, d.center_mm, kTol, w + ".center_mm");
    EXPECT_NEAR(c.size_mm, d.size_mm, kTol) << w;
    EXPECT_NEAR(c.importance, d.importance, kTol) << w;
    EXPECT_NEAR(c.squeeze, d.squeeze, kTol) << w;
    expect_opt_near(c.center_px, d.center_px, w + ".center_px");
    EXPECT_EQ(c.pinned, d.pinned) << w;
    EXPECT_EQ(c.annotation, d.annotation) << w;
    ASSERT_EQ(c.display.size(), d.display.size()) << w;
    for (const auto& [name, x] : c.display) {
      ASSERT_TRUE(d.display.count(name)) << w << ".display." << name;
      const DisplayOverride& y = d.display.at(name);
      expect_opt_near(x.window, y.window, w + ".display." + name + ".window");
      EXPECT_EQ(x.window_preset, y.window_preset) << w << name;
      EXPECT_EQ(x.lut, y.lut) << w << name;
      ASSERT_EQ(x.tf.size(), y.tf.size()) << w << name;
      for (size_t k = 0; k < x.tf.size(); ++k) EXPECT_NEAR(x.tf[k].value, y.tf[k].value, kTol) << w << name;
    }
    if (c.kind == CloseupKind::Volume3D) {
      EXPECT_EQ(c.style3d, d.style3d) << w;
      expect_vec_near(c.rotation, d.rotation, kTol, w + ".rotation");
      expect_opt_near(c.iso_value, d.iso_value, w + ".iso_value");
      expect_opt_near(c.radius_px, d.radius_px, w + ".radius_px");
    } else {
      EXPECT_EQ(c.style2d, d.style2d) << w;
      EXPECT_EQ(c.alignment, d.alignment) << w;
      expect_vec_near(c.normal, d.normal, kTol, w + ".normal");
      EXPECT_NEAR(c.thickness_mm, d.thickness_mm, kTol) << w;
      expect_opt_near(c.size_px, d.size_px, w + ".size_px");
    }
  }
  EXPECT_NEAR(a.layout.c_c, b.layout.c_c, kTol);
  EXPECT_NEAR(a.layout.c_d, b.layout.c_d, kTol);
  EXPECT_NEAR(a.layout.c_a, b.layout.c_a, kTol);
  EXPECT_NEAR(a.layout.min_size_frac, b.layout.min_size_frac, kTol);
  EXPECT_NEAR(a.layout.max_size_frac, b.layout.max_size_frac, kTol);
}

TEST_F(SessionTest, FullSessionReadsEveryField) {
  touch("data/ct.nii.gz");
  touch("data/pet.nii.gz");
  touch("data/mr.nii");
  write_file(dir_ / "s.json", kFullSession);
  const Scene s = load_session((dir_ / "s.json").string());

  ASSERT_EQ(s.volumes.size(), 3u);
  const VolumeStyle& ct = s.volumes[0];
  EXPECT_EQ(ct.name, "CT");
  EXPECT_EQ(ct.path, "data/ct.nii.gz");
  EXPECT_EQ(ct.resolved_path, (dir_ / "data/ct.nii.gz").lexically_normal().string());
  EXPECT_EQ(ct.modality, Modality::CT);
  expect_vec_near(*ct.window, {-1000, 2000}, kTol, "ct.window");
  EXPECT_EQ(ct.lut, Lut::Rainbow);
  EXPECT_EQ(ct.fused_lut, Lut::Hot);
  ASSERT_EQ(ct.tf.size(), 3u);
  EXPECT_NEAR(ct.tf[1].value, 100.5, kTol);
  EXPECT_NEAR(ct.tf[1].g, 0.3, 1e-7);
  EXPECT_NEAR(ct.tf[1].a, 0.05, 1e-7);
  EXPECT_EQ(s.volumes[1].modality, Modality::PT);

  EXPECT_EQ(s.image.width, 800);
  EXPECT_EQ(s.image.height, 600);
  EXPECT_EQ(s.overview.reference, "PET");
  EXPECT_EQ(s.overview.view, View::Left);
  EXPECT_NEAR(s.overview.azimuth_deg, 12.5, kTol);
  EXPECT_NEAR(s.overview.elevation_deg, -20, kTol);
  EXPECT_NEAR(*s.overview.fov_mm, 450, kTol);
  expect_vec_near(*s.overview.center_mm, {1, -2, 3.25}, kTol, "overview.center_mm");
  EXPECT_NEAR(s.overview.step, 0.25, kTol);
  EXPECT_EQ(s.overview.lut, Lut::Hot);
  EXPECT_TRUE(s.overview.perspective);

  ASSERT_EQ(s.closeups.size(), 4u);
  const Closeup& c0 = s.closeups[0];
  EXPECT_EQ(c0.kind, CloseupKind::Volume3D);
  EXPECT_EQ(c0.style3d, Style3D::PetModulatedCt);
  EXPECT_EQ(c0.volumes, (std::vector<std::string>{"CT", "PET"}));
  // [2, 0, 0, 2] normalised: a 90 degree turn about z.
  expect_vec_near(c0.rotation, {std::sqrt(0.5), 0, 0, std::sqrt(0.5)}, kTol, "rotation");
  EXPECT_NEAR(*c0.iso_value, 300, kTol);
  EXPECT_NEAR(*c0.radius_px, 70, kTol);
  EXPECT_TRUE(c0.pinned);
  EXPECT_EQ(c0.annotation, "Läsion im Hals, SUVmax 8.1");

  const Closeup& c1 = s.closeups[1];
  EXPECT_EQ(c1.kind, CloseupKind::Slice2D);
  EXPECT_EQ(c1.style2d, Style2D::Fused);
  EXPECT_EQ(c1.alignment, Alignment::Coronal);
  expect_vec_near(c1.normal, {0, 1, 0}, kTol, "coronal normal");  // derived
  expect_vec_near(*c1.size_px, {200, 150}, kTol, "size_px");

  const Closeup& c2 = s.closeups[2];
  EXPECT_EQ(c2.style2d, Style2D::Mean);  // slice + slab mean
  expect_vec_near(c2.normal, {0, 0.6, 0.8}, kTol, "oblique normal");  // (0,3,4)/5
  EXPECT_NEAR(c2.thickness_mm, 10, kTol);

  EXPECT_NEAR(s.layout.c_c, 0.5, kTol);
  EXPECT_NEAR(s.layout.max_size_frac, 0.3, kTol);
}

TEST_F(SessionTest, RoundTripGivesTheSameScene) {
  touch("data/ct.nii.gz");
  touch("data/pet.nii.gz");
  touch("data/mr.nii");
  write_file(dir_ / "s.json", kFullSession);
  const Scene a = load_session((dir_ / "s.json").string());
  save_session(a, (dir_ / "copy.json").string());
  const Scene b = load_session((dir_ / "copy.json").string());
  expect_same_scene(a, b);
  // Written text is a fixed point: saving what was loaded writes it again.
  save_session(b, (dir_ / "copy2.json").string());
  EXPECT_EQ(read_file(dir_ / "copy.json"), read_file(dir_ / "copy2.json"));
  // The writer folds slab into style and writes the oblique normal only.
  const std::string text = read_file(dir_ / "copy.json");
  EXPECT_EQ(text.find("\"slab\""), std::string::npos);
  EXPECT_NE(text.find("\"closeup_session\": 1"), std::string::npos);
  EXPECT_EQ(text.rfind("{\n  \"closeup_session\": 1,", 0), 0u) << "version must be the first key";
}

TEST_F(SessionTest, RoundTripOfASceneBuiltInCode) {
  touch("ct.nii");
  Scene a;
  VolumeStyle v = default_style(Modality::CT);
  v.name = "ct";
  v.path = (dir_ / "ct.nii").string();  // no resolved_path: taken as given
  a.volumes.push_back(v);
  a.overview.reference = "ct";
  Closeup c;
  c.volumes = {"ct"};
  c.kind = CloseupKind::Volume3D;
  c.style3d = Style3D::Iso;
  c.rotation = {0.5, 0.5, 0.5, 0.5};
  c.iso_value = 250.125;
  c.squeeze = 0.7;  // the layout's shrink: a reopened session lays out the same
  a.closeups.push_back(c);
  save_session(a, (dir_ / "s.json").string());
  const Scene b = load_session((dir_ / "s.json").string());
  a.volumes[0].resolved_path = (dir_ / "ct.nii").lexically_normal().string();
  expect_same_scene(a, b);
  EXPECT_EQ(b.volumes[0].path, "ct.nii") << "a volume below the session folder is written relative";
}

TEST_F(SessionTest, RelativePathsResolveAgainstTheSessionFolder) {
  touch("data/ct.nii");
  touch("sub/pet.nii");
  const std::string text = R"({"closeup_session": 1, "volumes": [
      {"name": "ct", "path": "../data/ct.nii", "modality": "CT"},
      {"name": "pet", "path": "./pet.nii", "modality": "PT"}]})";
  write_file(dir_ / "sub/s.json", text);
  const Scene s = load_session((dir_ / "sub/s.json").string());
  EXPECT_EQ(s.volumes[0].path, "../data/ct.nii");  // the given text is kept
  EXPECT_EQ(s.volumes[0].resolved_path, (dir_ / "data/ct.nii").lexically_normal().string());
  EXPECT_EQ(s.volumes[1].resolved_path, (dir_ / "sub/pet.nii").lexically_normal().string());
  EXPECT_TRUE(fs::path(s.volumes[0].resolved_path).is_absolute());

  // Saved next to the volumes' parent: both lie below it, both relative.
  save_session(s, (dir_ / "top.json").string());
  const std::string top = read_file(dir_ / "top.json");
  EXPECT_NE(top.find("\"path\": \"data/ct.nii\""), std::string::npos) << top;
  EXPECT_NE(top.find("\"path\": \"sub/pet.nii\""), std::string::npos) << top;
  // Saved into sub/: ct.nii is not below it and is written absolute.
  save_session(s, (dir_ / "sub/again.json").string());
  const std::string sub = read_file(dir_ / "sub/again.json");
  EXPECT_NE(sub.find("\"path\": \"" + (dir_ / "data/ct.nii").lexically_normal().string() + "\""),
            std::string::npos) << sub;
  EXPECT_NE(sub.find("\"path\": \"pet.nii\""), std::string::npos) << sub;
  // Both reopen to the same files.
  EXPECT_EQ(load_session((dir_ / "top.json").string()).volumes[0].resolved_path, s.volumes[0].resolved_path);
  EXPECT_EQ(load_session((dir_ / "sub/again.json").string()).volumes[0].resolved_path,
            s.volumes[0].resolved_path);
  // An empty base_dir writes absolute paths.
  EXPECT_NE(session_to_json(s, "").find("\"path\": \"" + s.volumes[1].resolved_path + "\""), std::string::npos);
}

TEST_F(SessionTest, MissingVolumeFileNamesTheResolvedPath) {
  write_file(dir_ / "s.json",
             R"({"closeup_session": 1, "volumes": [{"name": "ct", "path": "nothere/ct.nii", "modality": "CT"}]})");
  try {
    load_session((dir_ / "s.json").string());
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("volumes[0].path"), std::string::npos) << m;
    EXPECT_NE(m.find((dir_ / "nothere/ct.nii").lexically_normal().string()), std::string::npos) << m;
  }
  // parse_session can skip the check.
  EXPECT_NO_THROW(parse_session(read_file(dir_ / "s.json"), dir_.string(), "s.json", false));
}

TEST_F(SessionTest, MissingSessionFileIsAnError) {
  EXPECT_THROW(load_session((dir_ / "none.json").string()), Error);
  EXPECT_THROW(load_session(dir_.string()), Error);
}

TEST_F(SessionTest, SaveReplacesAtomicallyAndLeavesNoTemporary) {
  touch("ct.nii");
  Scene s;
  VolumeStyle v;
  v.name = "ct";
  v.path = (dir_ / "ct.nii").string();
  v.modality = Modality::CT;
  s.volumes.push_back(v);
  s.overview.reference = "ct";
  write_file(dir_ / "s.json", "old contents");
  save_session(s, (dir_ / "s.json").string());
  EXPECT_EQ(load_session((dir_ / "s.json").string()).volumes[0].name, "ct");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"ct.nii", "s.json"}));
  // A folder that doesn't exist: an Error, not a crash.
  EXPECT_THROW(save_session(s, (dir_ / "no/such/dir/s.json").string()), Error);
}

// Parses text without checking files; the Error message, or "" if none.
std::string error_of(const std::string& text) {
  WarningCapture quiet;
  try {
    parse_session(text, "/tmp", "session.json", false);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A valid base session; each error case edits one part of it.
std::string base_with(const std::string& volumes_extra, const std::string& overview,
                      const std::string& closeups, const std::string& extra = "") {
  return R"({"closeup_session": 1, "volumes": [
      {"name": "CT", "path": "ct.nii", "modality": "CT"},
      {"name": "PET", "path": "pet.nii", "modality": "PT")" +
         volumes_extra + R"(}],
    "overview": {)" + overview + R"(},
    "closeups": [)" + closeups + "]" + extra + "}";
}

const char* kGood3D = R"({"kind": "3d", "volumes": ["CT"], "center_mm": [0, 0, 0]})";
const char* kGood2D = R"({"kind": "2d", "volumes": ["PET"], "center_mm": [0, 0, 0]})";

TEST(SessionErrors, TheBaseSessionIsValid) {
  EXPECT_EQ(error_of(base_with("", R"("reference": "CT")", std::string(kGood3D) + "," + kGood2D)), "");
}

// Closeups per session are bounded (256) and so are image pixels times
// closeups (2^28): one line naming the limit, not minutes of layout.
TEST(SessionErrors, CloseupCountIsBounded) {
  auto many = [](int n) {
    std::string cs;
    for (int i = 0; i < n; ++i) cs += std::string(i ? "," : "") + kGood3D;
    return cs;
  };
  EXPECT_EQ(error_of(base_with("", "", many(256))), "");
  EXPECT_NE(error_of(base_with("", "", many(257))).find("closeups: 257 closeups, more than the limit of 256"),
            std::string::npos);
  const std::string big = R"(, "image": {"width": 4096, "height": 4096})";
  EXPECT_EQ(error_of(base_with("", "", many(16), big)), "");
  EXPECT_NE(error_of(base_with("", "", many(17), big)).find("more than the limit of 16 at that size"), std::string::npos);
}

struct ErrorCase {
  const char* what;
  std::string text;
  std::string expected;  // must appear in the message
};

TEST(SessionErrors, EachBadInputNamesItsKeyPath) {
  const std::string g3 = kGood3D, g2 = kGood2D;
  auto closeup3 = [](const std::string& keys) {
    return R"({"kind": "3d", "volumes": ["CT"], "center_mm": [0, 0, 0], )" + keys + "}";
  };
  auto closeup2 = [](const std::string& keys) {
    return R"({"kind": "2d", "volumes": ["PET"], "center_mm": [0, 0, 0], )" + keys + "}";
  };
  const std::vector<ErrorCase> cases = {
      {"version 3", R"({"closeup_session": 3, "volumes": []})", "unsupported session version 3"},
      {"no version", R"({"volumes": []})", "closeup_session is required"},
      {"version text", R"({"closeup_session": "1", "volumes": []})", "closeup_session must be an integer"},
      {"top level array", "[1, 2]", "top level must be an object"},
      {"no volumes", R"({"closeup_session": 1})", "volumes is required"},
      {"empty volumes", R"({"closeup_session": 1, "volumes": []})", "volumes must list at least one"},
      {"missing path", R"({"closeup_session": 1, "volumes": [{"name": "CT", "modality": "CT"}]})",
       "volumes[0].path is required"},
      {"missing modality", R"({"closeup_session": 1, "volumes": [{"name": "CT", "path": "a"}]})",
       "volumes[0].modality is required"},
      {"name not a string", R"({"closeup_session": 1, "volumes": [{"name": 3, "path": "a", "modality": "CT"}]})",
       "volumes[0].name must be a string (got number)"},
      {"name twice",
       R"({"closeup_session": 1, "volumes": [{"name": "CT", "path": "a", "modality": "CT"},
           {"name": "CT", "path": "b", "modality": "PT"}]})",
       "volumes[1].name: 'CT' is already used by volumes[0]"},
      {"bad modality", base_with(R"(, "modality": "XR")", "", ""), "volumes[1].modality"},
      {"bad lut", base_with(R"(, "lut": "viridis")", "", ""), "volumes[1].lut: unknown lut 'viridis'"},
      {"bad window", base_with(R"(, "window": [5, 5])", "", ""), "volumes[1].window must be [lo, hi]"},
      {"window size", base_with(R"(, "window": [5])", "", ""), "volumes[1].window must be an array of 2"},
      {"tf unsorted", base_with(R"(, "tf": [[10, 0, 0, 0, 0], [5, 1, 1, 1, 1]])", "", ""), "volumes[1].tf[1]"},
      {"tf alpha", base_with(R"(, "tf": [[10, 0, 0, 0, 1.5]])", "", ""), "volumes[1].tf[0][4] must be in [0, 1]"},
      {"tf point shape", base_with(R"(, "tf": [[10, 0, 0, 0]])", "", ""), "volumes[1].tf[0] must be [value"},
      {"unknown preset", base_with(R"(, "window": "lungs")", "", ""),
       "volumes[1].window: unknown window preset 'lungs' (presets: soft-tissue (CT), lung (CT), bone (CT), brain "
       "(CT), liver (CT), suv-0-5 (PT), suv-0-10 (PT), suv-0-15 (PT), auto (any))"},
      {"preset of another modality", base_with(R"(, "window": "lung")", "", ""),
       "volumes[1].window: window preset 'lung' is for CT, not PT"},
      {"window type", base_with(R"(, "window": 5)", "", ""), "volumes[1].window must be [lo, hi] or a window preset"},
      {"overview preset", base_with("", R"("reference": "PET", "window": "bone")", ""),
       "overview.window: window preset 'bone' is for CT, not PT"},
      {"display of another volume", base_with("", "", closeup3(R"("display": {"PET": {"window": [0, 5]}})")),
       "closeups[0].display.PET: the closeup shows no volume named 'PET'"},
      {"display preset", base_with("", "", closeup3(R"("display": {"CT": {"window": "suv-0-5"}})")),
       "closeups[0].display.CT.window: window preset 'suv-0-5' is for PT, not CT"},
      {"display bad window", base_with("", "", closeup3(R"("display": {"CT": {"window": [3, 1]}})")),
       "closeups[0].display.CT.window must be [lo, hi] with lo < hi"},
      {"display lut", base_with("", "", closeup3(R"("display": {"CT": {"lut": "jet"}})")),
       "closeups[0].display.CT.lut: unknown lut 'jet'"},
      {"display tf", base_with("", "", closeup3(R"("display": {"CT": {"tf": [[1, 0, 0, 0, 2]]}})")),
       "closeups[0].display.CT.tf[0][4] must be in [0, 1]"},
      {"display iso on 2D", base_with("", "", closeup2(R"("display": {"PET": {"iso": 3}})")),
       "closeups[0].display.PET.iso applies to 3D closeups only"},
      {"display iso twice", base_with("", "", closeup3(R"("iso_value": 2, "display": {"CT": {"iso": 3}})")),
       "closeups[0].display.CT.iso and closeups[0].iso_value are the same value"},
      {"reference", base_with("", R"("reference": "MR")", ""), "overview.reference: no volume named 'MR'"},
      {"view", base_with("", R"("view": "front")", ""), "overview.view: unknown view 'front'"},
      {"fov", base_with("", R"("fov_mm": 0)", ""), "overview.fov_mm must be > 0"},
      {"step", base_with("", R"("step": -1)", ""), "overview.step must be >= 0.001 voxels"},
      {"step tiny", base_with("", R"("step": 1e-9)", ""), "overview.step must be >= 0.001 voxels"},
      {"elevation", base_with("", R"("elevation": 95)", ""), "overview.elevation must be in [-90, 90]"},
      {"perspective type", base_with("", R"("perspective": 1)", ""), "overview.perspective must be true or false"},
      {"center size", base_with("", R"("center_mm": [1, 2])", ""), "overview.center_mm must be an array of 3"},
      {"image width 0", base_with("", "", "", R"(, "image": {"width": 0})"), "image.width must be in [1, 16384]"},
      {"image width float", base_with("", "", "", R"(, "image": {"height": 1.5})"),
       "image.height must be an integer"},
      {"closeup unknown volume", base_with("", "", R"({"kind": "3d", "volumes": ["CT", "MR"], "center_mm": [0,0,0]})"),
       "closeups[0].volumes[1]: no volume named 'MR'"},
      {"closeup volume twice", base_with("", "", R"({"kind": "3d", "volumes": ["CT", "CT"], "center_mm": [0,0,0]})"),
       "closeups[0].volumes[1]: 'CT' is listed twice"},
      {"closeup no volumes", base_with("", "", R"({"kind": "3d", "volumes": [], "center_mm": [0,0,0]})"),
       "closeups[0].volumes must name at least one"},
      {"size_mm", base_with("", "", g3 + "," + g2 + "," + closeup3(R"("size_mm": 0)")),
       "session.json: closeups[2].size_mm must be > 0"},
      {"no kind", base_with("", "", R"({"volumes": ["CT"], "center_mm": [0,0,0]})"), "closeups[0].kind is required"},
      {"bad kind", base_with("", "", R"({"kind": "4d", "volumes": ["CT"], "center_mm": [0,0,0]})"),
       "closeups[0].kind: unknown closeup kind '4d'"},
      {"no center", base_with("", "", R"({"kind": "3d", "volumes": ["CT"]})"), "closeups[0].center_mm is required"},
      {"3D style slice", base_with("", "", closeup3(R"("style": "slice")")),
       "closeups[0].style 'slice' is a 2D style"},
      {"2D style dvr", base_with("", "", closeup2(R"("style": "dvr")")), "closeups[0].style 'dvr' is a 3D style"},
      {"style unknown", base_with("", "", closeup3(R"("style": "toon")")), "closeups[0].style: unknown 3D style"},
      {"fusion alone", base_with("", "", closeup3(R"("style": "fusion")")),
       "closeups[0].style 'fusion' needs at least 2 volumes"},
      {"pet-modulated-ct without PET", base_with("", "", closeup3(R"("style": "pet-modulated-ct")")),
       "closeups[0].style 'pet-modulated-ct' needs a CT and a PT volume"},
      {"zero quaternion", base_with("", "", closeup3(R"("rotation": [0, 0, 0, 0])")),
       "closeups[0].rotation must not be the zero quaternion"},
      {"quaternion size", base_with("", "", closeup3(R"("rotation": [1, 0, 0])")),
       "closeups[0].rotation must be an array of 4"},
      {"importance 0", base_with("", "", closeup3(R"("importance": 0)")), "closeups[0].importance must be in (0, 1]"},
      {"importance 1.5", base_with("", "", closeup3(R"("importance": 1.5)")), "closeups[0].importance"},
      {"squeeze 0", base_with("", "", closeup3(R"("squeeze": 0)")), "closeups[0].squeeze must be in (0, 1]"},
      {"radius", base_with("", "", closeup3(R"("radius_px": -3)")), "closeups[0].radius_px must be > 0"},
      {"pinned type", base_with("", "", closeup3(R"("pinned": "yes")")), "closeups[0].pinned must be true or false"},
      {"annotation type", base_with("", "", closeup3(R"("annotation": 5)")), "closeups[0].annotation must be a string"},
      {"3D with 2D key", base_with("", "", closeup3(R"("alignment": "axial")")),
       "closeups[0].alignment applies to 2D closeups only"},
      {"2D with 3D key", base_with("", "", g3 + "," + closeup2(R"("radius_px": 20)")),
       "closeups[1].radius_px applies to 3D closeups only"},
      {"oblique no normal", base_with("", "", g3 + "," + closeup2(R"("alignment": "oblique")")),
       "closeups[1].normal is required for an oblique closeup"},
      {"oblique zero normal", base_with("", "", closeup2(R"("alignment": "oblique", "normal": [0, 0, 0])")),
       "closeups[0].normal must not be zero"},
      {"axial with other normal", base_with("", "", closeup2(R"("alignment": "axial", "normal": [1, 0, 0])")),
       "closeups[0].normal must be (0,0,1) for an axial closeup"},
      {"bad alignment", base_with("", "", closeup2(R"("alignment": "transverse")")),
       "closeups[0].alignment: unknown alignment 'transverse'"},
      {"thickness", base_with("", "", g3 + "," + closeup2(R"("thickness_mm": -1)")),
       "closeups[1].thickness_mm must be >= 0"},
      {"slab unknown", base_with("", "", closeup2(R"("slab": "max")")), "closeups[0].slab: unknown slab 'max'"},
      {"slab vs style", base_with("", "", closeup2(R"("style": "mip", "slab": "mean")")),
       "closeups[0].slab 'mean' does not fit style 'mip'"},
      {"fused alone", base_with("", "", closeup2(R"("style": "fused")")),
       "closeups[0].style 'fused' needs at least 2 volumes"},
      {"size_px", base_with("", "", closeup2(R"("size_px": [10, 0])")), "closeups[0].size_px must be > 0"},
      {"top-level key twice", base_with("", "", "", R"(, "closeups": [])"), "closeups is given twice"},
      {"closeups not array",
       R"({"closeup_session": 1, "volumes": [{"name": "CT", "path": "a", "modality": "CT"}], "closeups": {}})",
       "closeups must be an array (got object)"},
      {"closeup not object", base_with("", "", "3"), "closeups[0] must be an object (got number)"},
      {"layout negative", base_with("", "", "", R"(, "layout": {"c_d": -1})"), "layout.c_d must be >= 0"},
      {"layout fraction", base_with("", "", "", R"(, "layout": {"max_size": 2})"), "layout.max_size must be in (0, 1]"},
      {"layout order", base_with("", "", "", R"(, "layout": {"min_size": 0.5, "max_size": 0.2})"),
       "layout.min_size must be <= layout.max_size"},
      {"number overflow", base_with("", R"("fov_mm": 1e400)", ""), "number overflow parsing '1e400'"},
      {"NUL in path", R"({"closeup_session": 1, "volumes": [{"name": "CT", "path": "a\u0000b", "modality": "CT"}]})",
       "volumes[0].path must not contain a NUL character"},
      {"deep nesting", R"({"closeup_session": 1, "x": )" + std::string(100000, '[') + std::string(100000, ']') + "}",
       "JSON nests deeper than 64 levels"},
      {"duplicate key", base_with("", "", closeup3(R"("size_mm": 10, "size_mm": 20)")),
       "closeups[0].size_mm is given twice"},
      {"duplicate nested", base_with(R"(, "tf": [[0, 0, 0, 0, 0]], "name": "X")", "", ""),
       "volumes[1].name is given twice"},
  };
  for (const ErrorCase& c : cases) {
    const std::string m = error_of(c.text);
    EXPECT_NE(m.find(c.expected), std::string::npos) << c.what << ": got \"" << m << "\"";
    EXPECT_EQ(m.rfind("session.json", 0), 0u) << c.what << ": message must start with the file: " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << c.what << ": one line";
  }
}

TEST(SessionErrors, SyntaxErrorGivesLineAndColumn) {
  // The stray comma is line 3, column 14.
  const std::string text = "{\n  \"closeup_session\": 1,\n  \"volumes\": ,\n}";
  const std::string m = error_of(text);
  EXPECT_EQ(m.rfind("session.json:3:14: JSON syntax error", 0), 0u) << m;
  // Truncated file: points at the end.
  const std::string cut = "{\"closeup_session\": 1,\n \"volumes\": [";
  const std::string m2 = error_of(cut);
  EXPECT_EQ(m2.rfind("session.json:2:", 0), 0u) << m2;
  EXPECT_NE(m2.find("JSON syntax error"), std::string::npos) << m2;
}

TEST(SessionWarnings, UnknownKeysAreWarnedWithTheirPath) {
  WarningCapture capture_warnings;
  const std::string text = base_with(R"(, "colour": "red")", R"("zoom": 2)",
                                     std::string(kGood3D) + R"(, {"kind": "2d", "volumes": ["PET"],
                                       "center_mm": [0, 0, 0], "colour": "blue"})",
                                     R"(, "comment": "made by hand", "layout": {"c_x": 1})");
  const Scene s = parse_session(text, "/tmp", "session.json", false);
  EXPECT_EQ(s.closeups.size(), 2u);  // still loads
  const std::vector<std::string> expected = {
      "session.json: unknown key volumes[1].colour", "session.json: unknown key overview.zoom",
      "session.json: unknown key closeups[1].colour", "session.json: unknown key layout.c_x",
      "session.json: unknown key comment"};
  EXPECT_EQ(g_warnings, expected);
}

TEST(SessionWarnings, AValidFileWarnsNothing) {
  WarningCapture capture_warnings;
  parse_session(kFullSession, "/tmp", "session.json", false);
  EXPECT_TRUE(g_warnings.empty()) << g_warnings.front();
}

TEST(SessionDefaults, FilledInWhereTheFileIsSilent) {
  const std::string text = R"({"closeup_session": 1, "volumes": [
      {"name": "ct", "path": "ct.nii", "modality": "CT"},
      {"name": "pet", "path": "pet.nii", "modality": "PT"},
      {"name": "mr", "path": "mr.nii", "modality": "MR"}],
    "closeups": [{"kind": "3d", "volumes": ["pet"], "center_mm": [1, 2, 3]},
                 {"kind": "2d", "volumes": ["ct"], "center_mm": [1, 2, 3], "alignment": "sagittal"}]})";
  const Scene s = parse_session(text, "/data/case1", "session.json", false);

  const VolumeStyle& ct = s.volumes[0];
  expect_vec_near(*ct.window, {-160, 240}, kTol, "CT window");
  EXPECT_EQ(ct.lut, Lut::Gray);
  EXPECT_EQ(ct.fused_lut, Lut::Gray);
  // The program's one CT default, over the default window.
  const std::vector<TfPoint> expected_tf = default_tf(Modality::CT, {-160, 240});
  ASSERT_EQ(ct.tf.size(), expected_tf.size());
  for (size_t i = 0; i < ct.tf.size(); ++i) {
    EXPECT_EQ(ct.tf[i].value, expected_tf[i].value) << i;  // copied, not computed
    EXPECT_EQ(ct.tf[i].a, expected_tf[i].a) << i;
  }
  for (size_t i = 1; i < ct.tf.size(); ++i) EXPECT_GT(ct.tf[i].value, ct.tf[i - 1].value);
  // Soft tissue faint, bone opaque, air clear (linear between points).
  auto alpha_at = [&](double hu) {
    for (size_t i = 1; i < ct.tf.size(); ++i)
      if (hu <= ct.tf[i].value) {
        const double t = (hu - ct.tf[i - 1].value) / (ct.tf[i].value - ct.tf[i - 1].value);
        return ct.tf[i - 1].a + t * (ct.tf[i].a - ct.tf[i - 1].a);
      }
    return double(ct.tf.back().a);
  };
  EXPECT_GT(alpha_at(40), 0.0);
  EXPECT_GT(alpha_at(1000), 10 * alpha_at(40));
  EXPECT_EQ(alpha_at(-900), 0.0);

  const VolumeStyle& pet = s.volumes[1];
  EXPECT_FALSE(pet.window.has_value()) << "PET window is derived from the data";
  EXPECT_EQ(pet.lut, Lut::InvertedGray);
  EXPECT_EQ(pet.fused_lut, Lut::Hot);
  EXPECT_TRUE(pet.tf.empty());
  const VolumeStyle& mr = s.volumes[2];
  EXPECT_FALSE(mr.window.has_value());
  EXPECT_EQ(mr.lut, Lut::Gray);
  EXPECT_EQ(mr.resolved_path, "/data/case1/mr.nii");

  EXPECT_EQ(s.image.width, 1024);
  EXPECT_EQ(s.image.height, 1024);
  EXPECT_EQ(s.overview.reference, "ct") << "the first volume";
  EXPECT_EQ(s.overview.view, View::Anterior);
  EXPECT_FALSE(s.overview.fov_mm.has_value());
  EXPECT_NEAR(s.overview.step, 0.5, kTol);

  const Closeup& c3 = s.closeups[0];
  EXPECT_EQ(c3.style3d, Style3D::Mip);
  EXPECT_NEAR(c3.size_mm, 60, kTol);
  EXPECT_NEAR(c3.importance, 0.5, kTol);
  EXPECT_FALSE(c3.pinned);
  EXPECT_FALSE(c3.center_px.has_value());
  // A 3D closeup without rotation takes the overview's orientation:
  // anterior view, camera +X (right) = patient left (-1,0,0), camera -Z =
  // forward (0,-1,0). That rotation is (w,x,y,z) = (0, 0, 1/sqrt2, 1/sqrt2)
  // up to sign; compare the rotated axes instead.
  const glm::dvec4 q = c3.rotation;
  const glm::dvec3 qv(q.y, q.z, q.w);
  auto rot = [&](glm::dvec3 v) {
    const glm::dvec3 t = 2.0 * glm::cross(qv, v);
    return v + q.x * t + glm::cross(qv, t);
  };
  expect_vec_near(rot({1, 0, 0}), {-1, 0, 0}, 1e-12, "camera right");
  expect_vec_near(rot({0, 1, 0}), {0, 0, 1}, 1e-12, "camera up");
  expect_vec_near(rot({0, 0, -1}), {0, -1, 0}, 1e-12, "camera forward");

  const Closeup& c2 = s.closeups[1];
  EXPECT_EQ(c2.style2d, Style2D::Slice);
  expect_vec_near(c2.normal, {1, 0, 0}, kTol, "sagittal normal");
  EXPECT_NEAR(c2.thickness_mm, 0, kTol);

  EXPECT_NEAR(s.layout.c_c, 1.0, kTol);
  EXPECT_NEAR(s.layout.c_d, 1.0, kTol);
  EXPECT_NEAR(s.layout.c_a, 1.0, kTol);
  EXPECT_NEAR(s.layout.min_size_frac, 0.08, kTol);
  EXPECT_NEAR(s.layout.max_size_frac, 0.22, kTol);
}

TEST(SessionDefaults, GivenNormalMayRestateTheDerivedOne) {
  const std::string text = base_with("", "", R"({"kind": "2d", "volumes": ["PET"], "center_mm": [0, 0, 0],
      "alignment": "coronal", "normal": [0, 2, 0]})");
  const Scene s = parse_session(text, "/tmp", "session.json", false);
  expect_vec_near(s.closeups[0].normal, {0, 1, 0}, kTol, "normal");
}

// overview_rotation against docs/design.md's formulas worked by hand.
TEST(Scene, OverviewRotationFollowsAzimuthAndElevation) {
  auto rot = [](const glm::dvec4& q, glm::dvec3 v) {
    const glm::dvec3 qv(q.y, q.z, q.w);
    const glm::dvec3 t = 2.0 * glm::cross(qv, v);
    return v + q.x * t + glm::cross(qv, t);
  };
  OverviewSettings o;
  o.azimuth_deg = 90;  // anterior forward (0,-1,0) turned CCW about +z: (1,0,0)
  glm::dvec4 q = overview_rotation(o);
  EXPECT_NEAR(glm::length(q), 1.0, 1e-12);
  expect_vec_near(rot(q, {0, 0, -1}), {1, 0, 0}, 1e-12, "forward");
  expect_vec_near(rot(q, {0, 1, 0}), {0, 0, 1}, 1e-12, "up");
  o.azimuth_deg = 0;
  o.elevation_deg = 30;  // forward' = cos30 (0,-1,0) - sin30 (0,0,1)
  q = overview_rotation(o);
  expect_vec_near(rot(q, {0, 0, -1}), {0, -std::cos(M_PI / 6), -0.5}, 1e-12, "forward");
  expect_vec_near(rot(q, {0, 1, 0}), {0, -0.5, std::cos(M_PI / 6)}, 1e-12, "up");
  expect_vec_near(rot(q, {1, 0, 0}), {-1, 0, 0}, 1e-12, "right");
  o.elevation_deg = 0;
  o.view = View::Superior;  // forward (0,0,-1), up (0,1,0), right = patient right
  q = overview_rotation(o);
  expect_vec_near(rot(q, {1, 0, 0}), {1, 0, 0}, 1e-12, "right");
  expect_vec_near(rot(q, {0, 0, -1}), {0, 0, -1}, 1e-12, "forward");
}

// Presets (window_preset.h) read as their windows, keep their names through
// a save, and give way to numbers once the window is edited.
TEST(SessionPresets, NamedWindowsReadAsTheirRanges) {
  const std::string text = R"({"closeup_session": 1, "volumes": [
      {"name": "ct", "path": "ct.nii", "modality": "CT", "window": "bone"},
      {"name": "pet", "path": "pet.nii", "modality": "PT", "window": "suv-0-10"},
      {"name": "mr", "path": "mr.nii", "modality": "MR", "window": "auto"}],
    "overview": {"reference": "ct", "window": "auto"},
    "closeups": [{"kind": "2d", "volumes": ["ct", "pet"], "style": "fused", "center_mm": [1, 2, 3],
                  "display": {"ct": {"window": "lung"}, "pet": {"window": "suv-0-5", "lut": "rainbow"}}},
                 {"kind": "3d", "volumes": ["ct"], "style": "iso", "center_mm": [1, 2, 3],
                  "display": {"ct": {"window": "brain", "iso": 250}}}]})";
  const Scene s = parse_session(text, "/data", "session.json", false);
  // W/L as radiologists write them: [L - W/2, L + W/2].
  expect_vec_near(*s.volumes[0].window, {400 - 900, 400 + 900}, kTol, "bone");
  EXPECT_EQ(s.volumes[0].window_preset, "bone");
  expect_vec_near(*s.volumes[1].window, {0, 10}, kTol, "suv-0-10");
  EXPECT_FALSE(s.volumes[2].window.has_value());  // auto: from the values each view shows
  EXPECT_EQ(s.volumes[2].window_preset, "auto");
  EXPECT_FALSE(s.overview.window.has_value());
  EXPECT_EQ(s.overview.window_preset, "auto");
  const DisplayOverride& lung = s.closeups[0].display.at("ct");
  expect_vec_near(*lung.window, {-600 - 750, -600 + 750}, kTol, "lung");
  const DisplayOverride& suv = s.closeups[0].display.at("pet");
  expect_vec_near(*suv.window, {0, 5}, kTol, "suv-0-5");
  EXPECT_EQ(suv.lut, Lut::Rainbow);
  expect_vec_near(*s.closeups[1].display.at("ct").window, {0, 80}, kTol, "brain");
  EXPECT_EQ(s.closeups[1].iso_value, 250.0);

  // Names are written back while the window is still the preset's...
  const std::string saved = session_to_json(s, "/data");
  for (const char* name : {"\"window\": \"bone\"", "\"window\": \"suv-0-10\"", "\"window\": \"auto\"",
                           "\"window\": \"lung\"", "\"window\": \"suv-0-5\"", "\"window\": \"brain\""})
    EXPECT_NE(saved.find(name), std::string::npos) << name << "\n" << saved;
  // ...and numbers once it was edited (a Ctrl+drag in the viewer).
  Scene edited = s;
  edited.volumes[0].window = glm::dvec2(-400, 1200);
  edited.closeups[0].display["ct"].window = glm::dvec2(-1000, 0);
  const Scene back = parse_session(session_to_json(edited, "/data"), "/data", "back.json", false);
  expect_vec_near(*back.volumes[0].window, {-400, 1200}, kTol, "edited");
  EXPECT_EQ(back.volumes[0].window_preset, "");
  expect_vec_near(*back.closeups[0].display.at("ct").window, {-1000, 0}, kTol, "edited display");
  EXPECT_EQ(back.closeups[0].display.at("ct").window_preset, "");
}

TEST(Scene, EnumNamesRoundTrip) {
  for (Lut l : {Lut::Gray, Lut::InvertedGray, Lut::Hot, Lut::Rainbow}) EXPECT_EQ(parse_lut(lut_name(l)), l);
  for (View v : {View::Anterior, View::Posterior, View::Left, View::Right, View::Superior, View::Inferior})
    EXPECT_EQ(parse_view(view_name(v)), v);
  for (Style3D s : {Style3D::Mip, Style3D::Dvr, Style3D::Iso, Style3D::Fusion, Style3D::PetModulatedCt,
                    Style3D::Ghosting})
    EXPECT_EQ(parse_style3d(style3d_name(s)), s);
  for (Style2D s : {Style2D::Slice, Style2D::Mip, Style2D::Mean, Style2D::Fused})
    EXPECT_EQ(parse_style2d(style2d_name(s)), s);
  for (Alignment a : {Alignment::Axial, Alignment::Coronal, Alignment::Sagittal, Alignment::Oblique})
    EXPECT_EQ(parse_alignment(alignment_name(a)), a);
  for (CloseupKind k : {CloseupKind::Slice2D, CloseupKind::Volume3D}) EXPECT_EQ(parse_closeup_kind(closeup_kind_name(k)), k);
  EXPECT_STREQ(lut_name(Lut::InvertedGray), "inverted-gray");
  EXPECT_STREQ(style3d_name(Style3D::PetModulatedCt), "pet-modulated-ct");
  EXPECT_STREQ(closeup_kind_name(CloseupKind::Slice2D), "2d");
  EXPECT_STREQ(view_name(View::Inferior), "inferior");
  try {
    parse_lut("Gray");
    FAIL() << "names are case-sensitive";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown lut 'Gray' (expected gray, inverted-gray, hot or rainbow)"),
              std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_view("front"), Error);
  EXPECT_THROW(parse_style3d("slice"), Error);
  EXPECT_THROW(parse_style2d("dvr"), Error);
  EXPECT_THROW(parse_alignment(""), Error);
  EXPECT_THROW(parse_closeup_kind("3D"), Error);
  EXPECT_THROW(alignment_normal(Alignment::Oblique), Error);
}


// Follow-up reading (format v2): two studies, each with its own volumes;
// the follow-up's transform registers all of its volumes to the baseline.
const char* kTwoTimePoints = R"({
  "closeup_session": 2,
  "timepoints": [
    {"name": "baseline", "volumes": [
      {"name": "CT", "path": "bl/ct.nii", "modality": "CT"},
      {"name": "PET", "path": "bl/pet.nii", "modality": "PT", "window": [0, 8]}]},
    {"name": "follow-up", "transform": "fu_to_bl.tfm", "volumes": [
      {"name": "FU_CT", "path": "fu/ct.nii", "modality": "CT"},
      {"name": "FU_PET", "path": "fu/pet.nii", "modality": "PT", "window": [0, 8]}]}],
  "overview": {"reference": "PET"},
  "closeups": [
    {"kind": "3d", "volumes": ["PET"], "center_mm": [10, 20, 30], "lesion": "L1"},
    {"kind": "3d", "volumes": ["FU_PET"], "center_mm": [10, 20, 30], "lesion": "L1"},
    {"kind": "2d", "volumes": ["FU_PET", "FU_CT"], "style": "fused", "center_mm": [-40, 0, 5], "lesion": "L2"}],
  "response": {"units": "SUL", "patient": "PMD", "hottest_change_pct": -48.5, "lesions": [
    {"lesion": "L1", "status": "matched", "category": "PMR",
     "baseline": {"present": true, "suvmax": 12.5, "suvpeak": 9.75, "mtv_ml": 11, "tlg": 80.25},
     "follow_up": {"present": true, "suvmax": 6.5, "suvpeak": 4.875, "mtv_ml": 9, "tlg": 30},
     "suvmax_change_pct": -48, "suvpeak_change_pct": -50, "mtv_change_pct": -18.18, "tlg_change_pct": -62.6},
    {"lesion": "L2", "status": "new", "category": "PMD",
     "baseline": {"present": false, "suvmax": 0, "suvpeak": 0, "mtv_ml": 0, "tlg": 0},
     "follow_up": {"present": true, "suvmax": 7, "suvpeak": 5, "mtv_ml": 3, "tlg": 12},
     "suvmax_change_pct": null, "suvpeak_change_pct": null, "mtv_change_pct": null, "tlg_change_pct": null}]}
})";

TEST_F(SessionTest, TwoTimePointsReadEachStudyWithItsTransform) {
  for (const char* f : {"bl/ct.nii", "bl/pet.nii", "fu/ct.nii", "fu/pet.nii", "fu_to_bl.tfm"}) touch(f);
  write_file(dir_ / "s.json", kTwoTimePoints);
  const Scene s = load_session((dir_ / "s.json").string());
  ASSERT_EQ(s.timepoints.size(), 2u);
  EXPECT_EQ(s.timepoints[0].name, "baseline");
  EXPECT_EQ(s.timepoints[1].name, "follow-up");
  EXPECT_EQ(s.timepoints[0].transform, "");
  EXPECT_EQ(s.timepoints[1].resolved_transform, (dir_ / "fu_to_bl.tfm").lexically_normal().string());
  ASSERT_EQ(s.volumes.size(), 4u);
  EXPECT_EQ(s.volumes[1].timepoint, 0u);
  EXPECT_EQ(s.volumes[1].transform, "");
  EXPECT_EQ(s.volumes[3].name, "FU_PET");
  EXPECT_EQ(s.volumes[3].timepoint, 1u);
  EXPECT_EQ(s.volumes[3].resolved_transform, s.timepoints[1].resolved_transform);
  EXPECT_EQ(closeup_timepoint(s, s.closeups[0]), 0u);
  EXPECT_EQ(closeup_timepoint(s, s.closeups[1]), 1u);
  EXPECT_EQ(find_twin(s, 0), 1);
  EXPECT_EQ(find_twin(s, 1), 0);
  EXPECT_EQ(find_twin(s, 2), -1) << "a new lesion has no twin";
  EXPECT_EQ(s.response.patient, "PMD");
  ASSERT_EQ(s.response.lesions.size(), 2u);
  const LesionChange* l1 = find_lesion(s, "L1");
  ASSERT_NE(l1, nullptr);
  EXPECT_EQ(l1->category, "PMR");
  EXPECT_NEAR(l1->baseline.suvpeak, 9.75, kTol);
  EXPECT_NEAR(*l1->suvpeak_change_pct, -50.0, kTol);
  EXPECT_FALSE(find_lesion(s, "L2")->suvpeak_change_pct.has_value());
  EXPECT_FALSE(find_lesion(s, "L2")->baseline.present);
}

TEST_F(SessionTest, TwoTimePointsRoundTripToTheSameText) {
  for (const char* f : {"bl/ct.nii", "bl/pet.nii", "fu/ct.nii", "fu/pet.nii", "fu_to_bl.tfm"}) touch(f);
  write_file(dir_ / "s.json", kTwoTimePoints);
  const Scene a = load_session((dir_ / "s.json").string());
  save_session(a, (dir_ / "copy.json").string());
  const Scene b = load_session((dir_ / "copy.json").string());
  expect_same_scene(a, b);
  ASSERT_EQ(b.timepoints.size(), 2u);
  for (size_t i = 0; i < a.volumes.size(); ++i) {
    EXPECT_EQ(a.volumes[i].timepoint, b.volumes[i].timepoint);
    EXPECT_EQ(a.volumes[i].resolved_transform, b.volumes[i].resolved_transform);
  }
  for (size_t i = 0; i < a.closeups.size(); ++i) EXPECT_EQ(a.closeups[i].lesion, b.closeups[i].lesion);
  save_session(b, (dir_ / "copy2.json").string());
  const std::string text = read_file(dir_ / "copy.json");
  EXPECT_EQ(text, read_file(dir_ / "copy2.json"));
  EXPECT_EQ(text.rfind("{\n  \"closeup_session\": 2,", 0), 0u);
  // The time point's transform is written once, not on each of its volumes.
  EXPECT_EQ(text.find("fu_to_bl.tfm"), text.rfind("fu_to_bl.tfm"));
  EXPECT_NE(text.find("\"suvpeak_change_pct\": null"), std::string::npos);
}

TEST_F(SessionTest, AVersionOneSessionStillOpensAndSavesAsVersionOne) {
  touch("ct.nii");
  write_file(dir_ / "s.json", R"({"closeup_session": 1, "volumes": [{"name": "ct", "path": "ct.nii", "modality": "CT"}],
    "closeups": [{"kind": "3d", "volumes": ["ct"], "center_mm": [1, 2, 3]}]})");
  const Scene s = load_session((dir_ / "s.json").string());
  EXPECT_TRUE(s.timepoints.empty());
  EXPECT_EQ(s.volumes[0].timepoint, 0u);
  EXPECT_TRUE(s.response.empty());
  EXPECT_EQ(find_twin(s, 0), -1);
  const std::string text = session_to_json(s, dir_.string());
  EXPECT_EQ(text.rfind("{\n  \"closeup_session\": 1,", 0), 0u);
  EXPECT_EQ(text.find("timepoints"), std::string::npos);
  EXPECT_EQ(text.find("response"), std::string::npos);
}

TEST(SessionErrors, TimePointsNameTheirKeyPath) {
  auto v2 = [](const std::string& timepoints, const std::string& extra = "") {
    return R"({"closeup_session": 2, "timepoints": )" + timepoints + extra + "}";
  };
  const std::string bl = R"({"name": "baseline", "volumes": [{"name": "CT", "path": "ct.nii", "modality": "CT"}]})";
  const std::vector<ErrorCase> cases = {
      {"timepoints in v1", R"({"closeup_session": 1, "timepoints": [], "volumes": []})", "timepoints needs \"closeup_session\": 2"},
      {"volumes in v2", v2("[" + bl + "]", R"(, "volumes": [])"), "volumes: a version-2 session lists its volumes in timepoints[].volumes"},
      {"no time point", v2("[]"), "timepoints must list at least one time point"},
      {"first with transform",
       v2(R"([{"name": "b", "transform": "t.tfm", "volumes": [{"name": "CT", "path": "ct.nii", "modality": "CT"}]}])"),
       "timepoints[0].transform: the first time point is the reference world"},
      {"name twice", v2("[" + bl + "," + bl + "]"), "timepoints[1].name: 'baseline' is already used"},
      {"volume name twice",
       v2("[" + bl + R"(, {"name": "fu", "volumes": [{"name": "CT", "path": "ct.nii", "modality": "CT"}]}])"),
       "timepoints[1].volumes[0].name: 'CT' is already used by timepoints[0].volumes[0]"},
      {"both transforms",
       v2("[" + bl + R"(, {"name": "fu", "transform": "t.tfm", "volumes": [{"name": "F", "path": "f.nii", "modality": "CT", "transform": "u.tfm"}]}])"),
       "timepoints[1].volumes[0].transform: the time point's transform applies to its volumes"},
      {"bad lesion status", v2("[" + bl + "]", R"(, "response": {"lesions": [{"lesion": "L1", "status": "better"}]})"),
       "response.lesions[0].status: unknown lesion status 'better'"},
      {"lesion twice", v2("[" + bl + "]", R"(, "response": {"lesions": [{"lesion": "L1"}, {"lesion": "L1"}]})"),
       "response.lesions[1].lesion: 'L1' is listed twice"},
  };
  for (const ErrorCase& c : cases) {
    const std::string m = error_of(c.text);
    EXPECT_NE(m.find(c.expected), std::string::npos) << c.what << ": got \"" << m << "\"";
  }
}

}  // namespace
}  // namespace closeup
