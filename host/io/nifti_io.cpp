// The NIfTI reader and writer. Why the header is parsed here rather than by
// niftilib's nifti_image_read (over znzlib): nifti_image_read takes a file
// name, while the fuzzer reads from memory; it allocates what dim[] claims
// before it knows the data is there (a lying header or a gzip bomb makes it
// allocate gigabytes); it reports failures on stderr and returns NULL without
// a reason; and it accepts headers this loader refuses (non-finite pixdim or
// affines). niftilib still supplies the header structs, the byte swapping
// and the quaternion maths.
#include "host/io/nifti_io.h"

#include <nifti2_io.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>
#include <sstream>
#include <system_error>
#include <type_traits>

#include "host/core/error.h"
#include "host/io/file_io.h"
#include "host/io/volume_io.h"

namespace closeup {

namespace {

namespace fs = std::filesystem;

constexpr char kTagPrefix[] = "closeup:";
constexpr int kNifti1HeaderSize = 348;
constexpr int kNifti2HeaderSize = 540;
// zlib's gzread/gzwrite take an unsigned int length: move data in pieces.
constexpr size_t kIoChunk = size_t(1) << 26;

static_assert(sizeof(nifti_1_header) == kNifti1HeaderSize, "niftilib's NIfTI-1 header layout");
static_assert(sizeof(nifti_2_header) == kNifti2HeaderSize, "niftilib's NIfTI-2 header layout");

// niftilib prints diagnostics to stderr at its default level; everything we
// report goes through Error and warn instead.
void silence_niftilib() {
  static std::once_flag once;
  std::call_once(once, [] { nifti_set_debug_level(0); });
}

std::string errno_text() { return std::error_code(errno, std::generic_category()).message(); }

std::string num(double x) {
  std::ostringstream s;
  s.precision(9);
  s << x;
  return s.str();
}

// The fields of either header version that the loader uses, in native byte
// order and widened to 64 bits.
struct Header {
  int version = 1;
  bool swapped = false;
  int header_size = kNifti1HeaderSize;
  int64_t dim[8] = {};
  double pixdim[8] = {};
  int datatype = 0, bitpix = 0;
  double vox_offset = 0;
  double scl_slope = 0, scl_inter = 0;
  int qform_code = 0, sform_code = 0;
  double quatern_b = 0, quatern_c = 0, quatern_d = 0;
  double qoffset[3] = {};
  double srow[3][4] = {};
  int xyzt_units = 0;
  std::string descrip;
  std::string aux_file;
};

template <class H>
void copy_common(const H& h, Header& out) {
  for (int i = 0; i < 8; ++i) {
    out.dim[i] = h.dim[i];
    out.pixdim[i] = h.pixdim[i];
  }
  out.datatype = h.datatype;
  out.bitpix = h.bitpix;
  out.vox_offset = double(h.vox_offset);
  out.scl_slope = h.scl_slope;
  out.scl_inter = h.scl_inter;
  out.qform_code = h.qform_code;
  out.sform_code = h.sform_code;
  out.quatern_b = h.quatern_b;
  out.quatern_c = h.quatern_c;
  out.quatern_d = h.quatern_d;
  out.qoffset[0] = h.qoffset_x;
  out.qoffset[1] = h.qoffset_y;
  out.qoffset[2] = h.qoffset_z;
  for (int c = 0; c < 4; ++c) {
    out.srow[0][c] = h.srow_x[c];
    out.srow[1][c] = h.srow_y[c];
    out.srow[2][c] = h.srow_z[c];
  }
  out.xyzt_units = h.xyzt_units;
  // descrip need not be NUL-terminated.
  out.descrip.assign(h.descrip, strnlen(h.descrip, sizeof(h.descrip)));
  out.aux_file.assign(h.aux_file, strnlen(h.aux_file, sizeof(h.aux_file)));
}

int32_t bswap32(int32_t v) {
  const uint32_t u = uint32_t(v);
  return int32_t((u >> 24) | ((u >> 8) & 0xff00u) | ((u << 8) & 0xff0000u) | (u << 24));
}

// The bytes of a NIfTI file, read front to back: a file through zlib (gzread
// reads plain files transparently, so one code path serves .nii and .nii.gz)
// or bytes in memory (the fuzzer), plain or gzip.
class Input {
 public:
  virtual ~Input() = default;
  // Up to n bytes into dst; fewer only at the end of the data (a gzip stream
  // cut short ends there too). Throws Error for corrupt gzip data.
  virtual size_t read(void* dst, size_t n) = 0;
  // The whole size when the data is not compressed, so that a header's claim
  // can be checked before anything is allocated.
  virtual std::optional<uint64_t> plain_size() const = 0;
};

class FileInput final : public Input {
 public:
  explicit FileInput(const std::string& path) : path_(path) {
    fd_ = open_regular_file(path);
    f_ = gzdopen(fd_, "rb");
    if (!f_) {
      ::close(fd_);
      fail(ErrorKind::File, path, "cannot open: " + errno_text());
    }
    gzbuffer(f_, 1 << 17);
  }
  ~FileInput() override { gzclose(f_); }
  FileInput(const FileInput&) = delete;
  FileInput& operator=(const FileInput&) = delete;

