// The report's PDF (report.h), drawn with cairo's PDF surface.
#include <cairo-pdf.h>
#include <cairo.h>

#include <algorithm>
#include <cstdio>

#include "host/analysis/report.h"
#include "host/core/error.h"
#include "host/io/file_io.h"
#include "host/scene/response_table.h"

namespace closeup {

namespace {

constexpr double kPageW = 595.276, kPageH = 841.89;  // A4, pt
constexpr double kMargin = 40.0;

struct Pdf {
  cairo_surface_t* surface = nullptr;
  cairo_t* cr = nullptr;
  double y = kMargin;  // the next line's top
  ~Pdf() {
    if (cr) cairo_destroy(cr);
    if (surface) cairo_surface_destroy(surface);
  }
  void font(double size, bool bold) {
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
  }
  void text(double x, double baseline, const std::string& s) {
    cairo_move_to(cr, x, baseline);
    cairo_show_text(cr, s.c_str());
  }
  // Cuts `s` so that it fits in `width` pt, ending in "..." when cut.
  std::string fit(const std::string& s, double width) {
    cairo_text_extents_t e;
    cairo_text_extents(cr, s.c_str(), &e);
    if (e.x_advance <= width) return s;
    std::string t = s;
    while (!t.empty()) {
      t.pop_back();
      while (!t.empty() && (static_cast<unsigned char>(t.back()) & 0xC0) == 0x80) t.pop_back();  // whole UTF-8 characters
      cairo_text_extents(cr, (t + "...").c_str(), &e);
      if (e.x_advance <= width) return t + "...";
    }
    return "";
  }
  void need(double h) {
    if (y + h <= kPageH - kMargin) return;
    cairo_show_page(cr);
    y = kMargin;
  }
};

// The title, the session and the study's identifiers (or that they are not
// known: never a made-up patient).
void draw_header(Pdf& pdf, const ReportContent& r, double width) {
  cairo_set_source_rgb(pdf.cr, 0, 0, 0);
  pdf.font(16, true);
  pdf.text(kMargin, pdf.y + 16, r.title);
  pdf.y += 24;
  pdf.font(9, false);
  if (!r.session_name.empty()) {
    pdf.text(kMargin, pdf.y + 9, pdf.fit("Session: " + r.session_name, width));
    pdf.y += 13;
  }
  const auto fields = r.study.fields();
  if (fields.empty()) {
    pdf.text(kMargin, pdf.y + 9, "Study identifiers: not known (the volumes carry none)");
    pdf.y += 13;
  } else {
    for (const auto& [label, value] : fields) {
      pdf.font(9, true);
      pdf.text(kMargin, pdf.y + 9, label + ":");
      pdf.font(9, false);
      pdf.text(kMargin + 80, pdf.y + 9, pdf.fit(value, width - 80));
      pdf.y += 12;
    }
  }
  pdf.y += 6;
}

// The frame, as large as the page allows above `reserve` pt (cairo wants
// premultiplied BGRA; the frame is opaque-composited).
void draw_frame(Pdf& pdf, const ReportImage& frame, double width, double reserve) {
  if (frame.width <= 0 || frame.height <= 0) return;
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, frame.width, frame.height);
  cairo_surface_flush(img);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x) {
      const uint8_t* p = &frame.rgba[(size_t(y) * frame.width + x) * 4];
      uint32_t* q = reinterpret_cast<uint32_t*>(data + size_t(y) * stride) + x;
      const uint32_t a = p[3];
      *q = (a << 24) | ((p[0] * a / 255) << 16) | ((p[1] * a / 255) << 8) | (p[2] * a / 255);
    }
  cairo_surface_mark_dirty(img);
  const double room = kPageH - kMargin - pdf.y - reserve;
  const double scale = std::min(width / frame.width, room / frame.height);
  const double w = frame.width * scale, h = frame.height * scale;
  cairo_t* cr = pdf.cr;
  cairo_save(cr);
  cairo_translate(cr, kMargin + (width - w) / 2, pdf.y);
  cairo_scale(cr, scale, scale);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_GOOD);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
  pdf.y += h + 12;
}

// A table's columns: widths in pt, 0 for the one that takes the rest.
struct Table {
  std::vector<double> widths;
  double rest = 0;
  Table(std::vector<double> w, double width) : widths(std::move(w)) {
    double used = 0;
    for (double x : widths) used += x;
    rest = width - used;
  }
  void row(Pdf& pdf, const std::vector<std::string>& cells, bool bold) const {
    pdf.need(12);
    pdf.font(7.5, bold);
    double x = kMargin;
    for (size_t i = 0; i < cells.size() && i < widths.size(); ++i) {
      const double w = widths[i] > 0 ? widths[i] : rest;
      pdf.text(x, pdf.y + 8, pdf.fit(cells[i], w - 3));
      x += w;
    }
    pdf.y += 11;
  }
};

