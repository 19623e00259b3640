#include "host/io/dicom/series.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <tuple>

#include "host/core/error.h"
#include "host/io/dicom/data_set.h"
#include "host/io/dicom/pixel_data.h"
#include "host/io/file_io.h"
#include "host/io/volume_io.h"

namespace closeup {

namespace fs = std::filesystem;
using namespace dicom;

namespace {

constexpr int kMaxScanDepth = 8;
constexpr size_t kMaxScanFiles = 100000;

// Sources: a file on disk or bytes in memory.

struct Source {
  std::string name;             // for messages
  std::string path;             // empty for memory sources
  const std::string* memory = nullptr;
};

// One slice's header, plus a problem (the first malformed tag) that only
// matters when this slice's series is loaded.
struct ParsedSlice {
  SliceHeader h;
  PixelDescription pixels;
  std::string problem;
  std::string pixel_problem;  // dicom::pixel_problem: thrown before the volume is allocated
  size_t source_index = 0;
};

// A private element (group, block + element) of the private creator
// `creator`, its block found among (group,0010)-(group,00FF); "" when the
// creator is absent.
std::string private_value(const DicomFile& f, uint16_t group, const char* creator, uint8_t element) {
  for (uint16_t block = 0x10; block <= 0xff; ++block)
    if (value_string(f, f.top, tag(group, block)) == creator)
      return value_string(f, f.top, tag(group, uint16_t((block << 8) | element)));
  return "";
}

void parse_pet_tags(const DicomFile& f, PetTags& pet) {
  pet.units = value_string(f, f.top, tag(0x0054, 0x1001));
  pet.corrected_image = value_string(f, f.top, tag(0x0028, 0x0051));
  pet.decay_correction = value_string(f, f.top, tag(0x0054, 0x1102));
  pet.patient_weight = value_string(f, f.top, tag(0x0010, 0x1030));
  pet.patient_size = value_string(f, f.top, tag(0x0010, 0x1020));
  pet.patient_sex = value_string(f, f.top, tag(0x0010, 0x0040));
  pet.series_date = value_string(f, f.top, tag(0x0008, 0x0021));
  pet.series_time = value_string(f, f.top, tag(0x0008, 0x0031));
  pet.acquisition_date = value_string(f, f.top, tag(0x0008, 0x0022));
  pet.acquisition_time = value_string(f, f.top, tag(0x0008, 0x0032));
  pet.frame_duration = value_string(f, f.top, tag(0x0018, 0x1242));
  pet.ge_scan_datetime = private_value(f, 0x0009, "GEMS_PETD_01", 0x0d);
  pet.philips_suv_factor = private_value(f, 0x7053, "Philips PET Private Group", 0x00);
  pet.philips_activity_factor = private_value(f, 0x7053, "Philips PET Private Group", 0x09);
  const ElementMap& rp = f.radiopharmaceutical;
  pet.total_dose = value_string(f, rp, tag(0x0018, 0x1074));
  pet.half_life = value_string(f, rp, tag(0x0018, 0x1075));
  pet.injection_datetime = value_string(f, rp, tag(0x0018, 0x1078));
  pet.injection_time = value_string(f, rp, tag(0x0018, 0x1072));
}

std::optional<ParsedSlice> parse_slice(const DicomFile& f, const std::string& source) {
  ParsedSlice p;
  SliceHeader& h = p.h;
  h.source = source;
  h.series_uid = value_string(f, f.top, tag(0x0020, 0x000e));
  const auto rows = value_us(f, f.top, tag(0x0028, 0x0010)), cols = value_us(f, f.top, tag(0x0028, 0x0011));
  if (h.series_uid.empty() || !rows || !cols || !f.has_pixels) return std::nullopt;  // not an image
  h.rows = *rows;
  h.columns = *cols;
  h.modality = value_string(f, f.top, tag(0x0008, 0x0060));
  h.description = value_string(f, f.top, tag(0x0008, 0x103e));
  h.bits_allocated = value_us(f, f.top, tag(0x0028, 0x0100)).value_or(0);
  h.samples_per_pixel = value_us(f, f.top, tag(0x0028, 0x0002)).value_or(1);
  PixelDescription& px = p.pixels;
  px.rows = h.rows;
  px.columns = h.columns;
  px.bits_allocated = h.bits_allocated;
  px.bits_stored = value_us(f, f.top, tag(0x0028, 0x0101)).value_or(h.bits_allocated);
  px.high_bit = value_us(f, f.top, tag(0x0028, 0x0102)).value_or(px.bits_stored - 1);
  px.pixel_representation = value_us(f, f.top, tag(0x0028, 0x0103)).value_or(0);
  px.photometric = value_string(f, f.top, tag(0x0028, 0x0004));
  try {
    const std::string frames = value_string(f, f.top, tag(0x0028, 0x0008));
    if (!frames.empty()) {
      char* end = nullptr;
      const long n = std::strtol(frames.c_str(), &end, 10);
      if (end != frames.c_str() + frames.size() || n < 1 || n > (1 << 20))
        throw Error(tag_name(tag(0x0028, 0x0008), "NumberOfFrames") + ": not a frame count");
      h.frames = int(n);
    }
    if (const auto v = value_ds(f, tag(0x0020, 0x0032), "ImagePositionPatient", 3)) {
      h.has_position = true;
      h.position = {(*v)[0], (*v)[1], (*v)[2]};
    }
    if (const auto v = value_ds(f, tag(0x0020, 0x0037), "ImageOrientationPatient", 6)) {
      h.has_orientation = true;
      h.row_dir = {(*v)[0], (*v)[1], (*v)[2]};
      h.col_dir = {(*v)[3], (*v)[4], (*v)[5]};
    }
    if (const auto v = value_ds(f, tag(0x0028, 0x0030), "PixelSpacing", 2)) {
      h.has_spacing = true;
      h.pixel_spacing = {(*v)[0], (*v)[1]};
    }
    if (const auto v = value_ds(f, tag(0x0018, 0x0050), "SliceThickness", 1)) h.slice_thickness = (*v)[0];
    if (const auto v = value_ds(f, tag(0x0018, 0x0088), "SpacingBetweenSlices", 1)) h.spacing_between_slices = (*v)[0];
    if (const auto v = value_ds(f, tag(0x0028, 0x1053), "RescaleSlope", 1)) h.slope = (*v)[0];
    if (const auto v = value_ds(f, tag(0x0028, 0x1052), "RescaleIntercept", 1)) h.intercept = (*v)[0];
  } catch (const Error& e) {
    p.problem = e.what();
  }
  parse_pet_tags(f, h.pet);
  p.pixel_problem = pixel_problem(f, px);
  return p;
}

// Reads and parses a source. nullopt for a file that is not DICOM or is
// broken before its pixel data; `unreadable` says why when the file claims
// to be DICOM ("DICM" at byte 128).
std::optional<DicomFile> read_dicom(const Source& s, std::string& unreadable) {
  std::string bytes = s.memory ? *s.memory : read_file(s.path, volume_memory_limit());
  const bool claims_dicom = bytes.size() >= 132 && bytes.compare(128, 4, "DICM") == 0;
  try {
    return parse_data_set(std::move(bytes));
  } catch (const Error& e) {
    if (claims_dicom) unreadable = e.what();
    return std::nullopt;
  }
}

std::optional<ParsedSlice> read_header(const Source& s, std::string& unreadable) {
  const std::optional<DicomFile> f = read_dicom(s, unreadable);
  if (!f) return std::nullopt;
  return parse_slice(*f, s.name);
}

// The pixels of one slice: its file is parsed again (the scan kept only the
// headers, so a folder's pixels are never all in memory at once).
DecodedSlice decode_slice(const Source& s, const ParsedSlice& p) {
  std::string unreadable;
  const std::optional<DicomFile> f = read_dicom(s, unreadable);
  if (!f) throw Error(s.name + ": " + (unreadable.empty() ? "not a DICOM file" : unreadable));
  return decode_pixels(*f, p.pixels, s.name);
}

Modality modality_of(const std::string& m) {
  if (m == "CT") return Modality::CT;
  if (m == "PT") return Modality::PT;
  if (m == "MR") return Modality::MR;
  return Modality::Other;
}

std::string fmt(double v, int prec = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

// How a PET series' values become SUV (host/io/suv.h), slices in the given order.
SuvDerivation series_suv(const std::vector<SliceHeader>& headers) {
  std::vector<PetTags> tags;
  tags.reserve(headers.size());
  for (const SliceHeader& h : headers) tags.push_back(h.pet);
  return derive_suv(tags);
}

// Building the volume of one series.

Volume build_series(const std::vector<Source>& sources, std::vector<ParsedSlice> slices, const std::string& source,
                    const std::string& name) {
  for (const ParsedSlice& p : slices)
    if (!p.problem.empty()) throw Error(p.h.source + ": " + p.problem);
  std::vector<SliceHeader> headers;
  headers.reserve(slices.size());
  for (const ParsedSlice& p : slices) headers.push_back(p.h);
  const SeriesGeometry g = assemble_series(headers, source);

  const SliceHeader& first = headers[g.order.front()];
  const glm::ivec3 dims(first.columns, first.rows, g.nz);
  const size_t per_slice = size_t(dims.x) * size_t(dims.y);

  // A PET's SUV derivation may scale each slice (vendor factors, per-slice
  // decay): folded into that slice's rescale.
  const Modality modality = modality_of(first.modality);
  SuvDerivation suv;
  if (modality == Modality::PT) {
    suv = series_suv(headers);
    for (const std::string& w : suv.warnings) warn(source + ": " + w);
    for (size_t i = 0; i < suv.slice_scale.size(); ++i) {
      slices[i].h.slope *= suv.slice_scale[i];
      slices[i].h.intercept *= suv.slice_scale[i];
      headers[i].slope = slices[i].h.slope;
      headers[i].intercept = slices[i].h.intercept;
    }
  }
  // Integer data with one rescale for every slice is stored exactly; per-slice
  // rescales (PET) or float data go through float physical values.
  bool same_rescale = true;
  for (const SliceHeader& h : headers) {
    if (!std::isfinite(h.slope) || !std::isfinite(h.intercept))
      throw Error(h.source + ": RescaleSlope/RescaleIntercept (0028,1053/1052): not finite");
    same_rescale = same_rescale && h.slope == first.slope && h.intercept == first.intercept;
  }
  const int bytes_alloc = std::max(1, first.bits_allocated / 8);
  const bool integer_path = same_rescale && bytes_alloc <= 2;
  for (const ParsedSlice& p : slices)
    if (!p.pixel_problem.empty()) throw Error(p.h.source + ": " + p.pixel_problem);
  check_volume_memory(source, dims, 4.0);  // int32 or float per voxel

  std::vector<int32_t> ints;
  std::vector<float> floats;
  if (integer_path) ints.resize(per_slice * size_t(dims.z));
  else floats.resize(per_slice * size_t(dims.z));
  std::vector<bool> filled(size_t(dims.z), false);
  int64_t int_min = std::numeric_limits<int64_t>::max();
  float float_min = std::numeric_limits<float>::infinity();
  for (size_t k = 0; k < g.order.size(); ++k) {
    const ParsedSlice& p = slices[g.order[k]];
    const size_t z = g.slot[k];
    filled[z] = true;
    const DecodedSlice d = decode_slice(sources[p.source_index], p);
    const size_t base = z * per_slice;
    if (integer_path) {
      for (size_t i = 0; i < per_slice; ++i) {
        const int64_t v = std::clamp<int64_t>(integer_sample(d, i), std::numeric_limits<int32_t>::min(),
                                              std::numeric_limits<int32_t>::max());
        ints[base + i] = int32_t(v);
        int_min = std::min(int_min, v);
      }
    } else {
      for (size_t i = 0; i < per_slice; ++i) {
        const double v = double(integer_sample(d, i)) * p.h.slope + p.h.intercept;
        const bool ok = std::isfinite(v) && std::fabs(v) <= std::numeric_limits<float>::max();
        floats[base + i] = ok ? float(v) : std::numeric_limits<float>::quiet_NaN();
        if (ok) float_min = std::min(float_min, float(v));
      }
    }
  }
  // Missing slices hold the series minimum.
  for (size_t z = 0; z < filled.size(); ++z) {
    if (filled[z]) continue;
    if (integer_path) std::fill_n(ints.begin() + z * per_slice, per_slice, int32_t(int_min));
    else std::fill_n(floats.begin() + z * per_slice, per_slice, std::isfinite(float_min) ? float_min : 0.0f);
  }
  Volume v = integer_path
                 ? make_volume<int32_t>(name, modality, dims, g.index_to_world, ints.data(), first.slope, first.intercept)
                 : make_volume<float>(name, modality, dims, g.index_to_world, floats.data());

  if (modality == Modality::CT) {
    v.units = "HU";
  } else if (modality == Modality::PT) {
    v.units = suv.units;
    v.suv_factor = suv.suv_factor;
    v.suv_problem = suv.problem;  // said once, with the unit note, where the volume is shown
    v.patient = suv.patient;
  }
  return v;
}

struct Scan {
  std::vector<Source> sources;
  std::vector<ParsedSlice> slices;
  size_t unreadable = 0;
  std::string first_unreadable;
};

void scan_sources(Scan& scan) {
  for (size_t i = 0; i < scan.sources.size(); ++i) {
    std::string bad;
    std::optional<ParsedSlice> p = read_header(scan.sources[i], bad);
    if (!bad.empty()) {
      if (scan.unreadable++ == 0) scan.first_unreadable = scan.sources[i].name + ": " + bad;
    }
    if (!p) continue;
    p->source_index = i;
    scan.slices.push_back(std::move(*p));
  }
}

Scan scan_folder(const std::string& dir) {
  quiet_gdcm();
  Scan scan;
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw Error(dir + ": no such file or directory");
  if (fs::is_regular_file(dir, ec)) {
    scan.sources.push_back(Source{dir, dir, nullptr});
  } else {
    if (!fs::is_directory(dir, ec)) throw Error(dir + ": neither a folder nor a file");
    std::vector<std::string> files;
    fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
    if (ec) throw Error(dir + ": cannot list (" + ec.message() + ")");
    for (; it != end; it.increment(ec)) {
      if (ec) break;
      if (it.depth() >= kMaxScanDepth) it.disable_recursion_pending();
      if (!it->is_regular_file(ec)) continue;
      files.push_back(it->path().string());
      if (files.size() > kMaxScanFiles)
        throw Error(dir + ": more than " + std::to_string(kMaxScanFiles) + " files; name a smaller folder");
    }
    std::sort(files.begin(), files.end());
    for (const std::string& f : files) scan.sources.push_back(Source{f, f, nullptr});
  }
  scan_sources(scan);
  return scan;
}

std::map<std::string, std::vector<ParsedSlice>> group_by_series(const std::vector<ParsedSlice>& slices) {
  std::map<std::string, std::vector<ParsedSlice>> g;
  for (const ParsedSlice& p : slices) g[p.h.series_uid].push_back(p);
  return g;
}

Volume pick_and_build(const Scan& scan, const std::string& uid, const std::string& source, const std::string& name) {
  auto groups = group_by_series(scan.slices);
  if (groups.empty()) {
    if (scan.unreadable > 0) throw Error(scan.first_unreadable);
    throw Error(source + ": no DICOM image series found");
  }
  std::string chosen = uid;
  if (chosen.empty()) {
    if (groups.size() > 1) {
      std::string list;
      for (const auto& [u, s] : groups) {
        list += (list.empty() ? "" : ", ") + u + " (" + s.front().h.modality + ", " + std::to_string(s.size()) + " files)";
        if (list.size() > 400) {
          list += ", ...";
          break;
        }
      }
      throw Error(source + ": holds " + std::to_string(groups.size()) +
                  " series; name one as DIR#SeriesInstanceUID (see `closeup series DIR`): " + list);
    }
    chosen = groups.begin()->first;
  }
  const auto it = groups.find(chosen);
  if (it == groups.end()) throw Error(source + ": no series with SeriesInstanceUID " + chosen);
  if (scan.unreadable > 0)
    warn(source + ": " + std::to_string(scan.unreadable) + " broken DICOM file(s) skipped (" +
         scan.first_unreadable + ")");
  return build_series(scan.sources, it->second, source, name);
}

// A slice's header error: "<slice file>: <why>".
[[noreturn]] void refuse(const SliceHeader& s, const std::string& why) { fail(ErrorKind::Format, s.source, why); }

// Every slice must look like the first (`a`).
void check_slices_alike(const std::vector<SliceHeader>& slices, const SliceHeader& a) {
  for (const SliceHeader& s : slices) {
    if (s.rows < 1 || s.columns < 1) refuse(s, "Rows/Columns (0028,0010/0011): image is empty");
    if (s.frames != 1)
      refuse(s, "NumberOfFrames (0028,0008): " + std::to_string(s.frames) +
                  " frames; multi-frame files are not supported (export single-frame slices)");
    if (s.samples_per_pixel != 1)
      refuse(s, "SamplesPerPixel (0028,0002): " + std::to_string(s.samples_per_pixel) + " (colour images are not volumes)");
    if (s.bits_allocated != 8 && s.bits_allocated != 16 && s.bits_allocated != 32)
      refuse(s, "BitsAllocated (0028,0100): " + std::to_string(s.bits_allocated) + " is not 8, 16 or 32");
    if (s.rows != a.rows || s.columns != a.columns)
      refuse(s, "mixed sizes in one series: " + std::to_string(s.columns) + "x" + std::to_string(s.rows) + " here, " +
                  std::to_string(a.columns) + "x" + std::to_string(a.rows) + " in " + a.source);
    if (s.bits_allocated != a.bits_allocated)
      refuse(s, "mixed BitsAllocated in one series: " + std::to_string(s.bits_allocated) + " here, " +
                  std::to_string(a.bits_allocated) + " in " + a.source);
    if (!s.has_position) refuse(s, "ImagePositionPatient (0020,0032) missing (not a cross-sectional image)");
    if (!s.has_orientation) refuse(s, "ImageOrientationPatient (0020,0037) missing (not a cross-sectional image)");
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(s.position[c])) refuse(s, "ImagePositionPatient (0020,0032): not finite");
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(s.row_dir[c]) || !std::isfinite(s.col_dir[c]))
        refuse(s, "ImageOrientationPatient (0020,0037): not finite");
    if (s.has_spacing && !(s.pixel_spacing.x > 0 && s.pixel_spacing.y > 0 && std::isfinite(s.pixel_spacing.x) &&
                           std::isfinite(s.pixel_spacing.y)))
      refuse(s, "PixelSpacing (0028,0030): " + fmt(s.pixel_spacing.x, 6) + "\\" + fmt(s.pixel_spacing.y, 6) +
                  " must be > 0");
  }
}

// The series' in-plane frame: unit row and column directions, the normal
// and the pixel spacing, the same in every slice.
struct SliceFrame {
  glm::dvec3 r, c, n;
  glm::dvec2 ps;
};

SliceFrame slice_frame(const std::vector<SliceHeader>& slices, const SliceHeader& a) {
  const double rl = glm::length(a.row_dir), cl = glm::length(a.col_dir);
  if (!(rl > 1e-6 && cl > 1e-6)) refuse(a, "ImageOrientationPatient (0020,0037): zero direction");
  const glm::dvec3 r = a.row_dir / rl, c = a.col_dir / cl;
  if (std::fabs(glm::dot(r, c)) > 1e-3)
    refuse(a, "ImageOrientationPatient (0020,0037): row and column directions are not orthogonal");
  const glm::dvec3 n = glm::normalize(glm::cross(r, c));
  glm::dvec2 ps = a.has_spacing ? a.pixel_spacing : glm::dvec2(1.0);
  if (!a.has_spacing) warn(a.source + ": PixelSpacing (0028,0030) missing; 1 mm assumed");
  for (const SliceHeader& s : slices) {
    const double sr = glm::length(s.row_dir), sc = glm::length(s.col_dir);
    if (!(sr > 1e-6 && sc > 1e-6)) refuse(s, "ImageOrientationPatient (0020,0037): zero direction");
    if (glm::length(s.row_dir / sr - r) > 1e-4 || glm::length(s.col_dir / sc - c) > 1e-4)
      refuse(s, "mixed orientations in one series: ImageOrientationPatient (0020,0037) differs from " + a.source);
    const glm::dvec2 sps = s.has_spacing ? s.pixel_spacing : glm::dvec2(1.0);
    if (std::fabs(sps.x - ps.x) > 1e-4 * ps.x || std::fabs(sps.y - ps.y) > 1e-4 * ps.y)
      refuse(s, "mixed pixel spacings in one series: PixelSpacing (0028,0030) differs from " + a.source);
  }
  return {r, c, n, ps};
}

// Places the sorted slices (`d`: each slice's distance along the normal)
// on the volume's z axis: g.slot, g.nz and g.spacing, filling missing
// slices where the gaps allow; returns the step between z slots (world mm,
// LPS), sheared along a gantry tilt.
glm::dvec3 place_slices(const std::vector<SliceHeader>& slices, const std::vector<double>& d, const SliceFrame& f,
                        const std::string& source, SeriesGeometry& g) {
  const size_t count = slices.size();
  const glm::dvec3& n = f.n;
  const glm::dvec2& ps = f.ps;
  glm::dvec3 step;
  const SliceHeader& s0 = slices[g.order.front()];
  if (count == 1) {
    double t = s0.spacing_between_slices > 0 ? s0.spacing_between_slices
             : s0.slice_thickness > 0       ? s0.slice_thickness
                                            : std::min(ps.x, ps.y);
    if (!std::isfinite(t) || t <= 0) t = std::min(ps.x, ps.y);
    step = n * t;
    g.spacing = t;
    g.slot = {0};
    g.nz = 1;
  } else {
    std::vector<double> gaps(count - 1);
    for (size_t i = 0; i + 1 < count; ++i) {
      gaps[i] = d[g.order[i + 1]] - d[g.order[i]];
      if (!(gaps[i] > 1e-3))
        throw Error(slices[g.order[i + 1]].source + ": ImagePositionPatient (0020,0032): at the same position as " +
                    slices[g.order[i]].source + " (several images per position: echoes or time points?)");
    }
    std::vector<double> sorted = gaps;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double median = sorted[sorted.size() / 2];
    const double span = d[g.order.back()] - d[g.order.front()];
    if (!std::isfinite(span) || !(span > 0)) throw Error(source + ": ImagePositionPatient (0020,0032): no extent");
    // Missing slices: a gap of about twice the median or more. When every gap
    // is close to a whole number of median steps, the slices keep their true
    // positions and the missing ones are filled with the series minimum (so
    // a MIP ignores them); otherwise the mean spacing is used.
    size_t missing = 0;
    bool multiples = true;
    std::string first_gap;
    std::vector<double> steps(count - 1, 1.0);  // median steps per gap
    for (size_t i = 0; i + 1 < count; ++i) {
      const double k = std::round(gaps[i] / median);
      steps[i] = std::clamp(k, 1.0, 1e9);
      multiples = multiples && std::fabs(gaps[i] / median - k) < 0.2;
      if (gaps[i] > 1.5 * median) {
        missing += size_t(steps[i]) - 1;
        if (first_gap.empty())
          first_gap = "a gap of " + fmt(gaps[i]) + " mm between " + slices[g.order[i]].source + " and " +
                      slices[g.order[i + 1]].source;
      }
    }
    const bool fill = missing > 0 && multiples && missing <= 4 * count + 16;
    g.slot.assign(count, 0);
    for (size_t i = 1; i < count; ++i) g.slot[i] = g.slot[i - 1] + (fill ? size_t(steps[i - 1]) : 1);
    g.nz = int(g.slot.back() + 1);
    const double mean = span / double(g.nz - 1);
    if (missing > 0)
      warn(source + ": about " + std::to_string(missing) + " missing slice(s) (" + first_gap + ", median spacing " +
           fmt(median) + " mm); " +
           (fill ? "filled with the series minimum, the other slices keep their positions"
                 : "the mean spacing " + fmt(mean) + " mm is used, so slices in between are misplaced"));
    // Uneven spacing: steps that differ from their place on the regular grid.
    double worst = 0.0;
    for (size_t i = 0; i + 1 < count; ++i)
      worst = std::max(worst, std::fabs(gaps[i] - double(g.slot[i + 1] - g.slot[i]) * mean));
    const double tol = std::max(0.01, 0.01 * mean);
    if (worst > tol && (missing == 0 || fill))
      warn(source + ": uneven slice spacing (steps differ from the mean " + fmt(mean) + " mm by up to " + fmt(worst) +
           " mm); the mean is used");
    // Gantry tilt: the step between slices leaves the normal.
    const glm::dvec3 total = slices[g.order.back()].position - s0.position;
    const double along = glm::dot(total, n);
    const glm::dvec3 inplane = total - n * along;
    const double tilt = std::atan2(glm::length(inplane), along) * 180.0 / 3.14159265358979323846;
    if (std::fabs(tilt) > 0.05) {
      warn(source + ": gantry tilt of " + fmt(tilt, 2) +
           " degrees; the volume is sheared so every slice stays at its position");
      step = total / double(g.nz - 1);
    } else {
      step = n * mean;
    }
    // Every slice must lie on the line through the first along the step.
    const double tol_inplane = 0.5 * std::min(ps.x, ps.y);
    for (size_t i = 0; i < count; ++i) {
      const SliceHeader& s = slices[g.order[i]];
      const glm::dvec3 rel = s.position - s0.position;
      const double t = glm::dot(rel, n) / glm::dot(step, n);
      const glm::dvec3 off = rel - step * t;
      if (glm::length(off) > tol_inplane)
        throw Error(s.source + ": ImagePositionPatient (0020,0032): " + fmt(glm::length(off)) +
                    " mm off the line of the other slices (not one stack)");
    }
    g.spacing = mean;
  }
  return step;
}

}  // namespace

