#include "host/scene/transfer_function.h"

#include <algorithm>
#include <cmath>

#include "host/core/error.h"
#include "kernels/shared/classify.h"
#include "kernels/shared/params.h"

namespace closeup {

TfTable make_tf_table(const std::vector<TfPoint>& pts_in) {
  if (pts_in.empty()) throw Error("transfer function needs at least one control point");
  std::vector<TfPoint> pts = pts_in;
  std::stable_sort(pts.begin(), pts.end(), [](const TfPoint& a, const TfPoint& b) { return a.value < b.value; });
  TfTable t;
  t.lo = float(pts.front().value);
  t.hi = float(pts.back().value);
  if (!(t.hi > t.lo)) t.hi = t.lo + 1.0f;
  t.entries.resize(CU_TF_ENTRIES);
  for (int i = 0; i < CU_TF_ENTRIES; ++i) {
    const double v = t.lo + (t.hi - t.lo) * double(i) / (CU_TF_ENTRIES - 1);
    size_t j = 0;
    while (j + 1 < pts.size() && pts[j + 1].value < v) ++j;
    const TfPoint& a = pts[j];
    const TfPoint& b = pts[std::min(j + 1, pts.size() - 1)];
    const double w = b.value > a.value ? std::clamp((v - a.value) / (b.value - a.value), 0.0, 1.0) : 0.0;
    auto lerp = [w](float x, float y) { return float(x + (y - x) * w); };
    t.entries[size_t(i)] = {lerp(a.r, b.r), lerp(a.g, b.g), lerp(a.b, b.b), std::clamp(lerp(a.a, b.a), 0.0f, 1.0f)};
  }
  t.prefix.assign(CU_TF_ENTRIES + 1, 0.0f);
  for (int i = 0; i < CU_TF_ENTRIES; ++i) t.prefix[size_t(i) + 1] = t.prefix[size_t(i)] + (t.entries[size_t(i)].w > 0 ? 1.0f : 0.0f);
  return t;
}

std::vector<glm::vec4> step_corrected(const TfTable& t, double dt_mm) {
  std::vector<glm::vec4> out = t.entries;
  for (glm::vec4& e : out) e.w = opacity_for_step(e.w, float(dt_mm));
  return out;
}

std::vector<float> variation_prefix(const std::vector<glm::vec4>& e) {
  std::vector<float> v(e.size() + 1, 0.0f);
  double sum = 0;
  for (size_t i = 0; i + 1 < e.size(); ++i) {
    const glm::dvec4 a(e[i]), b(e[i + 1]), d = b - a;
    double change = std::fabs(d.w);
    for (int c = 0; c < 3; ++c)
      change = std::max(change, std::fabs(a[c] * d.w) + std::fabs(a.w * d[c]) + std::fabs(d[c] * d.w));
    sum += change;
    v[i + 1] = float(sum);
  }
  if (e.size() > 0) v[e.size()] = float(sum);
  return v;
}

std::vector<TfPoint> default_tf(Modality m, glm::dvec2 w) {
  const double lo = w.x, hi = w.y, span = hi - lo;
  switch (m) {
    case Modality::CT:
      return {{-1000, 0, 0, 0, 0},     {-150, 0, 0, 0, 0},       {-50, 0.85f, 0.55f, 0.45f, 0.004f},
              {100, 0.9f, 0.6f, 0.5f, 0.01f}, {180, 0.95f, 0.9f, 0.8f, 0.0f}, {250, 0.95f, 0.92f, 0.85f, 0.25f},
              {1200, 1, 1, 0.95f, 0.6f}};
    case Modality::PT:
      return {{lo, 0, 0, 0, 0},
              {lo + 0.2 * span, 0.5f, 0, 0, 0},
              {lo + 0.5 * span, 1, 0.3f, 0, 0.15f},
              {lo + 0.8 * span, 1, 0.85f, 0.2f, 0.5f},
              {hi, 1, 1, 0.8f, 0.8f}};
    default:
      return {{lo, 0, 0, 0, 0}, {lo + 0.3 * span, 0.3f, 0.3f, 0.3f, 0.0f}, {hi, 1, 1, 1, 0.3f}};
  }
}

}  // namespace closeup