  size_t read(void* dst, size_t n) override {
    size_t got = 0;
    auto* p = static_cast<unsigned char*>(dst);
    while (got < n) {
      const unsigned want = unsigned(std::min(n - got, kIoChunk));
      const int r = gzread(f_, p + got, want);
      // A stream cut short is Z_BUF_ERROR and reads as the end of the data;
      // anything else is corruption (or an I/O error).
      int code = Z_OK;
      if (r <= 0) gzerror(f_, &code);
      if (code == Z_ERRNO) fail(ErrorKind::File, path_, "read error: " + errno_text());
      if (code != Z_OK && code != Z_BUF_ERROR) fail(ErrorKind::Format, path_, "corrupt gzip data: " + message());
      if (r <= 0) break;
      got += size_t(r);
    }
    return got;
  }
  std::optional<uint64_t> plain_size() const override {
    struct stat st {};
    if (!gzdirect(f_) || ::fstat(fd_, &st) != 0) return std::nullopt;
    return uint64_t(st.st_size);
  }

 private:
  // zlib's message without the file name it prefixes.
  std::string message() const {
    int code = 0;
    const char* msg = gzerror(f_, &code);
    std::string m = msg ? msg : "unknown zlib error";
    const size_t colon = m.rfind(": ");
    return colon == std::string::npos ? m : m.substr(colon + 2);
  }
  std::string path_;
  int fd_ = -1;  // closed by gzclose
  gzFile f_ = nullptr;
};

// Bytes in memory; gzip (concatenated members too, as gzread reads them)
// when they start with its magic, inflated as they are read (file_io's
// Inflater, with gzread's rules: a stream cut short ends the data, and
// trailing bytes that are not another member are ignored), so the same
// bytes fail with the same message from a file and from memory.
class MemoryInput final : public Input {
 public:
  MemoryInput(std::string_view bytes, const std::string& source) : in_(bytes), source_(source) {
    if (bytes.size() >= 2 && uint8_t(bytes[0]) == 0x1f && uint8_t(bytes[1]) == 0x8b)
      gz_.emplace(bytes, Deflate::GzipOrZlib, Inflater::Trailing::Ignored);
  }

  size_t read(void* dst, size_t n) override {
    if (!gz_) {
      const size_t got = std::min(n, in_.size() - pos_);
      if (got > 0) std::memcpy(dst, in_.data() + pos_, got);
      pos_ += got;
      return got;
    }
    const size_t got = gz_->read(dst, n);
    if (gz_->state() == Inflater::State::Corrupt)
      fail(ErrorKind::Format, source_, "corrupt gzip data: " + gz_->problem());
    return got;
  }
  std::optional<uint64_t> plain_size() const override {
    if (gz_) return std::nullopt;
    return uint64_t(in_.size());
  }