SeriesGeometry assemble_series(const std::vector<SliceHeader>& slices, const std::string& source) {
  if (slices.empty()) throw Error(source + ": series holds no slices");
  const SliceHeader& a = slices.front();
  check_slices_alike(slices, a);
  const SliceFrame f = slice_frame(slices, a);
  const glm::dvec3 &r = f.r, &c = f.c, &n = f.n;
  const glm::dvec2 ps = f.ps;

  // Sort along the normal.
  SeriesGeometry g;
  const size_t count = slices.size();
  std::vector<double> d(count);
  for (size_t i = 0; i < count; ++i) d[i] = glm::dot(n, slices[i].position);
  g.order.resize(count);
  for (size_t i = 0; i < count; ++i) g.order[i] = i;
  std::stable_sort(g.order.begin(), g.order.end(), [&](size_t x, size_t y) { return d[x] < d[y]; });

  const glm::dvec3 col_x = r * ps.y, col_y = c * ps.x;  // PixelSpacing = (row spacing, column spacing)
  const glm::dvec3 step = place_slices(slices, d, f, source, g);
  const SliceHeader& s0 = slices[g.order.front()];

  // LPS -> RAS: negate x and y.
  const glm::dvec3 flip(-1, -1, 1);
  glm::dmat4 m(1.0);
  m[0] = glm::dvec4(col_x * flip, 0.0);
  m[1] = glm::dvec4(col_y * flip, 0.0);
  m[2] = glm::dvec4(step * flip, 0.0);
  m[3] = glm::dvec4(s0.position * flip, 1.0);
  validate_geometry(source, glm::ivec3(a.columns, a.rows, g.nz), m);
  g.index_to_world = m;
  return g;
}

