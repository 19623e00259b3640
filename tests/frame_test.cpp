// The whole frame: the composite's shadows and fans against the layout's
// double-precision geometry, dirty tracking (one test per pass's dirty key,
// through FrameRenderer::runs()), the layout's error boundary, and an image
// regression of the Figure-1 composite with thresholds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <set>
#include <string>

#include "host/phantom/demo_scene.h"
#include "host/core/error.h"
#include "host/frame/decorations.h"
#include "host/frame/frame.h"
#include "host/frame/frame_passes.h"
#include "host/frame/labels.h"
#include "host/frame/layout_pass.h"
#include "host/scene/closeup_geometry.h"
#include "host/scene/window_preset.h"
#include "layout/labels.h"
#include "host/frame/text_overlay.h"
#include "host/io/image_io.h"
#include "host/phantom/phantom.h"
#include "layout/fan.h"
#include "layout/shadow.h"
#include "tests/closeup_tiles.h"
#include "tests/test_device.h"
#include "tests/test_scenes.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

namespace closeup {
namespace {

namespace fs = std::filesystem;

// The largest difference of any channel of any pixel (of 255); the sizes
// must agree (checked by the caller).
int worst_channel_difference(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  int worst = 0;
  for (size_t p = 0; p < b.size(); ++p) worst = std::max(worst, std::abs(int(a[p]) - int(b[p])));
  return worst;
}

// The composite kernel alone over the given inputs (no text): the image.
// The overview is grey: its values are ov's red channel / 255, shown
// through the grey LUT over the window [0, 1].
std::vector<uint8_t> composite_image(const CuComposite& c_in, const CuDecoration& d, const std::vector<cl_uchar4>& ov,
                                     const std::vector<int>& ids, const std::vector<glm::vec4>& content) {
  ClContext& cl = test_context();
  CuComposite c = c_in;
  c.window_lo = 0.0f;
  c.window_hi = 1.0f;
  c.lut = CU_LUT_GRAY;
  const int W = c.width, H = c.height;
  const size_t n = size_t(W) * H;
  std::vector<uint8_t> text(n * 2, 0);
  std::vector<float> values(n);
  for (size_t i = 0; i < n; ++i) values[i] = float(ov[i].s[0]) / 255.0f;
  ClMem bv = cl.buffer(CL_MEM_READ_ONLY, n * 4, values.data());
  ClMem bc = cl.buffer(CL_MEM_READ_ONLY, sizeof c, &c);
  ClMem bd = cl.buffer(CL_MEM_READ_ONLY, sizeof d, &d);
  ClMem bo = cl.buffer(CL_MEM_READ_ONLY, n * 4, ov.data());
  ClMem bi = cl.buffer(CL_MEM_READ_ONLY, n * 4, ids.data());
  ClMem bk = cl.buffer(CL_MEM_READ_ONLY, n * 16, content.data());
  ClMem bt = cl.buffer(CL_MEM_READ_ONLY, n * 2, text.data());
  const cl_int4 in_image{{-1, 0, 0, 0}};  // the content from `content`, not an atlas
  ClMem bp = cl.buffer(CL_MEM_READ_ONLY, sizeof in_image, &in_image);
  ClMem ba = cl.buffer(CL_MEM_READ_ONLY, 16);
  const CuValueColour as_cast{};  // CU_COLOURS_CAST: no image keeps values here
  ClMem bvc = cl.buffer(CL_MEM_READ_ONLY, sizeof as_cast, &as_cast);
  // Each tile's decorations, as the renderer lists them.
  const DecorationTiles tiles = decoration_tiles({d}, W, H);
  ClMem bf = cl.buffer(CL_MEM_READ_ONLY, tiles.first.size() * sizeof(int), tiles.first.data());
  ClMem bl = cl.buffer(CL_MEM_READ_ONLY, std::max<size_t>(1, tiles.list.size()) * sizeof(int),
                       tiles.list.empty() ? nullptr : tiles.list.data());
  ClMem out = cl.image_rgba8(W, H);
  ClKernel k = cl.kernel("composite.cl", "", "composite");
  set_args(k.get(), bc, bd, bf, bl, bo, bv, bi, bk, bt, bp, ba, bvc, out);
  run_2d(cl, k.get(), size_t(W), size_t(H), 16, 16);
  std::vector<uint8_t> rgba(n * 4);
  cl.read_image(out, W, H, rgba.data());
  return rgba;
}

// The composite kernel alone: a white overview, one decoration with a
// shadow and a fan, no closeup content, no border, no marker, no text.
TEST(Frame, CompositeShadowAndFanMatchTheLayoutGeometry) {
  const int W = 160, H = 120;
  layout::Outline o;
  o.shape = layout::Shape::Circle;
  o.center_px = {110, 60};
  o.radius_px = 20;
  const glm::dvec2 anchor(20, 30);
  const layout::Fan fan = layout::fan_for(o, anchor);
  const layout::Shadow sh = layout::shadow_for(o, anchor, 0.3);
  const layout::Outline so = layout::shadow_outline(o, sh);
  ASSERT_TRUE(fan.visible);
  CuDecoration d{};
  d.outline = cu_float4{float(o.center_px.x), float(o.center_px.y), float(o.radius_px), 0};
  d.shadow = cu_float4{float(so.center_px.x), float(so.center_px.y), float(so.radius_px), 0};
  d.fan_a = cu_float4{float(anchor.x), float(anchor.y), float(fan.p0.x), float(fan.p0.y)};
  d.fan_b = cu_float4{float(fan.p1.x), float(fan.p1.y), 0, 0};
  d.fan_visible = 1;
  d.border_rgba = cu_float4{0, 0, 0, 0};
  d.kind = CU_KIND_3D;
  d.shadow_band_px = float(sh.band_px);
  d.shadow_alpha = 0.5f;
  d.border_px = 0;
  d.marker_px = -10;  // no marker
  d.fade = 1.0f;
  CuComposite c{};
  c.width = W;
  c.height = H;
  c.background = cu_float4{1, 1, 1, 1};
  c.fan_rgba = cu_float4{0.2f, 0.4f, 0.8f, 0.5f};
  c.text_rgba = cu_float4{1, 1, 1, 1};
  const size_t n = size_t(W) * H;
  std::vector<cl_uchar4> ov(n, cl_uchar4{{255, 255, 255, 255}});
  std::vector<int> ids(n, -1);
  std::vector<glm::vec4> content(n, glm::vec4(0));
  const std::vector<uint8_t> rgba = composite_image(c, d, ov, ids, content);
  int shadowed = 0, fanned = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const glm::dvec2 p(x + 0.5, y + 0.5);
      double r = 1, g = 1, b = 1;
      const double sa = 0.5 * layout::shadow_alpha(o, sh, p);
      r *= 1 - sa, g *= 1 - sa, b *= 1 - sa;
      const double fa = 0.5 * layout::fan_coverage(fan, p);
      r += (0.2 - r) * fa, g += (0.4 - g) * fa, b += (0.8 - b) * fa;
      const uint8_t* px = &rgba[4 * (size_t(y) * W + x)];
      EXPECT_NEAR(px[0], r * 255, 2.0) << x << "," << y;
      EXPECT_NEAR(px[2], b * 255, 2.0) << x << "," << y;
      shadowed += sa > 0.05;
      fanned += fa > 0.05;
    }
  EXPECT_GT(shadowed, 200);
  EXPECT_GT(fanned, 500);
}

// Closeups whose anchor turned behind the body fade (the rotating
// overview): the opacity follows behind_fade of the anchor's depth, and the
// composite blends content, border and fan by it over what lies beneath.
TEST(Frame, CloseupsBehindTheBodyFade) {
  EXPECT_DOUBLE_EQ(behind_fade(0.0), 1.0);
  EXPECT_DOUBLE_EQ(behind_fade(0.5), 1.0);
  EXPECT_NEAR(behind_fade(0.625), 1.0 - 0.5 * (1.0 - decoration_style::kBehindFade), 1e-12);
  EXPECT_NEAR(behind_fade(0.75), decoration_style::kBehindFade, 1e-12);
  EXPECT_NEAR(behind_fade(1.0), decoration_style::kBehindFade, 1e-12);
  DecorationInputs in;
  layout::Outline o;
  o.shape = layout::Shape::Circle;
  o.center_px = {40, 30};
  o.radius_px = 12;
  in.closeups = {{o, {5, 5}, 0.2}, {o, {5, 5}, 0.9}};
  std::vector<CuDecoration> d = make_decorations(in);
  EXPECT_EQ(d[0].fade, 1.0f);
  EXPECT_EQ(d[1].fade, 1.0f);  // not asked for: nothing fades
  in.fade_behind = true;
  EXPECT_NE(decorations_key(in), [&] { DecorationInputs j = in; j.fade_behind = false; return decorations_key(j); }());
  d = make_decorations(in);
  EXPECT_EQ(d[0].fade, 1.0f);
  EXPECT_NEAR(d[1].fade, decoration_style::kBehindFade, 1e-6);

  // The composite: a grey overview, one closeup of uniform colour, faded.
  const int W = 80, H = 60;
  CuDecoration e = d[1];
  e.shadow = cu_float4{-100, -100, 1, 0};  // no shadow
  e.fan_visible = 0;
  e.marker_px = -10;
  e.border_px = 0;
  CuComposite c{};
  c.width = W;
  c.height = H;
  c.background = cu_float4{1, 1, 1, 1};
  c.text_rgba = cu_float4{1, 1, 1, 1};
  const size_t n = size_t(W) * H;
  std::vector<cl_uchar4> ov(n, cl_uchar4{{100, 100, 100, 255}});
  std::vector<int> ids(n, -1);
  std::vector<glm::vec4> content(n, glm::vec4(1.0f, 0.0f, 0.0f, 1.0f));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (glm::length(glm::dvec2(x + 0.5, y + 0.5) - o.center_px) < o.radius_px) ids[size_t(y) * W + x] = 0;
  const std::vector<uint8_t> rgba = composite_image(c, e, ov, ids, content);
  const uint8_t* centre = &rgba[4 * (size_t(30) * W + 40)];
  const double f = decoration_style::kBehindFade, grey = 100.0 / 255.0;
  EXPECT_NEAR(centre[0], 255.0 * (grey + f * (1.0 - grey)), 1.0);  // red over grey at opacity f
  EXPECT_NEAR(centre[1], 255.0 * (1.0 - f) * grey, 1.0);
  const uint8_t* outside = &rgba[4 * (size_t(5) * W + 75)];
  EXPECT_EQ(outside[0], 100);
}


// An unchanged frame re-casts nothing; a closeup edit re-casts the
// closeups but not the overview.
TEST(Frame, DirtyTrackingSkipsWhatDidNotChange) {
  ClContext& cl = test_context();
  PhantomScene ps;
  FrameRenderer fr(cl);
  const Frame a = fr.render(ps.scene, ps.vols);
  EXPECT_TRUE(a.stats.overview_cast);
  EXPECT_TRUE(a.stats.closeups_cast);
  const Frame b = fr.render(ps.scene, ps.vols);
  EXPECT_FALSE(b.stats.overview_cast);
  EXPECT_FALSE(b.stats.closeups_cast);
  EXPECT_EQ(a.rgba, b.rgba);
  ps.scene.closeups[0].size_mm *= 0.5;  // magnify the first closeup
  const Frame c = fr.render(ps.scene, ps.vols);
  EXPECT_FALSE(c.stats.overview_cast);
  EXPECT_TRUE(c.stats.closeups_cast);
  EXPECT_NE(a.rgba, c.rgba);
  ps.scene.overview.azimuth_deg = 20;
  const Frame d = fr.render(ps.scene, ps.vols);
  EXPECT_TRUE(d.stats.overview_cast);
}

// What each pass has run, to compare two frames' worth of dirty tracking.
// Runs of each pass between two points, in frame order; compared whole, so
// a failure prints every pass.
struct Ran {
  int overview, layout, closeups, decorations, text, composite;
  bool operator==(const Ran&) const = default;
};
std::ostream& operator<<(std::ostream& o, const Ran& r) {
  return o << "{overview " << r.overview << ", layout " << r.layout << ", closeups " << r.closeups
           << ", decorations " << r.decorations << ", text " << r.text << ", composite " << r.composite << "}";
}
Ran ran_since(const PassRuns& before, const PassRuns& after) {
  return {after.overview - before.overview, after.layout - before.layout, after.closeups - before.closeups,
          after.decorations - before.decorations, after.text - before.text, after.composite - before.composite};
}

// An unchanged frame runs no pass at all, the composite included, and still
// returns the same image.
TEST(Frame, UnchangedFrameRunsNoPass) {
  ClContext& cl = test_context();
  PhantomScene ps;
  FrameRenderer fr(cl);
  const Frame a = fr.render(ps.scene, ps.vols);
  const PassRuns before = fr.runs();
  const Frame b = fr.render(ps.scene, ps.vols);
  const Ran r = ran_since(before, fr.runs());
  EXPECT_EQ(r, (Ran{0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(a.ids, b.ids);
}

// Text key: an annotation is read by the text pass only.
TEST(Frame, AnnotationEditRerunsOnlyTextAndComposite) {
  ClContext& cl = test_context();
  PhantomScene ps;
  FrameRenderer fr(cl);
  const Frame a = fr.render(ps.scene, ps.vols);
  const PassRuns before = fr.runs();
  // Short enough to keep a free place beside its closeup (a label that
  // finds none makes room: its closeup shrinks or moves, and is drawn again).
  ps.scene.closeups[0].annotation = "a longer note";
  const Frame b = fr.render(ps.scene, ps.vols);
  const Ran r = ran_since(before, fr.runs());
  EXPECT_EQ(r, (Ran{0, 0, 0, 0, 1, 1}));
  EXPECT_FALSE(b.stats.overview_cast);
  EXPECT_FALSE(b.stats.closeups_cast);
  EXPECT_EQ(b.closeups[0].annotation, "a longer note");
  EXPECT_NE(a.rgba, b.rgba);  // the new text shows
  EXPECT_EQ(a.ids, b.ids);    // and moved no closeup
  // Only the label's rows and columns are composited again, and the image
  // is the one a fresh renderer makes.
  EXPECT_GT(b.stats.composite_pixels, 0u);
  EXPECT_LT(b.stats.composite_pixels, size_t(256 * 256) / 2);  // the label's rows and columns only
  FrameRenderer fresh(cl);
  EXPECT_EQ(fresh.render(ps.scene, ps.vols).rgba, b.rgba);
}

// Closeups key: a closeup's style is read by the closeups pass only; the
// layout, the decorations and the text do not depend on it.
TEST(Frame, StyleEditRerunsOnlyCloseupsAndComposite) {
  ClContext& cl = test_context();
  PhantomScene ps;
  FrameRenderer fr(cl);
  ASSERT_EQ(ps.scene.closeups[3].kind, CloseupKind::Volume3D);
  ASSERT_NE(ps.scene.closeups[3].style3d, Style3D::Dvr);
  const Frame a = fr.render(ps.scene, ps.vols);
  const PassRuns before = fr.runs();
  ps.scene.closeups[3].style3d = Style3D::Dvr;
  const Frame b = fr.render(ps.scene, ps.vols);
  const Ran r = ran_since(before, fr.runs());
  EXPECT_EQ(r, (Ran{0, 0, 1, 0, 0, 1}));
  EXPECT_NE(a.rgba, b.rgba);
}

// Decorations key: the overview's LUT re-colours the kept overview values
// in the composite (no cast) and, through the palette, re-runs the
// decorations; the foreground (from values and window) and so the layout,
// the closeups and the labels stay. The demo's overview is
// the PET, inverted grey (light background) by default; grey makes it dark.
TEST(Frame, OverviewLutEditRecoloursAndRerunsDecorationsOnly) {
  ClContext& cl = test_context();
  PhantomScene ps;
  FrameRenderer fr(cl);
  ASSERT_EQ(ps.scene.overview.reference, "PET");
  ASSERT_FALSE(ps.scene.overview.lut.has_value());
  ASSERT_EQ(default_style(Modality::PT).lut, std::optional<Lut>(Lut::InvertedGray));
  const Frame a = fr.render(ps.scene, ps.vols);
  const PassRuns before = fr.runs();
  ps.scene.overview.lut = Lut::Gray;
  const Frame b = fr.render(ps.scene, ps.vols);
  const Ran r = ran_since(before, fr.runs());
  EXPECT_EQ(r, (Ran{0, 0, 0, 1, 0, 1}));
  EXPECT_TRUE(b.stats.overview_recoloured);
  for (size_t i = 0; i < a.closeups.size(); ++i) {
    EXPECT_NEAR(a.closeups[i].center_px->x, b.closeups[i].center_px->x, 1e-9);
    EXPECT_NEAR(a.closeups[i].center_px->y, b.closeups[i].center_px->y, 1e-9);
  }
}

// Layout key: an importance edit re-runs the layout, and everything that
// reads screen domains, but does not re-cast the overview.
TEST(Frame, ImportanceEditRerunsLayoutButNotOverview) {
  ClContext& cl = test_context();
  PhantomScene ps;
  FrameRenderer fr(cl);
  const Frame a = fr.render(ps.scene, ps.vols);
  const PassRuns before = fr.runs();
  ps.scene.closeups[1].importance = ps.scene.closeups[1].importance > 0.5 ? 0.2 : 0.9;
  const Frame b = fr.render(ps.scene, ps.vols);
  const Ran r = ran_since(before, fr.runs());
  EXPECT_EQ(r.overview, 0);
  EXPECT_EQ(r.layout, 1);
  EXPECT_EQ(r.closeups, 1);
  EXPECT_EQ(r.decorations, 1);
  EXPECT_EQ(r.text, 1);
  ASSERT_EQ(b.closeups[1].kind, CloseupKind::Slice2D);
  EXPECT_GT(std::abs(a.closeups[1].size_px->x - b.closeups[1].size_px->x), 0.5);  // px
}

// A 2D closeup's slab is as high as its rectangle's aspect makes it, so its
// PET figures follow the aspect: a new aspect makes them again (its key
// changes, and the figures do differ), a uniform scale of the rectangle
// (the layout shrinking it) keeps them.
TEST(Frame, SliceFiguresFollowTheRectanglesAspect) {
  PhantomScene ps;
  Closeup c = ps.scene.closeups[1];
  ASSERT_EQ(c.kind, CloseupKind::Slice2D);
  c.figures = std::vector<std::string>{"suvmean", "mtv"};
  c.size_px = glm::dvec2(120, 120);
  const std::string square_key = figures_key(c, ps.scene, 0);
  const std::string square = closeup_figures(c, ps.scene, ps.vols);
  c.size_px = glm::dvec2(240, 240);
  EXPECT_EQ(figures_key(c, ps.scene, 0), square_key);
  c.size_px = glm::dvec2(240, 6);  // a slab 1/40 as high: it cuts the lesion
  EXPECT_NE(figures_key(c, ps.scene, 0), square_key);
  EXPECT_NE(closeup_figures(c, ps.scene, ps.vols), square);
}

// The frame after partial re-casts (and closeups placed from their cached
// images) equals a full render of the same scene by a fresh renderer: IDs
// exactly, the image within 1/255.
void expect_same_as_full_cast(const Scene& scene, const SceneVolumes& vols, const Frame& f, const FrameOptions& fo) {
  FrameRenderer fresh(test_context());
  const Frame g = fresh.render(scene, vols, fo);
  ASSERT_EQ(f.ids, g.ids);
  ASSERT_EQ(f.rgba.size(), g.rgba.size());
  int off = 0;
  for (size_t i = 0; i < f.rgba.size(); ++i) off += std::abs(int(f.rgba[i]) - int(g.rgba[i])) > 1;
  EXPECT_EQ(off, 0);
}

// Display stage: resolved when what it reads changes (the volumes' styles,
// the closeups' own displays), before any cast; an unchanged frame and a
// layout-only edit resolve nothing. A closeup's own "auto" window (from its
// region's values) re-resolves and re-casts that closeup, not the
// overview, and the frame equals a full render.
TEST(Frame, DisplaysResolveOnlyWhenTheirInputsChange) {
  ClContext& cl = test_context();
  PhantomScene ps;
  FrameRenderer fr(cl);
  fr.render(ps.scene, ps.vols);
  const PassRuns r0 = fr.runs();
  fr.render(ps.scene, ps.vols);
  EXPECT_EQ(fr.runs().displays, r0.displays);
  ps.scene.closeups[1].importance = ps.scene.closeups[1].importance > 0.5 ? 0.2 : 0.9;
  fr.render(ps.scene, ps.vols);
  EXPECT_EQ(fr.runs().layout, r0.layout + 1);
  EXPECT_EQ(fr.runs().displays, r0.displays);
  Closeup& c = ps.scene.closeups[1];
  ASSERT_FALSE(c.volumes.empty());
  c.display[c.volumes[0]].window_preset = kAutoWindow;
  const PassRuns r1 = fr.runs();
  const Frame b = fr.render(ps.scene, ps.vols);
  EXPECT_EQ(fr.runs().displays, r1.displays + 1);
  EXPECT_EQ(fr.runs().overview, r1.overview);
  EXPECT_GT(b.stats.closeup_tiles, 0u);
  expect_same_as_full_cast(ps.scene, ps.vols, b, {});
}

// Per-closeup dirty keys: moving one closeup re-casts at most the tiles its
// old and new screen domains touch (counted; none where its image is placed
// from the atlas), changing its style at most its own tiles, deleting one at
// most the tiles it left; each time the frame equals a full render.
TEST(Frame, MovingOneCloseupRecastsOnlyItsTiles) {
  ClContext& cl = test_context();
  PhantomScene ps;
  FrameRenderer fr(cl);
  const Frame laid = fr.render(ps.scene, ps.vols);
  // From here on the closeups keep the screen domains they were given.
  ps.scene.closeups = laid.closeups;
  FrameOptions fo;
  fo.run_layout = false;
  const Frame a = fr.render(ps.scene, ps.vols, fo);
  const size_t all_tiles = tiles_of(a.closeups, 256, 256);
  ASSERT_EQ(ps.scene.closeups[0].kind, CloseupKind::Volume3D);

  const PassRuns before = fr.runs();
  const Closeup was = a.closeups[0];
  ps.scene.closeups[0].center_px = *was.center_px + glm::dvec2(-9, 13);
  const Frame b = fr.render(ps.scene, ps.vols, fo);
  const Closeup now = b.closeups[0];
  EXPECT_FALSE(b.stats.overview_cast);
  EXPECT_EQ(fr.runs().closeups - before.closeups, 1);
  EXPECT_LE(b.stats.closeup_tiles, tiles_of({was, now}, 256, 256));
  EXPECT_EQ(fr.runs().closeup_tiles - before.closeup_tiles, b.stats.closeup_tiles);
  EXPECT_LT(b.stats.closeup_tiles, all_tiles);
  EXPECT_NE(a.ids, b.ids);
  // The composite re-ran only within the box around what changed (here the
  // moved closeup's fan and its label's old and new places span most of this
  // small image), and the image still equals a full composite (below).
  EXPECT_GT(b.stats.composite_pixels, 0u);
  EXPECT_LT(b.stats.composite_pixels, size_t(256 * 256));
  expect_same_as_full_cast(ps.scene, ps.vols, b, fo);

  ps.scene.closeups[3].style3d = ps.scene.closeups[3].style3d == Style3D::Dvr ? Style3D::Mip : Style3D::Dvr;
  const Frame c = fr.render(ps.scene, ps.vols, fo);
  EXPECT_GT(c.stats.closeup_tiles, 0u);
  EXPECT_LE(c.stats.closeup_tiles, tiles_of({c.closeups[3]}, 256, 256));
  expect_same_as_full_cast(ps.scene, ps.vols, c, fo);

  // Adding a closeup (last, on top; of volumes already on the device) casts
  // its tiles; deleting it again re-casts only the tiles it covered (and
  // clears them where no other closeup is): no other closeup's ID changes.
  Closeup extra = ps.scene.closeups[0];
  extra.center_px = glm::dvec2(40, 220);
  extra.size_mm *= 0.9;  // not closeup 0's image (that one is cached)
  ps.scene.closeups.push_back(extra);
  const Frame d = fr.render(ps.scene, ps.vols, fo);
  EXPECT_GT(d.stats.closeup_tiles, 0u);
  EXPECT_LE(d.stats.closeup_tiles, tiles_of({d.closeups.back()}, 256, 256));
  expect_same_as_full_cast(ps.scene, ps.vols, d, fo);
  ps.scene.closeups.pop_back();
  const Frame d2 = fr.render(ps.scene, ps.vols, fo);
  EXPECT_LE(d2.stats.closeup_tiles, tiles_of({d.closeups.back()}, 256, 256));
  EXPECT_EQ(d2.ids, c.ids);
  expect_same_as_full_cast(ps.scene, ps.vols, d2, fo);

  // Unchanged: nothing cast.
  const Frame e = fr.render(ps.scene, ps.vols, fo);
  EXPECT_FALSE(e.stats.closeups_cast);
  EXPECT_EQ(e.stats.closeup_tiles, 0u);
}

// The layout's errors reach the user once, as an Error naming the closeup
// as the session file does.
// Labels of a small image can be placed wholly or partly off it (at
// 128x128 OIIO's render_text asserted on one wholly outside): those parts
// draw nothing and the rest is drawn as usual.
TEST(Frame, TextRunsOffTheImageDrawNothingThere) {
  const int w = 64, h = 48;
  auto coverage_in = [&](const std::vector<uint8_t>& img, int x0, int y0, int x1, int y1) {
    int n = 0;
    for (int y = std::max(0, y0); y < std::min(h, y1); ++y)
      for (int x = std::max(0, x0); x < std::min(w, x1); ++x) n += img[2 * (size_t(y) * w + x) + 1] > 0;
    return n;
  };
  const std::vector<uint8_t> inside = rasterize_text(w, h, {{"C", {8, 8}, 14}}, {});
  const std::vector<uint8_t> with_off = rasterize_text(
      w, h, {{"C", {8, 8}, 14}, {"far away", {-500, -400}, 14}, {"below", {10, 900}, 14}}, {});
  EXPECT_GT(coverage_in(inside, 8, 8, 24, 26), 10);
  EXPECT_EQ(inside, with_off);  // the runs off the image added nothing
  // Partly outside (left edge and bottom right corner): what is inside shows.
  const std::vector<uint8_t> partly = rasterize_text(w, h, {{"WW", {-6, 20}, 14}, {"MM", {56, 40}, 14}}, {});
  EXPECT_GT(coverage_in(partly, 0, 20, 12, 38), 5);
  EXPECT_GT(coverage_in(partly, 56, 40, 64, 48), 3);
}

// The glyph cache draws text as OpenImageIO's render_text (FreeType's
// rendered coverage laid over per run, pen on the baseline), the
// independent reference here: the glyph channel agrees within 1/255.
// ASCII only: OIIO 2.4 reads UTF-8 other than the glyph cache's decoder.
TEST(Frame, TextLayerGlyphsMatchOpenImageIoRenderText) {
  const int w = 160, h = 96;
  const std::vector<TextRun> runs = {{"CT+PT  3.2x\nSUVmax 7.1", {6.4, 5.0}, 14},
                                     {"R", {140, 40}, 11},
                                     {"50 mm", {20.6, 60.2}, 17},
                                     {"overlap", {60, 12}, 14}};
  const std::vector<uint8_t> layer = rasterize_text(w, h, runs);
  OIIO::ImageBuf buf(OIIO::ImageSpec(w, h, 1, OIIO::TypeDesc::FLOAT));
  OIIO::ImageBufAlgo::zero(buf);
  const float white[1] = {1.0f};
  for (const TextRun& r : runs)
    ASSERT_TRUE(OIIO::ImageBufAlgo::render_text(buf, int(std::lround(r.origin_px.x)),
                                                int(std::lround(r.origin_px.y + 0.8 * r.font_px)), r.text, r.font_px,
                                                label_font_path(), white));
  std::vector<float> ref(size_t(w) * h);
  buf.get_pixels(OIIO::ROI(0, w, 0, h, 0, 1, 0, 1), OIIO::TypeDesc::FLOAT, ref.data());
  int worst = 0, covered = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    const int want = int(std::clamp(ref[i], 0.0f, 1.0f) * 255.0f + 0.5f);
    worst = std::max(worst, std::abs(want - int(layer[2 * i + 1])));
    covered += want > 0;
  }
  EXPECT_GT(covered, 300);
  EXPECT_LE(worst, 1);
  // The text box is OIIO's text_size (at least a font size per line).
  for (const TextRun& r : runs) {
    const OIIO::ROI box = OIIO::ImageBufAlgo::text_size(r.text, r.font_px, label_font_path());
    const int lines = 1 + int(std::count(r.text.begin(), r.text.end(), '\n'));
    EXPECT_EQ(text_box(r.text, r.font_px), glm::ivec2(box.width(), std::max(box.height(), r.font_px * lines))) << r.text;
  }
}

// A text layer kept between frames re-rasterises only what changed: one
// label edited costs that label's pixels, and the layer then equals one
// made from scratch; an unchanged update redraws nothing.
TEST(Frame, TextLayerRedrawsOnlyTheChangedRun) {
  const int w = 512, h = 256;
  std::vector<TextRun> runs = {{"CT  2.0x", {20, 20}, 14}, {"PT  1.5x\nSUVmax 4.2", {300, 40}, 14},
                               {"A", {250, 2}, 11}};
  const std::vector<Segment> segs = {{{20, 200}, {120, 200}, 2.0}, {{400, 230}, {430, 190}, 1.5}};
  TextLayer layer;
  const std::vector<PixelRect> first = layer.update(w, h, runs, segs);
  ASSERT_EQ(first.size(), 1u);  // everything, at the first size
  EXPECT_TRUE(layer.update(w, h, runs, segs).empty());
  runs[1].text += " note";
  runs[0].origin_px.x += 3;
  const std::vector<PixelRect> changed = layer.update(w, h, runs, segs);
  size_t area = 0;
  for (const PixelRect& r : changed) area += size_t(r.x1 - r.x0) * size_t(r.y1 - r.y0);
  EXPECT_EQ(changed.size(), 2u);
  EXPECT_GT(area, 0u);
  EXPECT_LT(area, size_t(w) * h / 10);
  EXPECT_EQ(layer.pixels(), rasterize_text(w, h, runs, segs));
}

// Keeps a 3D and a 2D closeup of the Figure-1 scene, apart, where they are
// put (none where the scene lacks one kind).
void two_closeups_apart(Scene& s) {
  std::vector<Closeup> two;
  for (const Closeup& c : s.closeups)
    if (two.size() < 2 && (two.empty() || c.kind != two[0].kind)) two.push_back(c);
  if (two.size() != 2) {
    s.closeups.clear();
    return;
  }
  for (size_t i = 0; i < 2; ++i) {
    Closeup& c = two[i];
    c.center_px = glm::dvec2(60.0 + 130.0 * double(i), 70.0);
    if (c.kind == CloseupKind::Volume3D) c.radius_px = 36.0;
    else c.size_px = glm::dvec2(64.0, 48.0);
  }
  s.closeups = two;
}

// A closeup moved by whole pixels is not cast again: the composite places
// its cached image (closeup_atlas.h), and the frame equals a full render of
// the same layout by a fresh renderer within 1/255. A change of its content
// casts it again.
TEST(Frame, MovedCloseupIsPlacedFromItsCachedImage) {
  ClContext& cl = test_context();
  PhantomScene ps;
  Scene s = ps.scene;
  two_closeups_apart(s);
  ASSERT_EQ(s.closeups.size(), 2u);
  FrameOptions fo;
  fo.run_layout = false;
  FrameRenderer fr(cl);
  const Frame first = fr.render(s, ps.vols, fo);
  EXPECT_GT(first.stats.closeup_tiles, 0u);
  for (size_t i = 0; i < 2; ++i) {
    *s.closeups[i].center_px += glm::dvec2(7.0, 23.0 - 9.0 * double(i));
    const Frame moved = fr.render(s, ps.vols, fo);
    EXPECT_EQ(moved.stats.closeup_tiles, 0u) << "closeup " << i;
    EXPECT_GT(moved.stats.composite_pixels, 0u);
    FrameRenderer fresh(cl);
    const Frame want = fresh.render(s, ps.vols, fo);
    ASSERT_EQ(moved.rgba.size(), want.rgba.size());
    const int worst = worst_channel_difference(moved.rgba, want.rgba);
    EXPECT_LE(worst, 1) << "closeup " << i;
    EXPECT_EQ(moved.ids, want.ids);
  }
  s.closeups[0].size_mm *= 0.8;  // magnified: new content
  const Frame magnified = fr.render(s, ps.vols, fo);
  EXPECT_GT(magnified.stats.closeup_tiles, 0u);
}

// Closeups that touch or overlap are cached whole all the same: each is
// cast into its own image whatever lies over it, and the composite shows
// the one on top. Dragging either across the other casts no tile, and
// every frame equals a full render of the same layout by a fresh renderer
// within 1/255.
TEST(Frame, DraggedCloseupAmongTouchingOnesIsNotCastAgain) {
  ClContext& cl = test_context();
  PhantomScene ps;
  Scene s = ps.scene;
  two_closeups_apart(s);
  ASSERT_EQ(s.closeups.size(), 2u);
  s.closeups[1].center_px = glm::dvec2(118.0, 80.0);  // over the first one's edge
  FrameOptions fo;
  fo.run_layout = false;
  FrameRenderer fr(cl);
  const Frame first = fr.render(s, ps.vols, fo);
  EXPECT_GT(first.stats.closeup_tiles, 0u);
  const auto shows = [](const Frame& f, int id) { return std::count(f.ids.begin(), f.ids.end(), id); };
  ASSERT_GT(shows(first, 0), 0);
  ASSERT_GT(shows(first, 1), 0);
  for (int step = 0; step < 6; ++step) {
    SCOPED_TRACE("step " + std::to_string(step));
    const size_t dragged = step < 3 ? 1 : 0;  // the one on top, then the one under it
    *s.closeups[dragged].center_px += dragged == 1 ? glm::dvec2(-9.0, 3.0) : glm::dvec2(8.0, -2.0);
    const Frame moved = fr.render(s, ps.vols, fo);
    EXPECT_EQ(moved.stats.closeup_tiles, 0u);
    FrameRenderer fresh(cl);
    const Frame want = fresh.render(s, ps.vols, fo);
    ASSERT_EQ(moved.rgba.size(), want.rgba.size());
    EXPECT_EQ(moved.ids, want.ids);
    const int worst = worst_channel_difference(moved.rgba, want.rgba);
    EXPECT_LE(worst, 1);
  }
}

// A preview (FrameOptions::preview_closeups) casts the edited closeups at
// every second pixel per axis, a quarter of the tiles, the composite
// interpolating the rest; the next full frame refines them, and that frame
// equals a fresh full render of the same scene within 1/255.
TEST(Frame, PreviewThenRefineEqualsTheFullRender) {
  ClContext& cl = test_context();
  PhantomScene ps;
  // The context's packet, one ray per work-item (GPUs) and 16 (AVX-512).
  for (int packet : {0, 1, 16}) {
    SCOPED_TRACE("packet " + std::to_string(packet));
    Scene s = ps.scene;
    two_closeups_apart(s);
    ASSERT_EQ(s.closeups.size(), 2u);
    FrameOptions fo;
    fo.run_layout = false;
    FrameRenderer fr(cl, false, packet);
    fr.render(s, ps.vols, fo);
    for (Closeup& c : s.closeups) c.size_mm *= 0.8;  // magnified, both: new content
    FrameOptions moving = fo;
    moving.preview_closeups = true;
    const Frame preview = fr.render(s, ps.vols, moving);
    EXPECT_EQ(preview.stats.preview_closeups, 2);
    const Frame refined = fr.render(s, ps.vols, fo);
    EXPECT_EQ(refined.stats.preview_closeups, 0);
    EXPECT_GT(preview.stats.closeup_tiles, 0u);
    EXPECT_LT(preview.stats.closeup_tiles * 2, refined.stats.closeup_tiles);
    FrameRenderer fresh(cl, false, packet);
    const Frame want = fresh.render(s, ps.vols, fo);
    ASSERT_EQ(refined.rgba.size(), want.rgba.size());
    int worst = 0;
    double preview_err = 0;
    for (size_t p = 0; p < want.rgba.size(); ++p) {
      worst = std::max(worst, std::abs(int(refined.rgba[p]) - int(want.rgba[p])));
      preview_err += std::abs(int(preview.rgba[p]) - int(want.rgba[p]));
    }
    EXPECT_LE(worst, 1);
    EXPECT_EQ(refined.ids, want.ids);
    // The preview shows the same closeups, interpolated: near the full
    // render on average (a mean of a few levels), yet not identical to it.
    preview_err /= double(want.rgba.size());
    EXPECT_GT(preview_err, 0.0);
    EXPECT_LT(preview_err, 4.0);
    // Resting again: nothing left to refine.
    const Frame rest = fr.render(s, ps.vols, fo);
    EXPECT_EQ(rest.stats.closeup_tiles, 0u);
  }
}

// An axial slice of the CT through `at`, 60 mm wide.
Closeup axial_ct_slice(const glm::dvec3& at) {
  Closeup c;
  c.kind = CloseupKind::Slice2D;
  c.style2d = Style2D::Slice;
  c.volumes = {"CT"};
  c.alignment = Alignment::Axial;
  c.normal = alignment_normal(Alignment::Axial);
  c.center_mm = at;
  c.size_mm = 60;
  return c;
}

// Content keys by what a style reads: a change of a volume's window leaves
// the image of a DVR closeup (its colours come from its transfer function)
// and of a slice of the same volume (it keeps values, re-coloured by the
// composite); a change of the transfer function re-casts the DVR alone.
// Each time the frame equals a fresh renderer's within 1/255.
TEST(Frame, WindowEditKeepsTheImagesOfStylesThatDoNotReadIt) {
  ClContext& cl = test_context();
  PhantomScene ps;
  Scene s = ps.scene;
  const int ct = scene_index(s, "CT");
  ASSERT_GE(ct, 0);
  ASSERT_FALSE(s.volumes[size_t(ct)].tf.empty());  // its own transfer function, not one derived from the window
  const glm::dvec3 at = s.closeups.front().center_mm;
  Closeup slice = axial_ct_slice(at);
  Closeup dvr = slice;
  dvr.kind = CloseupKind::Volume3D;
  dvr.style3d = Style3D::Dvr;
  s.closeups = {dvr, slice};
  FrameRenderer fr(cl);
  fr.render(s, ps.vols);
  auto expect_fresh = [&](const Frame& got) {
    FrameRenderer fresh(cl);
    const Frame want = fresh.render(s, ps.vols);
    EXPECT_EQ(got.ids, want.ids);
    ASSERT_EQ(got.rgba.size(), want.rgba.size());
    EXPECT_LE(worst_channel_difference(got.rgba, want.rgba), 1);
  };
  s.volumes[size_t(ct)].window = glm::dvec2(-300, 500);
  const PassRuns before = fr.runs();
  const Frame b = fr.render(s, ps.vols);
  EXPECT_EQ(fr.runs().overview, before.overview);  // the overview shows the PET
  EXPECT_EQ(b.stats.closeup_tiles, 0u);
  expect_fresh(b);
  s.volumes[size_t(ct)].tf.back().a *= 0.5f;
  const Frame c = fr.render(s, ps.vols);
  EXPECT_GT(c.stats.closeup_tiles, 0u);
  EXPECT_LE(c.stats.closeup_tiles, tiles_of({c.closeups[0]}, 256, 256));
  expect_fresh(c);
}

// A change of colour alone casts nothing for the styles that show values
// through a window and a LUT: a 2D slice, a slab MIP, a fused slice of CT
// and PET and a 3D MIP keep their values in their atlas images and the
// composite colours them (shared/value_colour.h). A volume's window, a
// closeup's own window and its LUT each re-cast 0 tiles, change the
// image, and the frame equals a fresh full render within 1/255 with the
// same IDs.
TEST(Frame, WindowAndLutEditsRecolourSlicesAndMipsWithoutACast) {
  ClContext& cl = test_context();
  PhantomScene ps;
  Scene s = ps.scene;
  const int ct = scene_index(s, "CT"), pet = scene_index(s, "PET");
  ASSERT_GE(ct, 0);
  ASSERT_GE(pet, 0);
  const glm::dvec3 at = s.closeups.front().center_mm;
  Closeup slice = axial_ct_slice(at);
  slice.size_px = glm::dvec2(64, 48);
  Closeup slab = slice;
  slab.style2d = Style2D::Mip;
  slab.thickness_mm = 12;
  Closeup fused = slice;
  fused.style2d = Style2D::Fused;
  fused.volumes = {"CT", "PET"};
  Closeup mip = slice;
  mip.kind = CloseupKind::Volume3D;
  mip.style3d = Style3D::Mip;
  mip.volumes = {"PET"};
  mip.radius_px = 36;
  s.closeups = {slice, slab, fused, mip};
  const glm::dvec2 places[4] = {{50, 40}, {150, 40}, {50, 140}, {160, 150}};
  for (size_t i = 0; i < 4; ++i) s.closeups[i].center_px = places[i];
  FrameOptions fo;
  fo.run_layout = false;
  FrameRenderer fr(cl);
  Frame last = fr.render(s, ps.vols, fo);
  ASSERT_GT(last.stats.closeup_tiles, 0u);
  for (int i = 0; i < 4; ++i) ASSERT_GT(std::count(last.ids.begin(), last.ids.end(), i), 0) << "closeup " << i;
  const auto expect_recoloured = [&](const std::string& edit) {
    SCOPED_TRACE(edit);
    const Frame f = fr.render(s, ps.vols, fo);
    EXPECT_EQ(f.stats.closeup_tiles, 0u);
    EXPECT_GT(f.stats.composite_pixels, 0u);
    EXPECT_NE(f.rgba, last.rgba);
    FrameRenderer fresh(cl);
    const Frame want = fresh.render(s, ps.vols, fo);
    EXPECT_EQ(f.ids, want.ids);
    ASSERT_EQ(f.rgba.size(), want.rgba.size());
    EXPECT_LE(worst_channel_difference(f.rgba, want.rgba), 1);
    last = f;
  };
  const glm::dvec2 ct_window = s.volumes[size_t(ct)].window.value_or(glm::dvec2(-160, 240));
  s.volumes[size_t(ct)].window = ct_window + glm::dvec2(-200, 300);  // the slice, the slab and the fused CT
  expect_recoloured("CT window");
  s.closeups[3].display["PET"].window = glm::dvec2(0.5, 3.0);  // the MIP's own window
  expect_recoloured("MIP window");
  s.closeups[3].display["PET"].lut = Lut::Hot;
  expect_recoloured("MIP LUT");
  s.closeups[0].display["CT"].lut = Lut::InvertedGray;
  expect_recoloured("slice LUT");
  s.closeups[2].display["PET"].window = glm::dvec2(0.2, 2.0);  // the fused PET
  expect_recoloured("fused PET window");
}

// A change of colour alone casts nothing: the overview's window raised (or
// its LUT changed) re-colours its kept max values in the composite, and the
// frame equals a fresh renderer's within 1/255; a window whose low end
// falls below the cast's floor re-casts (values below it were skipped).
TEST(Frame, OverviewWindowEditRecoloursWithoutACast) {
  ClContext& cl = test_context();
  PhantomScene ps;
  Scene s = ps.scene;
  FrameOptions fo;
  fo.run_layout = false;  // the closeups stay put: only the overview's colours differ
  FrameRenderer fr(cl);
  const Frame a = fr.render(s, ps.vols, fo);
  auto worst_against_fresh = [&](const Frame& got) {
    FrameRenderer fresh(cl);
    const Frame want = fresh.render(s, ps.vols, fo);
    return worst_channel_difference(got.rgba, want.rgba);
  };
  // The overview's exact values (a raw re-cast): their range places the
  // windows below.
  const OverviewImage& exact = fr.overview();
  float lo = INFINITY, hi = -INFINITY;
  for (float v : exact.value)
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  ASSERT_LT(lo, hi);
  // fr.overview() re-cast with exact outputs: a raw cast serves any window.
  const int raw_runs = fr.runs().overview;
  s.overview.window = glm::dvec2(lo + 0.3 * (hi - lo), lo + 0.6 * (hi - lo));
  const Frame b = fr.render(s, ps.vols, fo);
  EXPECT_EQ(fr.runs().overview, raw_runs);
  EXPECT_TRUE(b.stats.overview_recoloured);
  EXPECT_FALSE(b.stats.overview_cast);
  EXPECT_NE(a.rgba, b.rgba);
  EXPECT_LE(worst_against_fresh(b), 1);
  // A colour-only cast at that window, then a higher floor and another
  // LUT: re-coloured; then a floor below the cast's: re-cast.
  FrameRenderer fr2(cl);
  fr2.render(s, ps.vols, fo);
  const int runs2 = fr2.runs().overview;
  s.overview.window = glm::dvec2(lo + 0.4 * (hi - lo), lo + 0.9 * (hi - lo));
  s.overview.lut = Lut::Hot;
  const Frame c = fr2.render(s, ps.vols, fo);
  EXPECT_EQ(fr2.runs().overview, runs2);
  EXPECT_TRUE(c.stats.overview_recoloured);
  EXPECT_LE(worst_against_fresh(c), 1);
  s.overview.window = glm::dvec2(lo + 0.1 * (hi - lo), lo + 0.9 * (hi - lo));
  const Frame d = fr2.render(s, ps.vols, fo);
  EXPECT_EQ(fr2.runs().overview, runs2 + 1);
  EXPECT_FALSE(d.stats.overview_recoloured);
  EXPECT_LE(worst_against_fresh(d), 1);
}

TEST(Frame, LayoutErrorNamesTheCloseup) {
  ClContext& cl = test_context();
  PhantomScene ps;
  FrameRenderer fr(cl);
  ps.scene.closeups[2].importance = 1.5;
  try {
    fr.render(ps.scene, ps.vols);
    FAIL() << "an importance of 1.5 was accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("closeups[2].importance"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

// Layout guarantees hold on the demo scene: no overlap, all inside.
TEST(Frame, DemoLayoutHasNoOverlapAndStaysInside) {
  ClContext& cl = test_context();
  PhantomScene ps;
  FrameRenderer fr(cl);
  const Frame f = fr.render(ps.scene, ps.vols);
  EXPECT_LE(f.quality.overlap_area_px2, 1e-6);
  EXPECT_EQ(f.quality.outside_image, 0);
  for (const Closeup& c : f.closeups) EXPECT_TRUE(c.center_px.has_value());
}

// The demo's labels, as the frame places them: no label pixel on the
// overview's foreground, none over another label.
TEST(Frame, DemoLabelsStayOffTheForeground) {
  ClContext& cl = test_context();
  PhantomScene ps;
  // At 512 px the demo's labels (up to ~280 px wide at the 11 px minimum
  // font) fit beside their closeups; at 256 px some cannot fit at all.
  ps.scene.image = {512, 512};
  FrameRenderer fr(cl);
  const Frame f = fr.render(ps.scene, ps.vols);
  const int W = ps.scene.image.width, H = ps.scene.image.height;
  std::vector<std::string> texts;
  std::vector<glm::dvec2> sizes;
  std::vector<layout::Outline> cs;
  layout::LabelObstacles obs;
  obs.foreground = fr.foreground().data();
  obs.threshold = kForegroundThreshold;
  for (const Closeup& c : f.closeups) {
    texts.push_back(closeup_label(c, ps.scene, ps.vols, closeup_magnification(c, f.camera)));
    sizes.push_back(glm::dvec2(text_box(texts.back(), label_font_px(W, H))));
    cs.push_back(screen_domain(c));
  }
  const std::vector<TextRun> runs = label_runs(texts, f.closeups, W, H, fr.foreground(), f.camera);
  ASSERT_EQ(runs.size(), f.closeups.size());
  std::vector<layout::PlacedLabel> placed;
  for (size_t i = 0; i < runs.size(); ++i) {
    sizes[i] = glm::dvec2(text_box(runs[i].text, label_font_px(W, H)));  // as placed: maybe wrapped
    placed.push_back({runs[i].origin_px, layout::LabelSide::Below});
  }
  EXPECT_EQ(layout::measure_labels(sizes, cs, placed, W, H, obs).foreground_px, 0);
  for (size_t i = 0; i < runs.size(); ++i)
    for (size_t j = 0; j < i; ++j) {
      const glm::dvec2 a0 = runs[i].origin_px, a1 = a0 + sizes[i], b0 = runs[j].origin_px, b1 = b0 + sizes[j];
      EXPECT_FALSE(a0.x < b1.x && a1.x > b0.x && a0.y < b1.y && a1.y > b0.y) << "label " << i << " over label " << j;
    }
}

// Image regression of the Figure-1 composite (phantom at 1/4 scale, 256^2):
// a pixel fails when a channel differs by more than 8/255; at most 0.5% of
// the pixels may fail, and none by more than 96/255. On failure the diff
// image is written next to the test binary. CLOSEUP_UPDATE_GOLDEN=1 rewrites
// the golden image.
TEST(Frame, Figure1CompositeMatchesTheGoldenImage) {
  ClContext& cl = test_context();
  PhantomScene ps;
  FrameRenderer fr(cl);
  const Frame f = fr.render(ps.scene, ps.vols);
  const char* src = std::getenv("CLOSEUP_SOURCE_DIR");
  ASSERT_NE(src, nullptr) << "CLOSEUP_SOURCE_DIR must name the source tree (ctest sets it)";
  const std::string golden = (fs::path(src) / "tests/data/golden/figure1_256.png").string();
  if (const char* up = std::getenv("CLOSEUP_UPDATE_GOLDEN"); up && std::string(up) == "1") {
    ensure_directory(fs::path(golden).parent_path().string());
    write_rgba8(golden, 256, 256, f.rgba.data());
  }
  auto in = OIIO::ImageInput::open(golden);
  ASSERT_TRUE(in) << "missing golden image " << golden;
  std::vector<uint8_t> ref(256 * 256 * 4);
  ASSERT_EQ(in->spec().width, 256);
  ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, ref.data()));
  int fails = 0, worst = 0;
  std::vector<uint8_t> diff(256 * 256 * 4, 255);
  for (size_t i = 0; i < 256 * 256; ++i) {
    int m = 0;
    for (int ch = 0; ch < 3; ++ch) m = std::max(m, std::abs(int(ref[4 * i + ch]) - int(f.rgba[4 * i + ch])));
    worst = std::max(worst, m);
    if (m > 8) ++fails;
    diff[4 * i] = diff[4 * i + 1] = diff[4 * i + 2] = uint8_t(255 - std::min(255, m * 4));
  }
  if (fails > 256 * 256 / 200 || worst > 96) {
    write_rgba8("figure1_diff.png", 256, 256, diff.data());
    write_rgba8("figure1_actual.png", 256, 256, f.rgba.data());
  }
  EXPECT_LE(fails, 256 * 256 / 200) << "worst channel difference " << worst;
  EXPECT_LE(worst, 96);
}

}  // namespace
}  // namespace closeup