 private:
  std::string_view in_;
  std::string source_;
  size_t pos_ = 0;
  std::optional<Inflater> gz_;
};

// Reads up to n bytes; returns how many arrived (fewer only at the end of the data).
size_t read_some(Input& f, void* dst, size_t n) { return f.read(dst, n); }

Header read_header(Input& f, const std::string& path) {
  unsigned char buf[kNifti2HeaderSize];
  size_t got = read_some(f, buf, 4);
  if (got < 4)
    fail(ErrorKind::Format, path,
         "truncated header: the file holds " + std::to_string(got) + " bytes, a NIfTI header needs 348");
  int32_t sizeof_hdr;
  std::memcpy(&sizeof_hdr, buf, 4);
  Header h;
  if (sizeof_hdr == kNifti1HeaderSize || bswap32(sizeof_hdr) == kNifti1HeaderSize) {
    h.version = 1;
    h.header_size = kNifti1HeaderSize;
  } else if (sizeof_hdr == kNifti2HeaderSize || bswap32(sizeof_hdr) == kNifti2HeaderSize) {
    h.version = 2;
    h.header_size = kNifti2HeaderSize;
  } else {
    fail(ErrorKind::Format, path,
         "not a NIfTI file: sizeof_hdr (offset 0) is " + std::to_string(sizeof_hdr) + ", expected 348 or 540");
  }
  h.swapped = sizeof_hdr != h.header_size;
  got += read_some(f, buf + 4, size_t(h.header_size - 4));
  if (got < size_t(h.header_size))
    fail(ErrorKind::Format, path,
         "truncated header: the file holds " + std::to_string(got) + " bytes, a NIfTI-" + std::to_string(h.version) +
             " header needs " + std::to_string(h.header_size));

  if (h.version == 1) {
    nifti_1_header n1;
    std::memcpy(&n1, buf, sizeof n1);
    if (h.swapped) nifti_swap_as_nifti1(&n1);
    const char* m = n1.magic;
    if (std::memcmp(m, "ni1\0", 4) == 0)
      fail(ErrorKind::Format, path, "a NIfTI-1 .hdr/.img pair (magic 'ni1') is not supported; convert it to .nii");
    if (std::memcmp(m, "n+1\0", 4) != 0)
      fail(ErrorKind::Format, path, "not a NIfTI file: magic (offset 344) is not 'n+1'");
    copy_common(n1, h);
  } else {
    nifti_2_header n2;
    std::memcpy(&n2, buf, sizeof n2);
    if (h.swapped) nifti_swap_as_nifti2(&n2);
    const char* m = n2.magic;
    if (std::memcmp(m, "ni2\0", 4) == 0)
      fail(ErrorKind::Format, path, "a NIfTI-2 .hdr/.img pair (magic 'ni2') is not supported; convert it to .nii");
    if (std::memcmp(m, "n+2\0", 4) != 0)
      fail(ErrorKind::Format, path, "not a NIfTI file: magic (offset 4) is not 'n+2'");
    // The "\r\n\032\n" tail catches text-mode transfers that rewrote line ends.
    if (std::memcmp(m + 4, "\r\n\032\n", 4) != 0)
      fail(ErrorKind::Format, path, "not a NIfTI file: magic (offset 4) is damaged (text-mode transfer?)");
    copy_common(n2, h);
  }
  return h;
}

// The data types make_volume takes, by DT_* code; 0 for the others.
int bytes_per_voxel(int datatype) {
  switch (datatype) {
    case DT_UINT8:
    case DT_INT8: return 1;
    case DT_INT16:
    case DT_UINT16: return 2;
    case DT_INT32:
    case DT_UINT32:
    case DT_FLOAT32: return 4;
    case DT_FLOAT64: return 8;
    default: return 0;
  }
}

double spatial_unit_to_mm(int xyzt_units) {
  switch (XYZT_TO_SPACE(xyzt_units)) {
    case NIFTI_UNITS_METER: return 1000.0;
    case NIFTI_UNITS_MICRON: return 1e-3;
    default: return 1.0;  // mm, or unknown (which the standard reads as mm)
  }
}

void check_spacing(const Header& h, const std::string& path) {
  for (int i = 1; i <= 3; ++i) {
    const double d = h.pixdim[i];
    if (!std::isfinite(d)) fail(ErrorKind::Format, path, "pixdim[" + std::to_string(i) + "] is not finite");
    if (!(d > 0))
      fail(ErrorKind::Format, path, "pixdim[" + std::to_string(i) + "] is " + num(d) + ": voxel spacing must be > 0");
  }
}

glm::dmat4 from_nifti(const nifti_dmat44& m) {
  glm::dmat4 a(1.0);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a[c][r] = m.m[r][c];
  return a;
}

nifti_dmat44 to_nifti(const glm::dmat4& a) {
  nifti_dmat44 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.m[r][c] = a[c][r];
  return m;
}

// index_to_world in the file's spatial units, by the NIfTI rules: sform,
// else qform, else the ANALYZE-style diagonal.
glm::dmat4 header_affine(const Header& h, const std::string& path) {
  if (h.sform_code > 0) {
    glm::dmat4 a(1.0);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        if (!std::isfinite(h.srow[r][c])) fail(ErrorKind::Format, path, "sform (srow_x/y/z) is not finite");
        a[c][r] = h.srow[r][c];
      }
    return a;
  }
  if (h.qform_code > 0) {
    check_spacing(h, path);
    const double q[6] = {h.quatern_b,  h.quatern_c,  h.quatern_d,
                         h.qoffset[0], h.qoffset[1], h.qoffset[2]};
    for (double x : q)
      if (!std::isfinite(x)) fail(ErrorKind::Format, path, "qform (quatern_b/c/d, qoffset_x/y/z) is not finite");
    const double bcd2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
    if (bcd2 > 1.0 + 1e-4)
      warn(path + ": qform quaternion has b^2+c^2+d^2 = " + num(bcd2) + " > 1; normalised");
    // The standard: qfac is pixdim[0], and any value but -1 means +1.
    const double qfac = h.pixdim[0] < 0 ? -1.0 : 1.0;
    return from_nifti(nifti_quatern_to_dmat44(q[0], q[1], q[2], q[3], q[4], q[5], h.pixdim[1],
                                              h.pixdim[2], h.pixdim[3], qfac));
  }
  check_spacing(h, path);
  warn(path + ": neither sform nor qform is set; using pixdim as the spacing, origin at voxel 0");
  glm::dmat4 a(1.0);
  for (int i = 0; i < 3; ++i) a[i][i] = h.pixdim[i + 1];
  return a;
}

// Reads `count` values of T. Unless the file size already vouches for them
// (`size_checked`, plain files), the buffer grows with the data that actually
// arrives, so a header that claims far more than a gzip stream holds costs
// no more memory than the stream does.
template <class T>
std::vector<T> read_values(Input& f, size_t count, bool size_checked, const std::string& path) {
  std::vector<T> v;
  const size_t chunk = size_checked ? count : std::max<size_t>(1, kIoChunk / sizeof(T));
  size_t have = 0;
  while (have < count) {
    const size_t target = std::min(count, std::max(have * 2, have + chunk));
    v.resize(target);
    const size_t want = (target - have) * sizeof(T);
    const size_t got = read_some(f, v.data() + have, want);
    if (got < want) {
      const size_t total = have * sizeof(T) + got;
      fail(ErrorKind::Format, path,
           "truncated data: " + std::to_string(total) + " of " + std::to_string(count * sizeof(T)) +
               " data bytes present");
    }
    have = target;
  }
  return v;
}

template <class T>
void swap_values(std::vector<T>& v) {
  if constexpr (sizeof(T) > 1) nifti_swap_Nbytes(int64_t(v.size()), int(sizeof(T)), v.data());
}

template <class T>
Volume read_volume(Input& f, const Header& h, size_t count, bool size_checked,
                   const std::string& name, Modality modality, glm::ivec3 dims, const glm::dmat4& a,
                   double slope, double inter, const std::string& path) {
  std::vector<T> raw = read_values<T>(f, count, size_checked, path);
  if (h.swapped) swap_values(raw);
  return make_volume<T>(name, modality, dims, a, raw.data(), slope, inter);
}

struct Tag {
  std::optional<Modality> modality;
  std::string units;
  double suv_factor = 0.0;
};

// "closeup:modality=PT;units=Bq/ml;suvbw=0.000202", as save_nifti writes it.
Tag parse_tag(const std::string& descrip, const std::string& path) {
  Tag t;
  if (descrip.rfind(kTagPrefix, 0) != 0) return t;
  std::istringstream s(descrip.substr(sizeof(kTagPrefix) - 1));
  std::string item;
  while (std::getline(s, item, ';')) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    if (key == "modality") {
      try {
        t.modality = parse_modality(value);
      } catch (const Error&) {
        warn(path + ": descrip names unknown modality '" + value + "'; ignored");
      }
    } else if (key == "units") {
      t.units = value;
    } else if (key == "suvbw") {
      char* end = nullptr;
      const double x = std::strtod(value.c_str(), &end);
      if (end != value.c_str() && *end == '\0' && std::isfinite(x) && x >= 0)
        t.suv_factor = x;
      else
        warn(path + ": descrip has a bad suvbw '" + value + "'; ignored");
    }
  }
  return t;
}

