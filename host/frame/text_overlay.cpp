#include "host/frame/text_overlay.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>

#include <ft2build.h>
#include FT_FREETYPE_H

#include "host/core/error.h"
#include "host/frame/decoration_style.h"

namespace closeup {

const char* label_font_path() { return "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf"; }

namespace {

constexpr int kHalo = decoration_style::kLabelHaloPx;

// One glyph at one size as FreeType renders it (FT_LOAD_RENDER: 8-bit
// coverage), placed from the pen position on the baseline.
struct Glyph {
  int left = 0, top = 0, width = 0, rows = 0, advance = 0;
  std::vector<uint8_t> coverage;  // rows x width
  bool ok = false;                // FreeType has the glyph
};

// Every glyph the labels used, rasterised once per size: a label redrawn
// anywhere copies its glyphs from here.
class GlyphCache {
 public:
  static GlyphCache& get() {
    static GlyphCache cache;
    return cache;
  }
  const Glyph& glyph(uint32_t code, int font_px) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto key = std::make_pair(font_px, code);
    auto it = glyphs_.find(key);
    if (it != glyphs_.end()) return *it->second;
    open();
    auto g = std::make_unique<Glyph>();
    if (FT_Set_Pixel_Sizes(face_, 0, FT_UInt(font_px)) == 0 && FT_Load_Char(face_, code, FT_LOAD_RENDER) == 0) {
      const FT_GlyphSlot s = face_->glyph;
      g->left = s->bitmap_left;
      g->top = s->bitmap_top;
      g->width = int(s->bitmap.width);
      g->rows = int(s->bitmap.rows);
      g->advance = int(s->advance.x >> 6);
      g->coverage.resize(size_t(g->width) * g->rows);
      for (int j = 0; j < g->rows; ++j)
        std::memcpy(&g->coverage[size_t(j) * g->width], s->bitmap.buffer + ptrdiff_t(s->bitmap.pitch) * j,
                    size_t(g->width));
      g->ok = true;
    }
    return *glyphs_.emplace(key, std::move(g)).first->second;
  }

 private:
  void open() {
    if (face_) return;
    if (!std::filesystem::exists(label_font_path()))
      throw Error(std::string(label_font_path()) + ": label font missing (install fonts-dejavu-core)");
    if (FT_Init_FreeType(&library_) != 0) throw Error("FreeType could not be initialised");
    if (FT_New_Face(library_, label_font_path(), 0, &face_) != 0)
      throw Error(std::string(label_font_path()) + ": FreeType cannot read the label font");
  }
  std::mutex mutex_;
  FT_Library library_ = nullptr;
  FT_Face face_ = nullptr;
  std::map<std::pair<int, uint32_t>, std::unique_ptr<Glyph>> glyphs_;
};

// UTF-8 to code points (invalid bytes are skipped).
std::vector<uint32_t> code_points(const std::string& s) {
  std::vector<uint32_t> out;
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    const int n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (n == 0 || i + size_t(n) > s.size()) {
      ++i;
      continue;
    }
    uint32_t cp = n == 1 ? c : c & (0x7Fu >> n);
    for (int k = 1; k < n; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + size_t(k)]) & 0x3Fu);
    out.push_back(cp);
    i += size_t(n);
  }
  return out;
}

// A glyph of a run, at its top-left pixel.
struct Placed {
  int x, y;
  const Glyph* g;
};

// The pen walks the baseline from (x, y); a newline goes back to x one
// font size down.
std::vector<Placed> place(const std::string& text, int x, int y, int font_px) {
  std::vector<Placed> out;
  const int x_start = x;
  for (uint32_t cp : code_points(text)) {
    if (cp == '\n') {
      x = x_start;
      y += font_px;
      continue;
    }
    const Glyph& g = GlyphCache::get().glyph(cp, font_px);
    if (!g.ok) continue;
    out.push_back({x + g.left, y - g.top, &g});
    x += g.advance;
  }
  return out;
}

