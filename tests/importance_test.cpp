// Importance stays the source of a closeup's screen size (paper section
// 3.2): after a session is saved with its laid-out sizes and
// reopened, an unpinned closeup's size still follows its importance; only a
// pinned one keeps the size it was saved with. Runs the frame's layout pass
// on a plain foreground mask (no OpenCL).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "host/frame/layout_pass.h"
#include "host/scene/camera.h"
#include "host/scene/session.h"
#include "layout/layout.h"

using namespace closeup;

namespace {

constexpr int kSide = 512;

// Two small closeups far apart on an empty overview: no crowding, so the
// layout gives each exactly size_for_importance.
Scene two_closeups() {
  Scene s;
  s.image = {kSide, kSide};
  VolumeStyle v;
  v.name = "CT";
  v.path = v.resolved_path = "/nonexistent/ct.nii";
  v.modality = Modality::CT;
  fill_style_defaults(v);
  s.volumes = {v};
  s.overview.reference = "CT";
  Closeup a;
  a.kind = CloseupKind::Volume3D;
  a.volumes = {"CT"};
  a.center_mm = {-60, 0, 40};
  a.importance = 0.2;
  Closeup b = a;
  b.kind = CloseupKind::Slice2D;
  b.center_mm = {60, 0, -40};
  b.importance = 0.3;
  s.closeups = {a, b};
  return s;
}

OverviewCamera camera_for(const Scene& s) {
  // A 200 mm cube about the origin as the reference volume's box.
  const glm::dmat4 i2w = glm::dmat4(glm::dvec4(2, 0, 0, 0), glm::dvec4(0, 2, 0, 0), glm::dvec4(0, 0, 2, 0),
                                    glm::dvec4(-99, -99, -99, 1));
  Volume ref;
  ref.dims = {100, 100, 100};
  ref.index_to_world = i2w;
  return make_overview_camera(s.overview, ref, s.image.width, s.image.height);
}

LaidOut run(const Scene& s, const OverviewCamera& cam, const std::vector<uint8_t>& fg) {
  return lay_out(LayoutPassInput{&s, &cam, &fg, true});
}

double diameter(const Closeup& c, const ScreenDomain& d) {
  if (c.kind == CloseupKind::Volume3D) return 2.0 * *d.radius_px;
  // A rectangle has the circle's area (layout.h).
  return std::sqrt(4.0 * d.size_px->x * d.size_px->y / M_PI);
}

// Saves the scene with the laid-out screen domains and reads it back, as
// `closeup render --save-session` and a later `closeup render` do.
Scene saved_and_reopened(Scene s, const LaidOut& l) {
  s.closeups = with_screen_domains(s.closeups, l);
  return parse_session(session_to_json(s, ""), "", "reopened.json", false);
}

}  // namespace

TEST(Importance, SizeFollowsImportanceAfterReopen) {
  const Scene s = two_closeups();
  const OverviewCamera cam = camera_for(s);
  const std::vector<uint8_t> fg(size_t(kSide) * kSide, 0);
  const LaidOut first = run(s, cam, fg);
  layout::Params p;  // the size range the scene gives the layout
  p.min_size_frac = s.layout.min_size_frac;
  p.max_size_frac = s.layout.max_size_frac;
  for (size_t i = 0; i < 2; ++i)
    EXPECT_NEAR(diameter(s.closeups[i], first.screen_domains[i]),
                layout::size_for_importance(s.closeups[i].importance, kSide, kSide, p), 1e-6)
        << "closeups[" << i << "]";

  Scene reopened = saved_and_reopened(s, first);
  ASSERT_TRUE(reopened.closeups[0].radius_px.has_value());  // the saved size is in the file
  ASSERT_TRUE(reopened.closeups[1].size_px.has_value());
  reopened.closeups[0].importance = 0.9;
  reopened.closeups[1].importance = 1.0;
  const LaidOut second = run(reopened, cam, fg);
  for (size_t i = 0; i < 2; ++i) {
    const double want = layout::size_for_importance(reopened.closeups[i].importance, kSide, kSide, p);
    EXPECT_NEAR(diameter(reopened.closeups[i], second.screen_domains[i]), want, 1e-6) << "closeups[" << i << "]";
    EXPECT_GT(want, 1.5 * diameter(s.closeups[i], first.screen_domains[i]));  // the change is not small
  }
  // A 2D closeup keeps the aspect it was saved with.
  const glm::dvec2 a = *first.screen_domains[1].size_px, b = *second.screen_domains[1].size_px;
  EXPECT_NEAR(a.x / a.y, b.x / b.y, 1e-9);
}

TEST(Importance, PinnedCloseupsKeepTheirSavedSize) {
  Scene s = two_closeups();
  const OverviewCamera cam = camera_for(s);
  const std::vector<uint8_t> fg(size_t(kSide) * kSide, 0);
  const LaidOut first = run(s, cam, fg);
  Scene reopened = saved_and_reopened(s, first);
  for (Closeup& c : reopened.closeups) {
    c.pinned = true;
    c.importance = 1.0;
  }
  const LaidOut second = run(reopened, cam, fg);
  EXPECT_NEAR(*second.screen_domains[0].radius_px, *first.screen_domains[0].radius_px, 1e-9);
  EXPECT_NEAR(second.screen_domains[1].size_px->x, first.screen_domains[1].size_px->x, 1e-9);
  EXPECT_NEAR(second.screen_domains[1].size_px->y, first.screen_domains[1].size_px->y, 1e-9);
  // And its place.
  EXPECT_NEAR(second.screen_domains[0].center_px->x, first.screen_domains[0].center_px->x, 1e-9);
}

// A laid-out closeup carries the squeeze its layout gave it into the next
// one (so adding a closeup moves the others little), until its size follows
// its importance again (the viewer drops the screen size on an importance
// change): then it is back at size_for_importance.
TEST(Importance, AReLayoutStartsFromTheSqueezeItLeft) {
  Scene s = two_closeups();
  const OverviewCamera cam = camera_for(s);
  const std::vector<uint8_t> fg(size_t(kSide) * kSide, 0);
  const LaidOut first = run(s, cam, fg);
  EXPECT_NEAR(first.screen_domains[0].squeeze, 1.0, 1e-9);  // room for both: no squeeze
  s.closeups = with_screen_domains(s.closeups, first);
  s.closeups[0].squeeze = 0.7;  // as a crowded layout would have left it
  const std::string key_before = layout_key(LayoutPassInput{&s, &cam, &fg, true}, 0);
  const LaidOut second = run(s, cam, fg);
  EXPECT_NEAR(*second.screen_domains[0].radius_px, 0.7 * *first.screen_domains[0].radius_px, 1e-6);
  EXPECT_NEAR(second.screen_domains[0].squeeze, 0.7, 1e-9);
  s.closeups[0].squeeze = 0.5;
  EXPECT_NE(layout_key(LayoutPassInput{&s, &cam, &fg, true}, 0), key_before);  // the pass sees the squeeze
  s.closeups[0].radius_px.reset();  // its size follows its importance again
  const LaidOut third = run(s, cam, fg);
  EXPECT_NEAR(*third.screen_domains[0].radius_px, *first.screen_domains[0].radius_px, 1e-6);
  EXPECT_NEAR(third.screen_domains[0].squeeze, 1.0, 1e-9);
}