// "kg=72;m=1.78;sex=M", as save_nifti writes a PET's patient figures into
// aux_file. Anything else there (other tools keep a file name) is not ours
// and is left alone; a field that does not parse stays unknown.
PatientBody parse_patient(const std::string& aux) {
  std::istringstream s(aux);
  std::string item;
  PatientBody found;
  bool ours = !aux.empty();
  while (ours && std::getline(s, item, ';')) {
    const size_t eq = item.find('=');
    const std::string key = eq == std::string::npos ? "" : item.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : item.substr(eq + 1);
    char* end = nullptr;
    const double x = std::strtod(value.c_str(), &end);
    const bool number = !value.empty() && *end == '\0' && std::isfinite(x) && x > 0;
    if (key == "kg" && number) found.weight_kg = x;
    else if (key == "m" && number) found.size_m = x;
    else if (key == "sex" && (value == "M" || value == "F")) found.sex = value[0];
    else ours = false;
  }
  return ours ? found : PatientBody{};
}

// ---- writing --------------------------------------------------------------

bool ends_with_gz(const std::string& path) {
  return path.size() >= 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
}

// Writes header bytes and data to a temporary file next to `path` and renames
// it over `path` (host/io/file_io.h), so a failed write never leaves a
// half-written file there.
void write_file(const std::string& path, const std::vector<unsigned char>& header, const void* data,
                size_t data_bytes) {
  if (fs::path(path).filename().empty()) fail(ErrorKind::File, path, "cannot write: not a file name");
  AtomicPath out(path);
  // "T" writes a plain file through the same gz calls.
  gzFile f = gzopen(out.temp().c_str(), ends_with_gz(path) ? "wb6" : "wbT");
  if (!f) fail(ErrorKind::File, path, "cannot create temporary file " + out.temp() + ": " + errno_text());
  auto put = [&](const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t done = 0; done < n;) {
      const unsigned len = unsigned(std::min(n - done, kIoChunk));
      if (gzwrite(f, b + done, len) != int(len)) return false;
      done += len;
    }
    return true;
  };
  const bool ok = put(header.data(), header.size()) && put(data, data_bytes);
  const int rc = gzclose(f);
  if (!ok || rc != Z_OK) fail(ErrorKind::File, path, "write failed: " + errno_text());
  out.commit();
}