int line_count(const std::string& s) { return 1 + int(std::count(s.begin(), s.end(), '\n')); }

bool overlaps(const PixelRect& a, const PixelRect& b) {
  return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
}
PixelRect grown(const PixelRect& r, int m) { return {r.x0 - m, r.y0 - m, r.x1 + m, r.y1 + m}; }
PixelRect clipped(const PixelRect& r, int w, int h) {
  return {std::max(0, r.x0), std::max(0, r.y0), std::min(w, r.x1), std::min(h, r.y1)};
}
bool empty(const PixelRect& r) { return r.x0 >= r.x1 || r.y0 >= r.y1; }

// A run's baseline start: OIIO's convention the labels were placed with
// (the text box's top-left corner, the baseline about 0.8 em below it).
glm::ivec2 pen_of(const TextRun& r) {
  return {int(std::lround(r.origin_px.x)), int(std::lround(r.origin_px.y + 0.8 * r.font_px))};
}

// A run wholly off a width x height image draws nothing.
bool off_image(const TextRun& r, int width, int height) {
  const glm::ivec2 box = text_box(r.text, r.font_px);
  const int x0 = int(std::floor(r.origin_px.x)), y0 = int(std::floor(r.origin_px.y));
  return r.font_px < 1 || x0 >= width || y0 >= height || x0 + box.x <= 0 || y0 + box.y <= 0;
}

// The pixels a run's glyphs cover, halo not included (empty: none).
PixelRect glyph_bounds(const TextRun& r) {
  PixelRect b{0, 0, 0, 0};
  if (r.font_px < 1) return b;
  const glm::ivec2 pen = pen_of(r);
  bool any = false;
  for (const Placed& p : place(r.text, pen.x, pen.y, r.font_px)) {
    const PixelRect g{p.x, p.y, p.x + p.g->width, p.y + p.g->rows};
    if (empty(g)) continue;
    b = any ? PixelRect{std::min(b.x0, g.x0), std::min(b.y0, g.y0), std::max(b.x1, g.x1), std::max(b.y1, g.y1)} : g;
    any = true;
  }
  return b;
}

PixelRect segment_reach(const Segment& s) {
  const double reach = 0.5 * s.width_px + 1.0;
  return {int(std::floor(std::min(s.a.x, s.b.x) - reach)), int(std::floor(std::min(s.a.y, s.b.y) - reach)),
          int(std::ceil(std::max(s.a.x, s.b.x) + reach)) + 1, int(std::ceil(std::max(s.a.y, s.b.y) + reach)) + 1};
}

bool same(const TextRun& a, const TextRun& b) {
  return a.text == b.text && a.origin_px == b.origin_px && a.font_px == b.font_px;
}
bool same(const Segment& a, const Segment& b) { return a.a == b.a && a.b == b.b && a.width_px == b.width_px; }

// Adds to `dirty` the bounds of every item of `now` with no equal in
// `before` and of every item of `before` with no equal in `now`.
template <class T>
void changed_bounds(const std::vector<T>& before, const std::vector<PixelRect>& before_bounds,
                    const std::vector<T>& now, const std::vector<PixelRect>& now_bounds,
                    std::vector<PixelRect>& dirty) {
  auto unmatched = [&](const std::vector<T>& a, const std::vector<PixelRect>& ab, const std::vector<T>& b) {
    std::vector<bool> used(b.size(), false);
    for (size_t i = 0; i < a.size(); ++i) {
      bool found = false;
      for (size_t j = 0; j < b.size() && !found; ++j)
        if (!used[j] && same(a[i], b[j])) used[j] = found = true;
      if (!found && !empty(ab[i])) dirty.push_back(ab[i]);
    }
  };
  unmatched(now, now_bounds, before);
  unmatched(before, before_bounds, now);
}

