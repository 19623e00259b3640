// The quantitation table of a session: one row per closeup (its index, kind,
// modalities, style, annotation and, when it shows a PET, that PET's
// figures), printed by `closeup measure`, written as CSV and set in the
// report's table.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "host/analysis/quantitation.h"
#include "host/scene/scene.h"

namespace closeup {

struct CloseupRow {
  int index = 0;                   // in the session
  std::string kind;                // "2d", "3d"
  std::string modalities;          // "CT+PT"
  std::string style;               // "ghosting", "fused", ...
  std::string annotation;
  bool measured = false;           // it shows a PET
  Quantitation q;                  // the first PET it shows (with peak and lesion)
};

// The volume called `name` (loaded), or nullptr when it is not loaded.
using VolumeLookup = std::function<const Volume*(const std::string& name)>;

// Rows for every closeup; a PET without an SUV factor is measured in its
// stored units and warned about once (closeup::warn).
std::vector<CloseupRow> closeup_rows(const Scene& scene, const VolumeLookup& volume, const MtvThreshold& t);

// The CSV: header `closeup,kind,volume,suvmax,suvpeak,suvmean,mtv_ml,tlg,domain_suvmax`,
// one line per row: the figures of the closeup's lesion (quantify_closeup),
// then the maximum over its whole domain; empty fields for a closeup without
// a PET (or without a lesion: only physiological uptake).
std::string rows_csv(const std::vector<CloseupRow>& rows);
// The same as an aligned text table for the terminal ("-" where empty).
std::string rows_table(const std::vector<CloseupRow>& rows);

// "12.3", or "-" for a figure the row does not have (the report's cells);
// `figure` is one of kLabelFigures.
std::string figure_cell(const CloseupRow& r, const std::string& figure);
// "physiological uptake only (bladder)", "shows none of the PET" or "".
std::string row_note(const CloseupRow& r);

}  // namespace closeup