// Tag values may not contain the separators; anything odd becomes '_'.
std::string tag_safe(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (c == ';' || c == '=' || c < 0x20 || c > 0x7e) c = '_';
  return out;
}

// The patient's known figures, "" when none is known; %.4g keeps the
// longest ("kg=123.4;m=1.234;sex=F") within aux_file's 23 characters.
std::string patient_tag(const PatientBody& b) {
  std::string tag;
  auto add = [&](const std::string& item) { tag += (tag.empty() ? "" : ";") + item; };
  char n[32];
  if (b.weight_kg > 0 && std::isfinite(b.weight_kg)) {
    std::snprintf(n, sizeof n, "kg=%.4g", b.weight_kg);
    add(n);
  }
  if (b.size_m > 0 && std::isfinite(b.size_m)) {
    std::snprintf(n, sizeof n, "m=%.4g", b.size_m);
    add(n);
  }
  if (b.sex == 'M' || b.sex == 'F') add(std::string("sex=") + b.sex);
  return tag;
}

std::string make_tag(const Volume& v, const std::string& path) {
  constexpr size_t kMax = 79;  // descrip is 80 bytes with its NUL
  auto build = [&](const std::string& units) {
    char suv[40];
    std::snprintf(suv, sizeof suv, "%.17g", v.suv_factor);  // 17 digits: the double comes back
    return std::string(kTagPrefix) + "modality=" + modality_name(v.modality) + ";units=" + units +
           ";suvbw=" + suv;
  };
  const std::string units = tag_safe(v.units);
  std::string tag = build(units);
  if (tag.size() <= kMax) return tag;
  const size_t over = tag.size() - kMax;
  warn(path + ": units '" + v.units + "' shortened to fit the 80-byte descrip field");
  return build(units.substr(0, units.size() > over ? units.size() - over : 0));
}

}  // namespace