// Merges overlapping rectangles, so that no pixel is redrawn twice.
std::vector<PixelRect> merged(std::vector<PixelRect> rects) {
  for (bool again = true; again;) {
    again = false;
    for (size_t i = 0; i < rects.size() && !again; ++i)
      for (size_t j = i + 1; j < rects.size() && !again; ++j)
        if (overlaps(rects[i], rects[j])) {
          const PixelRect& a = rects[i];
          const PixelRect& b = rects[j];
          rects[i] = {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
          rects.erase(rects.begin() + std::ptrdiff_t(j));
          again = true;
        }
  }
  return rects;
}

}  // namespace

glm::ivec2 text_box(const std::string& text, int font_px) {
  // The extent of the glyphs from the pen's start (one pixel more on the
  // right and below), at least a font size per line.
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -(1 << 30), y1 = -(1 << 30);
  for (const Placed& p : place(text, 0, 0, std::max(1, font_px))) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x + p.g->width + 1);
    y1 = std::max(y1, p.y + p.g->rows + 1);
  }
  if (x1 < x0) return {int(text.size()) * font_px / 2, font_px * line_count(text)};
  return {x1 - x0, std::max(y1 - y0, font_px * line_count(text))};
}

std::vector<PixelRect> TextLayer::update(int width, int height, const std::vector<TextRun>& runs,
                                         const std::vector<Segment>& segments) {
  std::vector<PixelRect> run_bounds, segment_bounds;
  for (const TextRun& r : runs)
    run_bounds.push_back(off_image(r, width, height) ? PixelRect{} : grown(glyph_bounds(r), kHalo + 1));
  for (const Segment& s : segments) segment_bounds.push_back(grown(segment_reach(s), kHalo + 1));
  std::vector<PixelRect> dirty;
  if (width != width_ || height != height_) {
    width_ = width;
    height_ = height;
    layer_.assign(size_t(width) * height * 2, 0);
    dirty.push_back({0, 0, width, height});
  } else {
    changed_bounds(runs_, run_bounds_, runs, run_bounds, dirty);
    changed_bounds(segments_, segment_bounds_, segments, segment_bounds, dirty);
  }
  runs_ = runs;
  segments_ = segments;
  run_bounds_ = std::move(run_bounds);
  segment_bounds_ = std::move(segment_bounds);
  std::vector<PixelRect> out;
  for (PixelRect r : merged(std::move(dirty))) {
    r = clipped(r, width, height);
    if (empty(r)) continue;
    redraw(r);
    out.push_back(r);
  }
  return out;
}

