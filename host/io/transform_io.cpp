#include "host/io/transform_io.h"


#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "host/core/error.h"
#include "host/io/file_io.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

// A snippet of file text for a message (see printable_snippet).
std::string snippet(const std::string& s, size_t n = 40) { return printable_snippet(s, n); }

// LPS <-> RAS: negate x and y (docs/design.md). Its own inverse.
const glm::dmat4 kLpsToRas(glm::dvec4(-1, 0, 0, 0), glm::dvec4(0, -1, 0, 0), glm::dvec4(0, 0, 1, 0),
                           glm::dvec4(0, 0, 0, 1));

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace((unsigned char)s[a])) ++a;
  while (b > a && std::isspace((unsigned char)s[b - 1])) --b;
  return s.substr(a, b - a);
}

bool parse_number(const std::string& t, double& out) {
  if (t.empty()) return false;
  char* end = nullptr;
  out = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size();
}

void check_matrix(const glm::dmat4& m, const std::string& source, const std::string& what) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) throw Error(source + ": " + what + " is not finite");
  const double det = glm::determinant(glm::dmat3(m));
  double scale = 0.0;
  for (int c = 0; c < 3; ++c) scale = std::max(scale, glm::length(glm::dvec3(m[c])));
  if (!std::isfinite(det) || !(std::fabs(det) > 1e-12 * scale * scale * scale) || scale == 0.0)
    throw Error(source + ": " + what + " is singular");
}

glm::dmat3 rotation_x(double a) {
  const double c = std::cos(a), s = std::sin(a);
  glm::dmat3 r(1.0);
  r[1][1] = c; r[2][1] = -s;
  r[1][2] = s; r[2][2] = c;
  return r;
}
glm::dmat3 rotation_y(double a) {
  const double c = std::cos(a), s = std::sin(a);
  glm::dmat3 r(1.0);
  r[0][0] = c; r[2][0] = s;
  r[0][2] = -s; r[2][2] = c;
  return r;
}
glm::dmat3 rotation_z(double a) {
  const double c = std::cos(a), s = std::sin(a);
  glm::dmat3 r(1.0);
  r[0][0] = c; r[1][0] = -s;
  r[0][1] = s; r[1][1] = c;
  return r;
}

// ITK's Versor: the vector part (x, y, z) of a unit quaternion, w >= 0.
glm::dmat3 versor_matrix(double x, double y, double z, const std::string& where) {
  const double n2 = x * x + y * y + z * z;
  if (!(n2 <= 1.0 + 1e-9)) throw Error(where + ": versor (" + std::to_string(x) + ", " + std::to_string(y) + ", " +
                                       std::to_string(z) + ") is longer than 1");
  const double w = std::sqrt(std::max(0.0, 1.0 - n2));
  glm::dmat3 r;
  // Row-major entries written into glm's [col][row].
  r[0][0] = 1 - 2 * (y * y + z * z); r[1][0] = 2 * (x * y - z * w);     r[2][0] = 2 * (x * z + y * w);
  r[0][1] = 2 * (x * y + z * w);     r[1][1] = 1 - 2 * (x * x + z * z); r[2][1] = 2 * (y * z - x * w);
  r[0][2] = 2 * (x * z - y * w);     r[1][2] = 2 * (y * z + x * w);     r[2][2] = 1 - 2 * (x * x + y * y);
  return r;
}

// y = A (x - c) + c + t as a 4x4.
glm::dmat4 matrix_offset(const glm::dmat3& a, glm::dvec3 t, glm::dvec3 c) {
  glm::dmat4 m(a);
  m[3] = glm::dvec4(t + c - a * c, 1.0);
  return m;
}

