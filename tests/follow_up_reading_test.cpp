// The follow-up reading as a user meets it: `closeup compare` on the
// phantom's pair (half scale, its true transform given, so no registration
// runs here: registration has its own tests) writes a session of two time
// points with twins and the response; the session saves and reopens to the
// same picture; `closeup report` carries the response table; bad input gives
// one error line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "host/frame/frame.h"
#include "host/frame/scene_volumes.h"
#include "host/phantom/follow_up.h"
#include "host/phantom/phantom.h"
#include "host/scene/response_table.h"
#include "host/scene/session.h"
#include "host/scene/twins.h"
#include "tests/child_process.h"
#include "tests/test_device.h"

namespace closeup {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

ChildResult run_closeup(const fs::path& dir, const std::vector<std::string>& args) {
  static int counter = 0;
  const std::string tag = std::to_string(counter++);
  std::vector<std::string> argv{CLOSEUP_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_child(argv, {}, dir / ("stdout_" + tag + ".txt"), dir / ("stderr_" + tag + ".txt"));
}

// The phantom's lesions (follow_up.h), at their baseline centres.
constexpr double kThroat[3] = {-25, 12, 95}, kChest[3] = {78, 5, 5}, kAbdomen[3] = {-38, -10, -150};

// The phantom pair at half scale, a baseline session with a closeup on
// three lesions and one CT slice, and what `closeup compare` made of them.
struct Pair {
  fs::path dir;
  ChildResult compare;
  Pair() {
    dir = fs::temp_directory_path() / ("follow_up_reading_test_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const ChildResult ph = run_closeup(dir, {"phantom", "--out", dir.string(), "--scale", "0.5", "--follow-up"});
    EXPECT_EQ(ph.exit_code, 0) << ph.err;
    auto at = [](const double* p) {
      std::string s = "[";
      for (int i = 0; i < 3; ++i) s += (i ? ", " : "") + std::to_string(p[i]);
      return s + "]";
    };
    std::ofstream(dir / "bl.json") << R"({"closeup_session": 1, "volumes": [
        {"name": "CT", "path": "ct.nii.gz", "modality": "CT"},
        {"name": "PET", "path": "pet.nii.gz", "modality": "PT"}],
      "image": {"width": 256, "height": 256}, "overview": {"reference": "PET"},
      "closeups": [
        {"kind": "3d", "volumes": ["PET"], "style": "mip", "size_mm": 50, "center_mm": )" + at(kThroat) + R"(},
        {"kind": "3d", "volumes": ["PET", "CT"], "style": "fusion", "size_mm": 60, "center_mm": )" + at(kChest) + R"(},
        {"kind": "2d", "volumes": ["PET", "CT"], "style": "fused", "size_mm": 80, "center_mm": )" + at(kAbdomen) + R"(},
        {"kind": "2d", "volumes": ["CT"], "style": "slice", "size_mm": 120, "center_mm": [0, 0, 0]}]})";
    compare = run_closeup(dir, {"compare", (dir / "bl.json").string(), "--volume", "FU_PET=" + (dir / "fu_pet.nii.gz").string(),
                                "--volume", "FU_CT=" + (dir / "fu_ct.nii.gz").string(), "--transform",
                                (dir / "fu_true_transform.tfm").string(), "--out", (dir / "s.json").string(), "--csv",
                                (dir / "response.csv").string()});
  }
  ~Pair() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  fs::path session() const { return dir / "s.json"; }
};

Pair& pair() {
  static Pair p;
  return p;
}

int closeup_at(const Scene& s, const double* at) {
  for (size_t i = 0; i < s.closeups.size(); ++i)
    if (glm::length(s.closeups[i].center_mm - glm::dvec3(at[0], at[1], at[2])) < 1e-6 &&
        closeup_timepoint(s, s.closeups[i]) == 0)
      return int(i);
  return -1;
}