namespace {

std::string suv_derivation_lines(const SuvDerivation& d) {
  const std::string pad = "          ";
  std::ostringstream o;
  o << pad << "SUV from: " << (d.method.empty() ? "Units (0054,1001) missing" : d.method) << "\n";
  if (!d.decay.empty()) {
    o << pad << "decay: " << d.decay << "\n";
    if (!d.reference_tag.empty())
      o << pad << "reference: " << d.reference_time << " from " << d.reference_tag << "\n";
    if (!d.injection_tag.empty())
      o << pad << "injection: " << fmt(d.decay_s, 1) << " s before, from " << d.injection_tag << "\n";
  }
  char f[64];
  std::snprintf(f, sizeof f, "%.6g", d.suv_factor);
  if (!d.slice_scale.empty()) {
    const auto [lo, hi] = std::minmax_element(d.slice_scale.begin(), d.slice_scale.end());
    char s[96];
    std::snprintf(s, sizeof s, "%.6g .. %.6g", *lo, *hi);
    o << pad << "slice scale: " << s << " (times each slice's rescaled values: "
      << (d.decay.rfind("NONE", 0) == 0 ? "its decay to the injection" : "the vendor factor") << ")\n";
  }
  if (d.suv_factor > 0)
    o << pad << "factor: " << f << " (" << (d.units.empty() ? "stored" : d.units) << " to SUVbw)\n";
  else
    o << pad << "no SUV: " << d.problem << "\n";
  const PatientBody& p = d.patient;
  std::string missing;
  if (!(p.weight_kg > 0)) missing = "PatientWeight (0010,1030) missing";
  else if (!(p.size_m > 0)) missing = "PatientSize (0010,1020) missing";
  else if (!p.sex) missing = "PatientSex (0010,0040) missing";
  if (!(d.suv_factor > 0)) missing = "no SUVbw";
  if (missing.empty()) {
    std::snprintf(f, sizeof f, "%.1f kg, %.2f m, %c", p.weight_kg, p.size_m, p.sex);
    o << pad << "SUL, SUVbsa: available (" << f << ")\n";
  } else {
    o << pad << "SUL, SUVbsa: not available (" << missing << ")\n";
  }
  for (const std::string& w : d.warnings) o << pad << "warning: " << w << "\n";
  return o.str();
}

}  // namespace

