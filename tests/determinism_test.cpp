// Determinism: the same scene on the same device renders
// the same bytes every time — fresh renderers, fresh device buffers, the
// Figure-1 scene on the phantom with every pass — and the packet widths
// agree with each other within float rounding, in every MIP mode
// (sampled, refined, exact).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "host/frame/frame.h"
#include "host/phantom/demo_scene.h"
#include "host/phantom/phantom.h"
#include "tests/test_device.h"

namespace closeup {
namespace {

struct Rendered {
  std::vector<uint8_t> rgba;
  std::vector<int> ids;
  std::vector<glm::vec4> closeup_rgba;
  OverviewImage overview;
};

Rendered render_figure1(const Phantom& ph, int packet, MipMode mip) {
  Scene scene = figure1_scene(ph, PhantomFiles{"ct.nii", "pet.nii", "mr.nii", ""});
  scene.image = {192, 160};
  scene.overview.mip = mip;
  SceneVolumes vols;
  vols.by_index.push_back(std::make_unique<Volume>(ph.ct));
  vols.by_index.push_back(std::make_unique<Volume>(ph.pet));
  vols.by_index.push_back(std::make_unique<Volume>(ph.mr));
  // A context of its own per packet width (the width is a context option).
  ClOptions o;
  o.packet = packet;
  ClContext cl(o);
  Rendered r;
  {
    FrameRenderer fr(cl);
    FrameOptions fo;
    fo.read_overview = true;
    const Frame f = fr.render(scene, vols, fo);
    r.rgba = f.rgba;
    r.ids = f.ids;
    r.closeup_rgba = fr.closeup_rgba();
    r.overview = fr.overview();
  }
  return r;
}

bool same_bytes(const void* a, const void* b, size_t n) { return std::memcmp(a, b, n) == 0; }

TEST(Determinism, SameSceneSameBytesEveryRun) {
  const Phantom ph = make_phantom(0.2);
  for (MipMode mip : {MipMode::Sampled, MipMode::Refined, MipMode::Exact}) {
  SCOPED_TRACE(mip_mode_name(mip));
  const Rendered a = render_figure1(ph, 0, mip);
  const Rendered b = render_figure1(ph, 0, mip);
  ASSERT_EQ(a.rgba.size(), size_t(192) * 160 * 4);
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(a.ids, b.ids);
  ASSERT_EQ(a.closeup_rgba.size(), b.closeup_rgba.size());
  EXPECT_TRUE(same_bytes(a.closeup_rgba.data(), b.closeup_rgba.data(), a.closeup_rgba.size() * sizeof(glm::vec4)));
  ASSERT_EQ(a.overview.value.size(), b.overview.value.size());
  // NaN misses compare unequal as floats: compare the bytes.
  EXPECT_TRUE(same_bytes(a.overview.value.data(), b.overview.value.data(), a.overview.value.size() * sizeof(float)));
  EXPECT_TRUE(same_bytes(a.overview.position.data(), b.overview.position.data(),
                         a.overview.position.size() * sizeof(glm::vec4)));
  }
}

// Different packet widths march the same lattice with the same arithmetic
// per lane, so they agree up to float contraction differences: the largest
// difference is reported and bounded.
TEST(Determinism, PacketWidthsAgree) {
  const Phantom ph = make_phantom(0.2);
  for (MipMode mip : {MipMode::Sampled, MipMode::Refined, MipMode::Exact}) {
  const Rendered base = render_figure1(ph, 1, mip);
  for (int packet : kPacketWidths) {
    if (packet == 1) continue;
    SCOPED_TRACE(std::string(mip_mode_name(mip)) + " packet " + std::to_string(packet));
    const Rendered r = render_figure1(ph, packet, mip);
    EXPECT_EQ(r.ids, base.ids) << "packet " << packet;
    double worst_value = 0, worst_colour = 0;
    for (size_t i = 0; i < base.overview.value.size(); ++i) {
      const float x = base.overview.value[i], y = r.overview.value[i];
      ASSERT_EQ(std::isnan(x), std::isnan(y)) << i;
      if (!std::isnan(x)) worst_value = std::max(worst_value, double(std::abs(x - y)));
    }
    for (size_t i = 0; i < base.closeup_rgba.size(); ++i)
      if (base.ids[i] >= 0)
        worst_colour = std::max(worst_colour, double(glm::length(glm::vec3(base.closeup_rgba[i]) -
                                                                 glm::vec3(r.closeup_rgba[i]))));
    const double range = ph.ct.max_value() - ph.ct.min_value();
    RecordProperty(std::string("max_overview_diff_") + mip_mode_name(mip) + "_packet_" + std::to_string(packet),
                   std::to_string(worst_value));
    EXPECT_LE(worst_value, 1e-3 * range);
    EXPECT_LE(worst_colour, 5e-3);
  }
  }
}

}  // namespace
}  // namespace closeup