TEST(FollowUpReading, CompareWritesTwoTimePointsWithTwinsAndTheResponse) {
  const ChildResult& r = pair().compare;
  ASSERT_TRUE(r.exited);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const Scene s = load_session(pair().session().string());
  ASSERT_EQ(s.timepoints.size(), 2u);
  EXPECT_EQ(s.timepoints[1].resolved_transform, fs::absolute(pair().dir / "fu_true_transform.tfm").lexically_normal().string());
  // Each baseline closeup that shows a modality of the follow-up has a twin
  // with its camera, kind and style; the CT-only slice has one on FU_CT.
  size_t baseline = 0;
  for (size_t i = 0; i < s.closeups.size(); ++i) {
    const Closeup& c = s.closeups[i];
    if (closeup_timepoint(s, c) != 0) continue;
    ++baseline;
    const int t = find_twin(s, i);
    ASSERT_GE(t, 0) << i;
    const Closeup& w = s.closeups[size_t(t)];
    EXPECT_EQ(w.center_mm, c.center_mm);
    EXPECT_EQ(w.size_mm, c.size_mm);
    EXPECT_EQ(w.rotation, c.rotation);
    EXPECT_EQ(w.kind, c.kind);
    EXPECT_EQ(w.style3d, c.style3d);
    EXPECT_EQ(w.style2d, c.style2d);
    EXPECT_EQ(w.volumes.size(), c.volumes.size());
  }
  EXPECT_EQ(baseline, 4u);
  // One SUV scale: the follow-up PET shows the baseline PET's window.
  ASSERT_TRUE(find_volume(s, "PET")->window.has_value());
  EXPECT_EQ(find_volume(s, "FU_PET")->window, find_volume(s, "PET")->window);
  // The lesions of the truth table behind the closeups.
  const LesionChange* throat = find_lesion(s, s.closeups[size_t(closeup_at(s, kThroat))].lesion);
  const LesionChange* chest = find_lesion(s, s.closeups[size_t(closeup_at(s, kChest))].lesion);
  const LesionChange* abdomen = find_lesion(s, s.closeups[size_t(closeup_at(s, kAbdomen))].lesion);
  ASSERT_TRUE(throat && chest && abdomen);
  EXPECT_EQ(throat->status, "gone");
  EXPECT_EQ(throat->category, "CMR");
  EXPECT_EQ(chest->category, "PMR");
  EXPECT_EQ(abdomen->category, "PMD");
  EXPECT_EQ(s.response.patient, "PMD");
  // Every new lesion has a closeup of its own on the follow-up, and no twin.
  int new_lesions = 0;
  for (const LesionChange& l : s.response.lesions) {
    if (l.status != "new") continue;
    ++new_lesions;
    int found = -1;
    for (size_t i = 0; i < s.closeups.size(); ++i)
      if (s.closeups[i].lesion == l.lesion) found = int(i);
    ASSERT_GE(found, 0) << l.lesion;
    EXPECT_EQ(closeup_timepoint(s, s.closeups[size_t(found)]), 1u);
    EXPECT_EQ(find_twin(s, size_t(found)), -1);
    EXPECT_NE(response_label(s, s.closeups[size_t(found)]).find(" new PMD"), std::string::npos);
  }
  EXPECT_GE(new_lesions, 1) << "the phantom's new lesion";
  // The CSV: a header, a row per lesion of the session's table, the patient.
  const std::string csv = read_text(pair().dir / "response.csv");
  EXPECT_EQ(size_t(std::count(csv.begin(), csv.end(), '\n')), s.response.lesions.size() + 2);
  EXPECT_NE(r.out.find("patient PMD"), std::string::npos) << r.out;
}

// Renders a session as `closeup render` does: volumes from its files.
Frame render(const Scene& s) {
  FrameRenderer fr(test_context());
  return fr.render(s, load_scene_volumes(s));
}