void draw_title(Pdf& pdf, const char* title) {
  pdf.need(40);
  pdf.font(11, true);
  pdf.text(kMargin, pdf.y + 11, title);
  pdf.y += 16;
}

void draw_note(Pdf& pdf, const std::string& note, double width) {
  pdf.need(24);
  pdf.font(7, false);
  pdf.y += 4;
  pdf.text(kMargin, pdf.y + 7, pdf.fit(note, width));
  pdf.y += 12;
}

// The table of closeups, in the PET's unit (SUVmax, SULmax).
void draw_closeups(Pdf& pdf, const ReportContent& r, double width) {
  std::string unit = "SUV", units = "SUV";
  for (const CloseupRow& c : r.rows)
    if (c.measured && c.q.units.suv) {
      unit = c.q.units.prefix;
      units = c.q.units.units;
      break;
    }
  const Table t({16, 22, 40, 82, 40, 42, 44, 40, 42, 0}, width);
  draw_title(pdf, "Closeups");
  t.row(pdf, {"#", "kind", "shows", "style", unit + "max", unit + "peak", unit + "mean", "MTV ml", "TLG", "annotation"},
        true);
  for (const CloseupRow& c : r.rows) {
    // An annotation on several lines shows as one.
    std::string note = row_note(c);
    if (!note.empty() && !c.annotation.empty()) note += "; ";
    note += c.annotation;
    std::replace(note.begin(), note.end(), '\n', ' ');
    t.row(pdf, {std::to_string(c.index), c.kind, c.modalities, c.style, figure_cell(c, "suvmax"),
                figure_cell(c, "suvpeak"), figure_cell(c, "suvmean"), figure_cell(c, "mtv"), figure_cell(c, "tlg"), note},
          false);
  }
  bool stored_units = false;
  for (const CloseupRow& c : r.rows) stored_units |= c.measured && !c.q.units.suv;
  draw_note(pdf, units + " figures of the lesion each closeup shows (never a physiological organ); " + unit +
                     "peak: 1 cm3 sphere; MTV, TLG: voxels at " + r.mtv_threshold + " of its " + unit + "max." +
                     (stored_units ? " A PET without an SUV factor is in its stored units." : ""),
            width);
}

// The response of a follow-up reading (host/scene/response_table.h).
void draw_response(Pdf& pdf, const ResponseSummary& response, double width) {
  const std::vector<std::vector<std::string>> cells = response_cells(response);
  if (cells.empty()) return;
  pdf.y += 6;
  draw_title(pdf, "Response (PERCIST 1.0)");
  const Table t({34, 44, 44, 44, 34, 40, 40, 44, 44, 38, 38, 0}, width);
  for (size_t i = 0; i < cells.size(); ++i) t.row(pdf, cells[i], i == 0 || i + 1 == cells.size());
  draw_note(pdf, response.units + " at each scan with its own SUV tags; BL baseline, FU follow-up (registered); " +
                     "change of the peak; patient: the hottest-lesion rule, a new lesion is PMD.",
            width);
}

}  // namespace

void write_report_pdf(const ReportContent& r, const std::string& path) {
  AtomicPath out(path);
  Pdf pdf;
  pdf.surface = cairo_pdf_surface_create(out.temp().c_str(), kPageW, kPageH);
  if (cairo_surface_status(pdf.surface) != CAIRO_STATUS_SUCCESS)
    throw Error(path + ": cannot write the PDF (" + cairo_status_to_string(cairo_surface_status(pdf.surface)) + ")");
  pdf.cr = cairo_create(pdf.surface);
  const double width = kPageW - 2 * kMargin;
  draw_header(pdf, r, width);
  draw_frame(pdf, r.frame, width, 60);
  draw_closeups(pdf, r, width);
  draw_response(pdf, r.response, width);

  cairo_show_page(pdf.cr);
  cairo_destroy(pdf.cr);
  pdf.cr = nullptr;
  cairo_surface_finish(pdf.surface);
  const cairo_status_t st = cairo_surface_status(pdf.surface);
  cairo_surface_destroy(pdf.surface);
  pdf.surface = nullptr;
  if (st != CAIRO_STATUS_SUCCESS) throw Error(path + ": cannot write the PDF (" + cairo_status_to_string(st) + ")");
  out.commit();
}

}  // namespace closeup