glm::dmat4 parse_plain(const std::string& text, const std::string& source) {
  std::vector<double> v;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    for (char& c : line)
      if (c == ',' || c == ';' || c == '[' || c == ']') c = ' ';
    std::istringstream words(line);
    std::string w;
    while (words >> w) {
      double d;
      if (!parse_number(w, d))
        throw Error(source + ":" + std::to_string(line_no) + ": '" + snippet(w, 40) + "' is not a number");
      v.push_back(d);
      if (v.size() > 16) throw Error(source + ": more than 16 numbers (expected a 4x4 matrix)");
    }
  }
  if (v.size() != 16)
    throw Error(source + ": holds " + std::to_string(v.size()) + " numbers, expected 16 (a row-major 4x4 matrix)");
  glm::dmat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[c][r] = v[r * 4 + c];
  for (int c = 0; c < 4; ++c)
    if (!std::isfinite(m[c][3])) throw Error(source + ": matrix is not finite");
  if (std::fabs(m[0][3]) > 1e-9 || std::fabs(m[1][3]) > 1e-9 || std::fabs(m[2][3]) > 1e-9 ||
      std::fabs(m[3][3] - 1.0) > 1e-9)
    throw Error(source + ": the last row must be 0 0 0 1 (an affine transform)");
  m[0][3] = m[1][3] = m[2][3] = 0.0;
  m[3][3] = 1.0;
  check_matrix(m, source, "matrix");
  return m;
}

struct ItkEntry {
  int line = 0;
  std::string type;
  std::vector<double> parameters, fixed;
  bool has_parameters = false;
};

std::vector<double> parse_list(const std::string& s, const std::string& where) {
  std::vector<double> out;
  std::istringstream in(s);
  std::string w;
  while (in >> w) {
    double d;
    if (!parse_number(w, d)) throw Error(where + ": '" + snippet(w, 40) + "' is not a number");
    out.push_back(d);
    if (out.size() > 4096) throw Error(where + ": too many numbers for a linear transform");
  }
  return out;
}

glm::dmat4 parse_itk(const std::string& text, const std::string& source) {
  std::vector<ItkEntry> entries;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const size_t colon = t.find(':');
    if (colon == std::string::npos)
      throw Error(source + ":" + std::to_string(line_no) + ": expected 'Key: values', got '" + snippet(t, 40) + "'");
    const std::string key = trim(t.substr(0, colon)), value = trim(t.substr(colon + 1));
    const std::string where = source + ":" + std::to_string(line_no);
    if (key == "Transform") {
      entries.push_back(ItkEntry{line_no, value, {}, {}, false});
      if (entries.size() > 64) throw Error(where + ": too many transforms");
    } else if (key == "Parameters" || key == "FixedParameters") {
      if (entries.empty()) throw Error(where + ": " + key + " before any Transform line");
      if (key == "Parameters") {
        entries.back().parameters = parse_list(value, where);
        entries.back().has_parameters = true;
      } else {
        entries.back().fixed = parse_list(value, where);
      }
    } else {
      throw Error(where + ": unknown key '" + snippet(key, 40) + "'");
    }
  }
  if (entries.empty()) throw Error(source + ": no Transform line");
  size_t first = 0;
  if (entries[0].type.rfind("CompositeTransform", 0) == 0) {
    first = 1;
    if (entries.size() == 1) throw Error(source + ": CompositeTransform holds no transforms");
  } else if (entries.size() > 1) {
    throw Error(source + ": " + std::to_string(entries.size()) +
                " transforms without a CompositeTransform: which one applies is ambiguous");
  }
  // A composite applies its last transform first: T = T_first * ... * T_last.
  glm::dmat4 t(1.0);
  for (size_t i = first; i < entries.size(); ++i) {
    const ItkEntry& e = entries[i];
    t = t * itk_transform_matrix(e.type, e.parameters, e.fixed, source + ":" + std::to_string(e.line));
  }
  check_matrix(t, source, "transform");
  const glm::dmat4 ras = kLpsToRas * t * kLpsToRas;  // reference RAS -> this volume's RAS
  return glm::inverse(ras);
}

}  // namespace

