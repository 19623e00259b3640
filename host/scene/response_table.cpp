#include "host/scene/response_table.h"

#include <algorithm>
#include <cstdio>

namespace closeup {

namespace {

std::string number(double v, const char* f = "%.2f") {
  char buf[32];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string figure(const LesionFigures& f, double LesionFigures::*field, const char* format = "%.2f") {
  return f.present ? number(f.*field, format) : "-";
}

std::string change(const std::optional<double>& pct) { return pct ? number(*pct, "%+.0f%%") : "-"; }

}  // namespace

std::vector<std::vector<std::string>> response_cells(const ResponseSummary& r) {
  if (r.empty()) return {};
  const std::string u = r.units == "SUL" ? "SUL" : "SUV";
  std::vector<std::vector<std::string>> out;
  out.push_back({"lesion", "status", u + "peak BL", u + "peak FU", "change", u + "max BL", u + "max FU", "MTV BL ml",
                 "MTV FU ml", "TLG BL", "TLG FU", "PERCIST"});
  for (const LesionChange& l : r.lesions)
    out.push_back({l.lesion, l.status, figure(l.baseline, &LesionFigures::suvpeak), figure(l.follow_up, &LesionFigures::suvpeak),
                   change(l.suvpeak_change_pct), figure(l.baseline, &LesionFigures::suvmax),
                   figure(l.follow_up, &LesionFigures::suvmax), figure(l.baseline, &LesionFigures::mtv_ml, "%.1f"),
                   figure(l.follow_up, &LesionFigures::mtv_ml, "%.1f"), figure(l.baseline, &LesionFigures::tlg, "%.1f"),
                   figure(l.follow_up, &LesionFigures::tlg, "%.1f"), l.category});
  out.push_back({"patient", "hottest", "", "", change(r.hottest_change_pct), "", "", "", "", "", "", r.patient});
  return out;
}

std::vector<std::string> response_lines(const ResponseSummary& r) {
  const std::vector<std::vector<std::string>> cells = response_cells(r);
  if (cells.empty()) return {};
  std::vector<size_t> width(cells.front().size(), 0);
  for (const auto& row : cells)
    for (size_t i = 0; i < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
  std::vector<std::string> out = {"response (" + r.units + ", PERCIST 1.0): patient " + r.patient};
  for (const auto& row : cells) {
    std::string line;
    for (size_t i = 0; i < row.size(); ++i) {
      line += row[i];
      if (i + 1 < row.size()) line += std::string(width[i] - row[i].size() + 2, ' ');
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out.push_back(line);
  }
  return out;
}

}  // namespace closeup