void TextLayer::redraw(const PixelRect& r) {
  // Coverage over r and the halo's reach round it: the runs in order, each
  // its glyphs set (a later glyph replaces an earlier one) and then laid
  // over what is there; the segments' lines by their maximum.
  const PixelRect c = clipped(grown(r, kHalo), width_, height_);
  const int cw = c.x1 - c.x0, ch = c.y1 - c.y0;
  std::vector<float> cov(size_t(cw) * ch, 0.0f), run;
  for (size_t i = 0; i < runs_.size(); ++i) {
    if (empty(run_bounds_[i]) || !overlaps(run_bounds_[i], c)) continue;
    const PixelRect b{std::max(c.x0, run_bounds_[i].x0), std::max(c.y0, run_bounds_[i].y0),
                      std::min(c.x1, run_bounds_[i].x1), std::min(c.y1, run_bounds_[i].y1)};
    const int bw = b.x1 - b.x0;
    run.assign(size_t(bw) * (b.y1 - b.y0), 0.0f);
    const TextRun& t = runs_[i];
    const glm::ivec2 pen = pen_of(t);
    for (const Placed& p : place(t.text, pen.x, pen.y, t.font_px))
      for (int j = std::max(0, b.y0 - p.y); j < p.g->rows && p.y + j < b.y1; ++j)
        for (int k = std::max(0, b.x0 - p.x); k < p.g->width && p.x + k < b.x1; ++k)
          run[size_t(p.y + j - b.y0) * bw + size_t(p.x + k - b.x0)] = p.g->coverage[size_t(j) * p.g->width + k] / 255.0f;
    for (int y = b.y0; y < b.y1; ++y)
      for (int x = b.x0; x < b.x1; ++x) {
        const float v = run[size_t(y - b.y0) * bw + size_t(x - b.x0)];
        float& o = cov[size_t(y - c.y0) * cw + size_t(x - c.x0)];
        o = v + (1.0f - v) * o;
      }
  }
  for (size_t i = 0; i < segments_.size(); ++i) {
    if (!overlaps(segment_bounds_[i], c)) continue;
    const Segment& s = segments_[i];
    const glm::dvec2 d = s.b - s.a;
    const double len2 = glm::dot(d, d);
    const PixelRect b = clipped(segment_reach(s), width_, height_);
    for (int y = std::max(b.y0, c.y0); y < std::min(b.y1, c.y1); ++y)
      for (int x = std::max(b.x0, c.x0); x < std::min(b.x1, c.x1); ++x) {
        const glm::dvec2 p(x + 0.5, y + 0.5);
        const double t = len2 > 0 ? std::clamp(glm::dot(p - s.a, d) / len2, 0.0, 1.0) : 0.0;
        const double dist = glm::length(p - (s.a + t * d));
        float& o = cov[size_t(y - c.y0) * cw + size_t(x - c.x0)];
        o = std::max(o, float(std::clamp(0.5 * s.width_px + 0.5 - dist, 0.0, 1.0)));
      }
  }
  // The halo: the coverage dilated by kHalo (within the image), only near
  // covered pixels (elsewhere both channels are 0): per row of `c`, the
  // span of its coverage.
  std::vector<int> span0(size_t(ch), c.x1), span1(size_t(ch), c.x0);
  for (int y = 0; y < ch; ++y) {
    const float* row = &cov[size_t(y) * cw];
    int x0 = 0, x1 = cw;
    while (x0 < cw && row[x0] == 0.0f) ++x0;
    while (x1 > x0 && row[x1 - 1] == 0.0f) --x1;
    if (x0 < x1) span0[size_t(y)] = c.x0 + x0, span1[size_t(y)] = c.x0 + x1;
  }
  for (int y = r.y0; y < r.y1; ++y) {
    std::memset(&layer_[2 * (size_t(y) * width_ + r.x0)], 0, size_t(r.x1 - r.x0) * 2);
    int from = r.x1, to = r.x0;
    for (int sy = std::max(c.y0, y - kHalo); sy <= std::min(c.y1 - 1, y + kHalo); ++sy) {
      from = std::min(from, span0[size_t(sy - c.y0)] - kHalo);
      to = std::max(to, span1[size_t(sy - c.y0)] + kHalo);
    }
    for (int x = std::max(r.x0, from); x < std::min(r.x1, to); ++x) {
      float h = 0.0f;
      for (int sy = std::max(c.y0, y - kHalo); sy <= std::min(c.y1 - 1, y + kHalo); ++sy) {
        const float* row = &cov[size_t(sy - c.y0) * cw];
        for (int sx = std::max(c.x0, x - kHalo); sx <= std::min(c.x1 - 1, x + kHalo); ++sx) h = std::max(h, row[sx - c.x0]);
      }
      const size_t o = size_t(y) * width_ + x;
      layer_[2 * o] = uint8_t(std::clamp(h, 0.0f, 1.0f) * 255.0f + 0.5f);
      layer_[2 * o + 1] = uint8_t(std::clamp(cov[size_t(y - c.y0) * cw + size_t(x - c.x0)], 0.0f, 1.0f) * 255.0f + 0.5f);
    }
  }
}

std::vector<uint8_t> rasterize_text(int width, int height, const std::vector<TextRun>& runs,
                                    const std::vector<Segment>& segments) {
  TextLayer layer;
  layer.update(width, height, runs, segments);
  return layer.pixels();
}

}  // namespace closeup
