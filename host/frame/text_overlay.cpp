#include "host/frame/text_overlay.h"

#include <algorithm>
#include <filesystem>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "host/core/error.h"
#include "host/frame/decoration_style.h"

namespace closeup {

const char* label_font_path() { return "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf"; }

namespace {
void check_font() {
  if (!std::filesystem::exists(label_font_path()))
    throw Error(std::string(label_font_path()) + ": label font missing (install fonts-dejavu-core)");
}
int line_count(const std::string& s) { return 1 + int(std::count(s.begin(), s.end(), '\n')); }
}  // namespace

glm::ivec2 text_box(const std::string& text, int font_px) {
  check_font();
  const OIIO::ROI r = OIIO::ImageBufAlgo::text_size(text, font_px, label_font_path());
  if (!r.defined()) return {int(text.size()) * font_px / 2, font_px * line_count(text)};
  return {r.width(), std::max(r.height(), font_px * line_count(text))};
}

std::vector<uint8_t> rasterize_text(int width, int height, const std::vector<TextRun>& runs,
                                    const std::vector<Segment>& segments) {
  std::vector<uint8_t> out(size_t(width) * height * 2, 0);
  if (runs.empty() && segments.empty()) return out;
  std::vector<float> cov(size_t(width) * height, 0.0f);
  if (!runs.empty()) {
    check_font();
    OIIO::ImageBuf buf(OIIO::ImageSpec(width, height, 1, OIIO::TypeDesc::FLOAT));
    OIIO::ImageBufAlgo::zero(buf);
    const float white[1] = {1.0f};
    for (const TextRun& r : runs) {
      // OIIO places text at its baseline: move down by the ascent (~0.8 em).
      const int x = int(std::lround(r.origin_px.x)), y = int(std::lround(r.origin_px.y + 0.8 * r.font_px));
      // A run wholly outside the image is left out: OIIO 2.4's render_text
      // asserts (an iterator over an empty region) instead of drawing
      // nothing (seen at 128x128, where labels are placed off the image).
      const glm::ivec2 box = text_box(r.text, r.font_px);
      const int x0 = int(std::floor(r.origin_px.x)), y0 = int(std::floor(r.origin_px.y));
      if (r.font_px < 1 || x0 >= width || y0 >= height || x0 + box.x <= 0 || y0 + box.y <= 0) continue;
      if (!OIIO::ImageBufAlgo::render_text(buf, x, y, r.text, r.font_px, label_font_path(), white))
        throw Error("text rendering failed: " + buf.geterror());
    }
    buf.get_pixels(OIIO::ROI(0, width, 0, height, 0, 1, 0, 1), OIIO::TypeDesc::FLOAT, cov.data());
  }
  // Segments: coverage 1 within half the width of the line, falling to 0
  // over the next pixel, at each pixel centre.
  for (const Segment& s : segments) {
    const glm::dvec2 d = s.b - s.a;
    const double len2 = glm::dot(d, d), reach = 0.5 * s.width_px + 1.0;
    const int x0 = std::max(0, int(std::floor(std::min(s.a.x, s.b.x) - reach)));
    const int x1 = std::min(width - 1, int(std::ceil(std::max(s.a.x, s.b.x) + reach)));
    const int y0 = std::max(0, int(std::floor(std::min(s.a.y, s.b.y) - reach)));
    const int y1 = std::min(height - 1, int(std::ceil(std::max(s.a.y, s.b.y) + reach)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const glm::dvec2 p(x + 0.5, y + 0.5);
        const double t = len2 > 0 ? std::clamp(glm::dot(p - s.a, d) / len2, 0.0, 1.0) : 0.0;
        const double dist = glm::length(p - (s.a + t * d));
        const float c = float(std::clamp(0.5 * s.width_px + 0.5 - dist, 0.0, 1.0));
        float& o = cov[size_t(y) * width + x];
        o = std::max(o, c);
      }
  }
  // Halo: the coverage dilated by kLabelHaloPx. Only near covered pixels
  // (elsewhere both layers stay 0): per row, the span of its coverage.
  constexpr int halo = decoration_style::kLabelHaloPx;
  std::vector<int> span0(size_t(height), width), span1(size_t(height), 0);
  for (int y = 0; y < height; ++y) {
    const float* row = &cov[size_t(y) * width];
    int x0 = 0, x1 = width;
    while (x0 < width && row[x0] == 0.0f) ++x0;
    while (x1 > x0 && row[x1 - 1] == 0.0f) --x1;
    if (x0 < x1) span0[size_t(y)] = x0, span1[size_t(y)] = x1;
  }
  for (int yy = 0; yy < height; ++yy) {
    int from = width, to = 0;
    for (int sy = std::max(0, yy - halo); sy <= std::min(height - 1, yy + halo); ++sy) {
      from = std::min(from, span0[size_t(sy)] - halo);
      to = std::max(to, span1[size_t(sy)] + halo);
    }
    for (int xx = std::max(0, from); xx < std::min(width, to); ++xx) {
      float h = 0;
      for (int dy = -halo; dy <= halo; ++dy)
        for (int dx = -halo; dx <= halo; ++dx) {
          const int sx = xx + dx, sy = yy + dy;
          if (sx < 0 || sy < 0 || sx >= width || sy >= height) continue;
          h = std::max(h, cov[size_t(sy) * width + sx]);
        }
      const size_t o = size_t(yy) * width + xx;
      out[2 * o] = uint8_t(std::clamp(h, 0.0f, 1.0f) * 255.0f + 0.5f);
      out[2 * o + 1] = uint8_t(std::clamp(cov[o], 0.0f, 1.0f) * 255.0f + 0.5f);
    }
  }
  return out;
}

}  // namespace closeup
