// Text runs rasterised with OpenImageIO/FreeType into a coverage layer the
// composite pass blends: channel 0 a dark halo, channel 1 the glyphs. Where
// labels go is layout/labels.h; what they say, host/frame/labels.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace closeup {

// The font every label uses (fonts-dejavu-core); OIIO has no default font.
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

// W x H x 2 bytes (halo, glyph), rows top to bottom: the runs and the
// segments (antialiased over one pixel). Throws Error when the font cannot
// be loaded.
std::vector<uint8_t> rasterize_text(int width, int height, const std::vector<TextRun>& runs,
                                    const std::vector<Segment>& segments = {});

}  // namespace closeup
