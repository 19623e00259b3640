// The report's PDF (report.h), drawn with cairo's PDF surface.
#include <cairo-pdf.h>
#include <cairo.h>

#include <algorithm>
#include <cstdio>

#include "host/analysis/report.h"
#include "host/core/error.h"
#include "host/io/file_io.h"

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

}  // namespace

void write_report_pdf(const ReportContent& r, const std::string& path) {
  AtomicPath out(path);
  Pdf pdf;
  pdf.surface = cairo_pdf_surface_create(out.temp().c_str(), kPageW, kPageH);
  if (cairo_surface_status(pdf.surface) != CAIRO_STATUS_SUCCESS)
    throw Error(path + ": cannot write the PDF (" + cairo_status_to_string(cairo_surface_status(pdf.surface)) + ")");
  pdf.cr = cairo_create(pdf.surface);
  cairo_t* cr = pdf.cr;
  const double width = kPageW - 2 * kMargin;

  cairo_set_source_rgb(cr, 0, 0, 0);
  pdf.font(16, true);
  pdf.text(kMargin, pdf.y + 16, r.title);
  pdf.y += 24;
  pdf.font(9, false);
  if (!r.session_name.empty()) {
    pdf.text(kMargin, pdf.y + 9, pdf.fit("Session: " + r.session_name, width));
    pdf.y += 13;
  }
  // The study, or that it is not known (never a made-up patient).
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

  // The frame, as large as the page allows (cairo wants premultiplied BGRA; the frame is opaque-composited).
  if (r.frame.width > 0 && r.frame.height > 0) {
    cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, r.frame.width, r.frame.height);
    cairo_surface_flush(img);
    unsigned char* data = cairo_image_surface_get_data(img);
    const int stride = cairo_image_surface_get_stride(img);
    for (int y = 0; y < r.frame.height; ++y)
      for (int x = 0; x < r.frame.width; ++x) {
        const uint8_t* p = &r.frame.rgba[(size_t(y) * r.frame.width + x) * 4];
        uint32_t* q = reinterpret_cast<uint32_t*>(data + size_t(y) * stride) + x;
        const uint32_t a = p[3];
        *q = (a << 24) | ((p[0] * a / 255) << 16) | ((p[1] * a / 255) << 8) | (p[2] * a / 255);
      }
    cairo_surface_mark_dirty(img);
    const double room = kPageH - kMargin - pdf.y - 60;
    const double scale = std::min(width / r.frame.width, room / r.frame.height);
    const double w = r.frame.width * scale, h = r.frame.height * scale;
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

  // The table of closeups.
  struct Column {
    const char* head;
    double width;
  };
  // The figures' names in the PET's unit (SUVmax, SULmax).
  std::string unit = "SUV", units = "SUV";
  for (const CloseupRow& c : r.rows)
    if (c.measured && c.q.units.suv) {
      unit = c.q.units.prefix;
      units = c.q.units.units;
      break;
    }
  const std::string heads[3] = {unit + "max", unit + "peak", unit + "mean"};
  const Column cols[] = {{"#", 16}, {"kind", 22}, {"shows", 40}, {"style", 82}, {heads[0].c_str(), 40},
                         {heads[1].c_str(), 42}, {heads[2].c_str(), 44}, {"MTV ml", 40}, {"TLG", 42}, {"annotation", 0}};
  double used = 0;
  for (const Column& c : cols) used += c.width;
  const double annotation_w = width - used;
  auto row = [&](const std::vector<std::string>& cells, bool bold) {
    pdf.need(12);
    pdf.font(7.5, bold);
    double x = kMargin;
    for (size_t i = 0; i < cells.size(); ++i) {
      const double w = cols[i].width > 0 ? cols[i].width : annotation_w;
      pdf.text(x, pdf.y + 8, pdf.fit(cells[i], w - 3));
      x += w;
    }
    pdf.y += 11;
  };
  pdf.need(40);
  pdf.font(11, true);
  pdf.text(kMargin, pdf.y + 11, "Closeups");
  pdf.y += 16;
  std::vector<std::string> head;
  for (const Column& c : cols) head.push_back(c.head);
  row(head, true);
  for (const CloseupRow& c : r.rows) {
    // An annotation on several lines shows as one.
    std::string note = row_note(c);
    if (!note.empty() && !c.annotation.empty()) note += "; ";
    note += c.annotation;
    std::replace(note.begin(), note.end(), '\n', ' ');
    row({std::to_string(c.index), c.kind, c.modalities, c.style, figure_cell(c, "suvmax"), figure_cell(c, "suvpeak"),
         figure_cell(c, "suvmean"), figure_cell(c, "mtv"), figure_cell(c, "tlg"), note},
        false);
  }
  pdf.need(24);
  pdf.font(7, false);
  pdf.y += 4;
  bool stored_units = false;
  for (const CloseupRow& c : r.rows) stored_units |= c.measured && !c.q.units.suv;
  const std::string note = units + " figures of the lesion each closeup shows (never a physiological organ); " + unit +
                           "peak: 1 cm3 sphere; MTV, TLG: voxels at " + r.mtv_threshold + " of its " + unit + "max." +
                           (stored_units ? " A PET without an SUV factor is in its stored units." : "");
  pdf.text(kMargin, pdf.y + 7, pdf.fit(note, width));

  cairo_show_page(cr);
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
