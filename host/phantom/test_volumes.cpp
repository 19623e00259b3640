#include "host/phantom/test_volumes.h"

#include <cmath>

#include "host/phantom/random.h"

namespace closeup {

Volume ball_volume(int n, double sp, double r, float v, glm::dvec3 shift) {
  std::vector<float> data(size_t(n) * n * n);
  const double c = (n - 1) / 2.0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double d = glm::length(glm::dvec3(i, j, k) - glm::dvec3(c) - shift);
        data[(size_t(k) * n + j) * n + i] = d <= r ? v : 0.0f;
      }
  glm::dmat4 a(sp);
  a[3] = glm::dvec4(-c * sp, -c * sp, -c * sp, 1.0);
  return make_volume<float>("ball", Modality::PT, {n, n, n}, a, data.data());
}

glm::dmat4 oblique_affine(glm::dvec3 spacing, double angle_deg, glm::dvec3 origin) {
  const double a = glm::radians(angle_deg);
  glm::dmat3 r(1.0);
  r[0] = glm::normalize(glm::dvec3(std::cos(a), std::sin(a), 0.2));
  r[1] = glm::normalize(glm::cross(glm::dvec3(0.1, 0.3, 1.0), r[0]));
  r[2] = glm::cross(r[0], r[1]);
  glm::dmat4 m(1.0);
  for (int c = 0; c < 3; ++c) m[c] = glm::dvec4(r[c] * spacing[c], 0.0);
  m[3] = glm::dvec4(origin, 1.0);
  return m;
}

glm::dmat4 centred_affine(glm::dvec3 spacing, double yaw_deg, double pitch_deg, glm::dvec3 center, glm::ivec3 n) {
  const double a = glm::radians(yaw_deg), b = glm::radians(pitch_deg);
  const glm::dmat3 rz(glm::dvec3(std::cos(a), std::sin(a), 0), glm::dvec3(-std::sin(a), std::cos(a), 0), glm::dvec3(0, 0, 1));
  const glm::dmat3 rx(glm::dvec3(1, 0, 0), glm::dvec3(0, std::cos(b), std::sin(b)), glm::dvec3(0, -std::sin(b), std::cos(b)));
  const glm::dmat3 r = rz * rx;
  glm::dmat4 m(1.0);
  for (int c = 0; c < 3; ++c) m[c] = glm::dvec4(r[c] * spacing[c], 0.0);
  const glm::dvec3 half = glm::dvec3(n - 1) * 0.5;
  m[3] = glm::dvec4(center - r * (half * spacing), 1.0);
  return m;
}

Volume blob_volume(glm::ivec3 n, const glm::dmat4& affine, std::uint64_t seed) {
  SplitMix64 rng(seed);
  struct Blob {
    glm::dvec3 c;
    double s, a;
  };
  std::vector<Blob> blobs;
  for (int b = 0; b < 6; ++b) {
    Blob bl;
    bl.c.x = rng.uniform() * n.x;  // one statement each: a fixed order of draws
    bl.c.y = rng.uniform() * n.y;
    bl.c.z = rng.uniform() * n.z;
    bl.s = 1.5 + 3.0 * rng.uniform();
    bl.a = 50 + 950 * rng.uniform();
    blobs.push_back(bl);
  }
  std::vector<float> data(size_t(n.x) * n.y * n.z);
  for (int k = 0; k < n.z; ++k)
    for (int j = 0; j < n.y; ++j)
      for (int i = 0; i < n.x; ++i) {
        double v = 0;
        for (const Blob& b : blobs) {
          const glm::dvec3 d = glm::dvec3(i, j, k) - b.c;
          v += b.a * std::exp(-glm::dot(d, d) / (2 * b.s * b.s));
        }
        data[(size_t(k) * n.y + j) * n.x + i] = float(v);
      }
  return make_volume<float>("blobs", Modality::PT, n, affine, data.data());
}

double analytic_ct_at(glm::dvec3 w) {
  const double body = glm::length(w / glm::dvec3(25, 20, 22));
  const double bone = std::fabs(glm::length(w - glm::dvec3(5, 0, 0)) - 9.0);
  double hu = body < 1 ? 40.0 : -1000.0;
  if (bone < 2.0) hu = 900.0;
  return hu + 30.0 * std::sin(w.x * 0.3) * std::cos(w.y * 0.2);
}

double analytic_pet_at(glm::dvec3 w) {
  const double lesion = glm::length(w - glm::dvec3(-6, 3, 2));
  return 1000.0 + 9000.0 * std::exp(-lesion * lesion / (2 * 16.0)) + 300.0 * std::sin(w.z * 0.25);
}

}  // namespace closeup