std::vector<SeriesInfo> list_series(const std::string& dir) {
  const Scan scan = scan_folder(dir);
  std::vector<SeriesInfo> out;
  for (const auto& [uid, slices] : group_by_series(scan.slices)) {
    SeriesInfo s;
    const SliceHeader& h = slices.front().h;
    s.uid = uid;
    s.modality = h.modality;
    s.description = h.description;
    s.folder = fs::path(h.source).parent_path().string();
    s.files = int(slices.size());
    s.dims = glm::ivec3(h.columns, h.rows, s.files);
    if (modality_of(h.modality) == Modality::CT) s.units = "HU";
    if (modality_of(h.modality) == Modality::PT) {
      std::vector<SliceHeader> headers;
      for (const ParsedSlice& p : slices) headers.push_back(p.h);
      s.suv = series_suv(headers);
      const SuvDerivation& u = s.suv;
      s.units = u.suv_factor > 0 ? "SUVbw" : (u.units.empty() ? "as stored" : u.units) + " (no SUV: " + u.problem + ")";
    }
    out.push_back(s);
  }
  std::sort(out.begin(), out.end(), [](const SeriesInfo& x, const SeriesInfo& y) {
    return std::tie(x.folder, x.description, x.uid) < std::tie(y.folder, y.description, y.uid);
  });
  return out;
}