namespace {

// The loader on any input; `path` names it in messages.
// The header's dimensions, each checked: 1 to 7 of them, each >= 1, the
// first three and the rest each under 2^31 in product.
struct Extent {
  int64_t ndim = 0;
  int64_t d[8] = {};
  int64_t voxels = 1;  // d[1] * d[2] * d[3]
  int64_t frames = 1;  // d[4] * ... * d[7]
};

Extent checked_extent(const Header& h, const std::string& path) {
  Extent e;
  const int64_t ndim = e.ndim = h.dim[0];
  if (ndim < 1 || ndim > 7)
    fail(ErrorKind::Format, path, "dim[0] (number of dimensions) is " + std::to_string(ndim) + ", expected 1..7");
  int64_t* d = e.d;
  for (int i = 1; i < 8; ++i) {
    d[i] = i <= ndim ? h.dim[i] : 1;
    if (d[i] < 1)
      fail(ErrorKind::Format, path,
           "dim[" + std::to_string(i) + "] is " + std::to_string(d[i]) + ": dimensions must be >= 1");
  }
  // 2^31 voxels is validate_geometry's limit too; checking each factor first
  // keeps the product from overflowing.
  constexpr int64_t kMaxVoxels = int64_t(std::numeric_limits<int32_t>::max());
  int64_t& voxels = e.voxels;
  for (int i = 1; i <= 3; ++i) {
    if (d[i] > kMaxVoxels || voxels * d[i] > kMaxVoxels)
      fail(ErrorKind::Format, path,
           "dimensions " + std::to_string(d[1]) + "x" + std::to_string(d[2]) + "x" + std::to_string(d[3]) +
               " overflow: more than 2^31 voxels");
    voxels *= d[i];
  }
  int64_t& frames = e.frames;
  for (int i = 4; i <= 7; ++i) {
    if (d[i] > kMaxVoxels || frames * d[i] > kMaxVoxels)
      fail(ErrorKind::Format, path, "dimensions 4 to 7 overflow: more than 2^31 volumes");
    frames *= d[i];
  }
  return e;
}

// Bytes per voxel of a supported datatype that bitpix agrees with.
int checked_bytes_per_voxel(const Header& h, const std::string& path) {
  const int nbyper = bytes_per_voxel(h.datatype);
  if (nbyper == 0) {
    if (nifti_is_valid_datatype(h.datatype))
      fail(ErrorKind::Format, path,
           "unsupported datatype " + std::to_string(h.datatype) + " (" + nifti_datatype_string(h.datatype) +
               "); expected u8, i8, i16, u16, i32, u32, f32 or f64");
    fail(ErrorKind::Format, path, "unknown datatype " + std::to_string(h.datatype));
  }
  if (h.bitpix != 8 * nbyper)
    fail(ErrorKind::Format, path,
         "bitpix " + std::to_string(h.bitpix) + " is inconsistent with datatype " + nifti_datatype_string(h.datatype) +
             " (expected " + std::to_string(8 * nbyper) + ")");

  return nbyper;
}

// Where the data starts: a whole number of bytes after the header.
int64_t checked_vox_offset(const Header& h, const std::string& path) {
  const double vo = h.vox_offset;
  if (!std::isfinite(vo) || vo < h.header_size || vo != std::floor(vo) || vo > 0x1p52)
    fail(ErrorKind::Format, path,
         "vox_offset " + num(vo) + " is invalid (must be a whole number >= " + std::to_string(h.header_size) + ")");
  return int64_t(vo);

}

// Reads past the extensions up to vox_offset (reading, so that it works
// for gzip too).
void skip_to_data(Input& file, const Header& h, int64_t vox_offset, const std::string& path) {
  int64_t pos = h.header_size;
  unsigned char skip[4096];
  while (pos < vox_offset) {
    const size_t n = size_t(std::min<int64_t>(vox_offset - pos, int64_t(sizeof skip)));
    const size_t got = read_some(file, skip, n);
    if (got < n)
      fail(ErrorKind::Format, path,
           "truncated data: the file ends at byte " + std::to_string(pos + int64_t(got)) + ", before vox_offset " +
               std::to_string(vox_offset));
    pos += int64_t(n);
  }

}

Volume load_from(Input& file, const std::string& path, const std::string& name, std::optional<Modality> modality) {
  silence_niftilib();
  const Header h = read_header(file, path);

  // --- validate everything before allocating anything ----------------------
  const Extent e = checked_extent(h, path);
  const int64_t* d = e.d;
  const int nbyper = checked_bytes_per_voxel(h, path);
  const int64_t vox_offset = checked_vox_offset(h, path);
  const glm::ivec3 dims{static_cast<int>(d[1]), static_cast<int>(d[2]), static_cast<int>(d[3])};
  // The file's values and the volume's, before anything is allocated (the
  // other loaders check the same limit).
  check_volume_memory(path, dims, double(nbyper));
  glm::dmat4 affine = header_affine(h, path);
  const double unit = spatial_unit_to_mm(h.xyzt_units);
  if (unit != 1.0)
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 3; ++r) affine[c][r] *= unit;
  validate_geometry(path, dims, affine);

