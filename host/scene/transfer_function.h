// Transfer functions: control points in data units -> the 256-entry RGBA
// tables the kernels read (alpha per millimetre of ray), and the defaults
// per modality derived from the data window.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "host/scene/scene.h"
#include "host/core/volume.h"

namespace closeup {

struct TfTable {
  float lo = 0, hi = 1;                 // data range covered by the entries
  std::vector<glm::vec4> entries;       // CU_TF_ENTRIES rgba
  // prefix[i]: entries before i with non-zero opacity (CU_TF_ENTRIES + 1).
  std::vector<float> prefix;
};

// Piecewise-linear table through the control points (sorted by value;
// values outside take the end points). Throws Error for an empty list.
TfTable make_tf_table(const std::vector<TfPoint>& points);

// The table's entries with opacity corrected for a step of dt_mm:
// 1 - (1 - a)^dt (kernels/shared/classify.h opacity_for_step). Samples then
// interpolate corrected entries.
std::vector<glm::vec4> step_corrected(const TfTable& t, double dt_mm);

// The variation prefix of a (step-corrected) table, CU_TF_ENTRIES + 1
// values: v[i] sums, over the entry intervals before i, a bound on how much
// the interpolated premultiplied colour (r a, g a, b a) or opacity a changes
// across the interval (the largest channel; for a product of two linear
// ramps |c0 da| + |a0 dc| + |dc da|). v[j + 1] - v[i] bounds the change over
// entries i..j: the adaptive step's test (kernels/shared/classify.h). Zero
// wherever the table is transparent.
std::vector<float> variation_prefix(const std::vector<glm::vec4>& entries);

// CT: soft tissue faint, bone opaque; PT: transparent below 20% of the
// window, then hot colours rising to opaque at the window's top; MR/other: a
// grey ramp over the window.
std::vector<TfPoint> default_tf(Modality m, glm::dvec2 window);

}  // namespace closeup