TEST(FollowUpReading, ATwoTimePointSessionSavesAndReopensToTheSamePicture) {
  ASSERT_EQ(pair().compare.exit_code, 0);
  Scene s = load_session(pair().session().string());
  s.closeups = render(s).closeups;  // as the viewer and render --save-session save it
  // The picture of that scene, and of it saved and reopened: the same
  // (the layout goes on from the saved screen domains in both).
  const Frame a = render(s);
  const fs::path saved = pair().dir / "saved.session.json";
  save_session(s, saved.string());
  const Scene back = load_session(saved.string());
  EXPECT_EQ(session_to_json(back, pair().dir.string()), session_to_json(s, pair().dir.string()));
  const Frame b = render(back);
  ASSERT_EQ(a.rgba.size(), b.rgba.size());
  size_t differ = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) differ += a.rgba[i] != b.rgba[i];
  EXPECT_EQ(differ, 0u);
  // Both twins of the chest lesion are on screen, each a closeup of its own.
  const int chest = closeup_at(s, kChest);
  ASSERT_GE(chest, 0);
  const int twin = find_twin(s, size_t(chest));
  ASSERT_GE(twin, 0);
  ASSERT_TRUE(a.closeups[size_t(chest)].center_px && a.closeups[size_t(twin)].center_px);
  EXPECT_NE(*a.closeups[size_t(chest)].center_px, *a.closeups[size_t(twin)].center_px);
}

TEST(FollowUpReading, TheReportCarriesTheResponseTable) {
  ASSERT_EQ(pair().compare.exit_code, 0);
  const fs::path pdf = pair().dir / "r.pdf", txt = pair().dir / "r.txt";
  const ChildResult r = run_closeup(pair().dir, {"report", pair().session().string(), "--out", pdf.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  ASSERT_EQ(std::system(("pdftotext -layout '" + pdf.string() + "' '" + txt.string() + "'").c_str()), 0);
  const std::string text = read_text(txt);
  EXPECT_NE(text.find("Response (PERCIST 1.0)"), std::string::npos) << text;
  const Scene s = load_session(pair().session().string());
  for (const std::vector<std::string>& row : response_cells(s.response)) {
    const size_t at = text.find(row[0] + " ");
    ASSERT_NE(at, std::string::npos) << row[0] << "\n" << text;
    EXPECT_NE(text.find(row.back(), at), std::string::npos) << row[0];
  }
}

// Bad input: one line "closeup: error: ...", a non-zero exit.
TEST(FollowUpReading, BadInputGivesOneErrorLine) {
  ASSERT_EQ(pair().compare.exit_code, 0);
  const std::string bl = (pair().dir / "bl.json").string(), out = (pair().dir / "x.json").string();
  const std::string fu_pet = "FU_PET=" + (pair().dir / "fu_pet.nii.gz").string();
  const std::string fu_ct = "FU_CT=" + (pair().dir / "fu_ct.nii.gz").string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"compare", bl, "--volume", fu_pet, "--volume", fu_ct}, "compare needs --out SESSION.json"},
      {{"compare", bl, "--out", out}, "compare needs the follow-up as --volume"},
      {{"compare", bl, "--volume", fu_pet, "--out", out, "--transform", bl}, bl},
      {{"compare", bl, "--volume", fu_pet, "--volume", fu_ct, "--out", out, "--affine", "--transform", "t.tfm"},
       "not both"},
      {{"compare", bl, "--volume", fu_pet, "--out", out, "--transform", (pair().dir / "fu_true_transform.tfm").string()},
       "the follow-up (--volume) has no CT volume"},
      {{"compare", pair().session().string(), "--volume", fu_pet, "--volume", fu_ct, "--out", out},
       "the baseline session already holds time points"},
      {{"compare", bl, "--volume", "PET=" + (pair().dir / "fu_pet.nii.gz").string(), "--volume", fu_ct, "--out", out,
        "--transform", (pair().dir / "fu_true_transform.tfm").string()},
       "'PET' is used by the baseline and the follow-up"},
  };
  for (const auto& [args, expected] : cases) {
    const ChildResult r = run_closeup(pair().dir, args);
    EXPECT_TRUE(r.exited);
    EXPECT_NE(r.exit_code, 0) << expected;
    EXPECT_EQ(r.err.rfind("closeup: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << "want '" << expected << "' in " << r.err;
  }
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace closeup