  double slope = h.scl_slope, inter = h.scl_inter;
  if (!std::isfinite(slope) || !std::isfinite(inter)) {
    warn(path + ": scl_slope/scl_inter not finite; values read unscaled");
    slope = 0.0;
  }
  if (slope == 0.0) {  // the standard: slope 0 means no scaling at all
    slope = 1.0;
    inter = 0.0;
  }

  const size_t count = size_t(e.voxels);
  const size_t data_bytes = count * size_t(nbyper);
  // For a plain file the size is known: refuse before allocating.
  const std::optional<uint64_t> size = file.plain_size();
  const bool size_checked = size.has_value();
  if (size_checked) {
    if (*size < uint64_t(vox_offset) + data_bytes)
      fail(ErrorKind::Format, path,
           "truncated data: the file is " + std::to_string(*size) + " bytes, vox_offset " + std::to_string(vox_offset) +
               " + " + std::to_string(data_bytes) + " data bytes needed");
  }
  if (e.frames > 1)
    warn(path + ": " + std::to_string(e.ndim) + "D image with " + std::to_string(e.frames) +
         " volumes; using the first");

  skip_to_data(file, h, vox_offset, path);
  const Tag tag = parse_tag(h.descrip, path);
  const Modality m = modality ? *modality : tag.modality.value_or(Modality::Other);
  auto read = [&](auto type_tag) {
    using T = decltype(type_tag);
    return read_volume<T>(file, h, count, size_checked, name, m, dims, affine, slope, inter,
                          path);
  };
  Volume v;
  switch (h.datatype) {
    case DT_UINT8: v = read(uint8_t{}); break;
    case DT_INT8: v = read(int8_t{}); break;
    case DT_INT16: v = read(int16_t{}); break;
    case DT_UINT16: v = read(uint16_t{}); break;
    case DT_INT32: v = read(int32_t{}); break;
    case DT_UINT32: v = read(uint32_t{}); break;
    case DT_FLOAT32: v = read(float{}); break;
    case DT_FLOAT64: v = read(double{}); break;
  }
  v.units = tag.units;
  v.suv_factor = tag.suv_factor;
  v.patient = parse_patient(h.aux_file);
  return v;
}

}  // namespace

