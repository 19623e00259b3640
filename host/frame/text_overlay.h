// The text layer the composite pass blends: channel 0 a dark halo, channel
// 1 the glyphs, for text runs and line segments. Glyphs come from a cache
// (FreeType, each glyph rasterised once per size), and the layer is kept
// between frames: an update re-rasterises only the pixels of the runs and
// segments that changed. Where labels go is layout/labels.h; what they say,
// host/frame/labels.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace closeup {

// The font every label uses (fonts-dejavu-core).
const char* label_font_path();

struct TextRun {
  std::string text;         // may hold '\n' for several lines
  glm::dvec2 origin_px;     // top-left corner of the text box
  int font_px = 14;
};

// A straight line drawn like text (glyph colour, with the halo): scale bars
// and axis triads (orientation.h).
struct Segment {
  glm::dvec2 a, b;          // end points, px (y down)
  double width_px = 2.0;
};

// Size (w, h) in px of a run's text box.
glm::ivec2 text_box(const std::string& text, int font_px);

// Pixels [x0, x1) x [y0, y1).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

class TextLayer {
 public:
  // Makes the layer show these runs and segments (antialiased over one
  // pixel), re-rasterising only where a run or segment that changed was or
  // is now (everything at a new size). Returns those rectangles, clipped to
  // the image. Throws Error when the font cannot be loaded.
  std::vector<PixelRect> update(int width, int height, const std::vector<TextRun>& runs,
                                const std::vector<Segment>& segments);
  // width x height x 2 bytes (halo, glyph), rows top to bottom.
  const std::vector<uint8_t>& pixels() const { return layer_; }

 private:
  // Recomputes the layer inside `r` from every run and segment.
  void redraw(const PixelRect& r);

  int width_ = 0, height_ = 0;
  std::vector<uint8_t> layer_;
  std::vector<TextRun> runs_;
  std::vector<Segment> segments_;
  std::vector<PixelRect> run_bounds_, segment_bounds_;  // what each can touch, halo included
};

// The layer of these runs and segments alone (a TextLayer's first update).
std::vector<uint8_t> rasterize_text(int width, int height, const std::vector<TextRun>& runs,
                                    const std::vector<Segment>& segments = {});

}  // namespace closeup