std::string format_series_table(const std::string& dir, const std::vector<SeriesInfo>& series) {
  std::ostringstream o;
  if (series.empty()) {
    o << dir << ": no DICOM image series\n";
    return o.str();
  }
  o << "modality  dims          files  description / --volume spec / units\n";
  for (const SeriesInfo& s : series) {
    char line[64];
    std::snprintf(line, sizeof line, "%-8s  %4dx%4dx%-4d %5d  ", s.modality.substr(0, 8).c_str(), s.dims.x, s.dims.y,
                  s.dims.z, s.files);
    o << line << (s.description.empty() ? "(no description)" : s.description) << "\n"
      << "          " << dir << "#" << s.uid << "\n"
      << "          units: " << (s.units.empty() ? "as stored" : s.units) << "\n";
    if (modality_of(s.modality) == Modality::PT) o << suv_derivation_lines(s.suv);
  }
  return o.str();
}

Volume load_dicom_series(const std::string& spec, const std::string& name) {
  std::string dir = spec, uid;
  std::error_code ec;
  const size_t hash = spec.rfind('#');
  if (!fs::exists(spec, ec) && hash != std::string::npos) {
    dir = spec.substr(0, hash);
    uid = spec.substr(hash + 1);
  }
  const Scan scan = scan_folder(dir);
  return pick_and_build(scan, uid, dir, name);
}

Volume load_dicom_memory(const std::vector<std::string>& files, const std::string& series_uid,
                         const std::string& source, const std::string& name) {
  quiet_gdcm();
  Scan scan;
  for (size_t i = 0; i < files.size(); ++i)
    scan.sources.push_back(Source{source + "[" + std::to_string(i) + "]", "", &files[i]});
  scan_sources(scan);
  return pick_and_build(scan, series_uid, source, name);
}

}  // namespace closeup