glm::dmat4 itk_transform_matrix(const std::string& type, const std::vector<double>& p,
                                const std::vector<double>& fixed, const std::string& where) {
  std::string base = type;
  for (const char* suffix : {"_double_3_3", "_float_3_3"}) {
    const std::string s(suffix);
    if (base.size() > s.size() && base.compare(base.size() - s.size(), s.size(), s) == 0) {
      base.resize(base.size() - s.size());
      break;
    }
  }
  if (base == type) {
    if (type.find("_2_2") != std::string::npos) throw Error(where + ": 2D transform '" + type + "' is not supported");
    throw Error(where + ": unknown transform type '" + snippet(type, 60) + "'");
  }
  auto need = [&](size_t n) {
    if (p.size() != n)
      throw Error(where + ": " + base + " needs " + std::to_string(n) + " Parameters, got " + std::to_string(p.size()));
  };
  for (double d : p)
    if (!std::isfinite(d)) throw Error(where + ": Parameters are not finite");
  for (double d : fixed)
    if (!std::isfinite(d)) throw Error(where + ": FixedParameters are not finite");
  glm::dvec3 c(0.0);
  if (fixed.size() >= 3) c = glm::dvec3(fixed[0], fixed[1], fixed[2]);
  else if (!fixed.empty()) throw Error(where + ": FixedParameters must hold a 3D centre");

  if (base == "IdentityTransform") return glm::dmat4(1.0);
  if (base == "TranslationTransform") {
    need(3);
    glm::dmat4 m(1.0);
    m[3] = glm::dvec4(p[0], p[1], p[2], 1.0);
    return m;
  }
  if (base == "AffineTransform" || base == "MatrixOffsetTransformBase" || base == "Rigid3DTransform") {
    need(12);
    glm::dmat3 a;
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) a[col][r] = p[r * 3 + col];
    return matrix_offset(a, {p[9], p[10], p[11]}, c);
  }
  if (base == "Euler3DTransform") {
    need(6);
    // ITK: R = Rz Rx Ry, or Rz Ry Rx when the 4th fixed parameter (ComputeZYX) is 1.
    const bool zyx = fixed.size() >= 4 && fixed[3] != 0.0;
    const glm::dmat3 r = zyx ? rotation_z(p[2]) * rotation_y(p[1]) * rotation_x(p[0])
                             : rotation_z(p[2]) * rotation_x(p[0]) * rotation_y(p[1]);
    return matrix_offset(r, {p[3], p[4], p[5]}, c);
  }
  if (base == "VersorRigid3DTransform") {
    need(6);
    return matrix_offset(versor_matrix(p[0], p[1], p[2], where), {p[3], p[4], p[5]}, c);
  }
  if (base == "Similarity3DTransform") {
    need(7);
    if (!(p[6] > 0.0)) throw Error(where + ": Similarity3DTransform scale must be > 0");
    return matrix_offset(versor_matrix(p[0], p[1], p[2], where) * p[6], {p[3], p[4], p[5]}, c);
  }
  if (base.find("BSpline") != std::string::npos || base.find("Displacement") != std::string::npos)
    throw Error(where + ": non-linear transform '" + type + "' is not supported (only affine co-registration)");
  throw Error(where + ": unsupported transform type '" + snippet(type, 60) + "'");
}

glm::dmat4 parse_transform(const std::string& text, const std::string& source) {
  const std::string head = trim(text.substr(0, text.find('\n')));
  if (head.rfind("#Insight Transform File", 0) == 0) return parse_itk(text, source);
  if (text.find("Transform:") != std::string::npos && text.find("Parameters:") != std::string::npos)
    return parse_itk(text, source);  // an ITK file that lost its first line
  return parse_plain(text, source);
}

glm::dmat4 load_transform(const std::string& path) {
  // A transform file is a few lines; 1 MiB is far beyond any.
  return parse_transform(read_file(path, size_t(1) << 20, "transform file"), path);
}

void save_itk_transform(const glm::dmat4& registration, const std::string& path) {
  check_matrix(registration, path, "registration");
  // registration = inverse(D T D)  =>  T = D inverse(registration) D.
  const glm::dmat4 t = kLpsToRas * glm::inverse(registration) * kLpsToRas;
  std::string out = "#Insight Transform File V1.0\n#Transform 0\nTransform: AffineTransform_double_3_3\nParameters:";
  char buf[40];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      std::snprintf(buf, sizeof buf, " %.17g", t[c][r]);
      out += buf;
    }
  for (int r = 0; r < 3; ++r) {
    std::snprintf(buf, sizeof buf, " %.17g", t[3][r]);
    out += buf;
  }
  out += "\nFixedParameters: 0 0 0\n";
  write_file_atomic(path, out);
}

}  // namespace closeup