Volume load_nifti(const std::string& path, const std::string& name, std::optional<Modality> modality) {
  FileInput file(path);
  return load_from(file, path, name, modality);
}

Volume load_nifti_memory(std::string_view bytes, const std::string& source, const std::string& name,
                         std::optional<Modality> modality) {
  MemoryInput in(bytes, source);
  return load_from(in, source, name, modality);
}

void save_nifti(const Volume& v, const std::string& path) {
  silence_niftilib();
  validate_geometry(path, v.dims, v.index_to_world);
  if (v.stored.size() != v.voxel_count())
    fail(ErrorKind::Format, path,
         "volume '" + v.name + "' holds " + std::to_string(v.stored.size()) + " values for " +
             std::to_string(v.voxel_count()) + " voxels");

  if (v.registration != glm::dmat4(1.0))
    warn(path + ": the registration transform of '" + v.name + "' is not saved");

  // NIfTI-2: double-precision affine and scaling, so the round trip is exact.
  nifti_2_header h;
  std::memset(&h, 0, sizeof h);
  h.sizeof_hdr = kNifti2HeaderSize;
  std::memcpy(h.magic, "n+2\0\r\n\032\n", 8);
  h.datatype = DT_UINT16;
  h.bitpix = 16;
  h.dim[0] = 3;
  for (int i = 1; i < 8; ++i) h.dim[i] = i <= 3 ? v.dims[i - 1] : 1;
  h.scl_slope = v.value_scale;
  h.scl_inter = v.value_offset;
  h.xyzt_units = NIFTI_UNITS_MM;
  h.sform_code = NIFTI_XFORM_SCANNER_ANAT;
  for (int c = 0; c < 4; ++c) {
    h.srow_x[c] = v.index_to_world[c][0];
    h.srow_y[c] = v.index_to_world[c][1];
    h.srow_z[c] = v.index_to_world[c][2];
  }

  // The qform can only hold rotation, positive spacing and a flip of the third
  // axis; use it when it reproduces the affine.
  double qb, qc, qd, qx, qy, qz, dx, dy, dz, qfac;
  nifti_dmat44_to_quatern(to_nifti(v.index_to_world), &qb, &qc, &qd, &qx, &qy, &qz, &dx, &dy, &dz,
                          &qfac);
  const glm::dmat4 back =
      from_nifti(nifti_quatern_to_dmat44(qb, qc, qd, qx, qy, qz, dx, dy, dz, qfac));
  double err = 0.0;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) err = std::max(err, std::fabs(back[c][r] - v.index_to_world[c][r]));
  const glm::dmat4& a = v.index_to_world;
  const glm::dvec3 sp(glm::length(glm::dvec3(a[0])), glm::length(glm::dvec3(a[1])),
                      glm::length(glm::dvec3(a[2])));
  const double pixdim[8] = {qfac, sp.x, sp.y, sp.z, 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) h.pixdim[i] = pixdim[i];
  if (err <= 1e-6 * std::max({sp.x, sp.y, sp.z})) {
    h.qform_code = NIFTI_XFORM_SCANNER_ANAT;
    h.quatern_b = qb;
    h.quatern_c = qc;
    h.quatern_d = qd;
    h.qoffset_x = qx;
    h.qoffset_y = qy;
    h.qoffset_z = qz;
  }
  std::snprintf(h.descrip, sizeof h.descrip, "%s", make_tag(v, path).c_str());
  std::snprintf(h.aux_file, sizeof h.aux_file, "%s", patient_tag(v.patient).c_str());

  // The header, the 4-byte extension flag (all zero: no extensions), then the
  // data at vox_offset = 544, a multiple of 16.
  h.vox_offset = kNifti2HeaderSize + 4;
  std::vector<unsigned char> header(sizeof h + 4, 0);
  std::memcpy(header.data(), &h, sizeof h);
  write_file(path, header, v.stored.data(), v.stored.size() * sizeof(uint16_t));
}

}  // namespace closeup
