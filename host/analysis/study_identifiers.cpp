#include "host/analysis/study_identifiers.h"

#include <algorithm>
#include <filesystem>

#include "host/core/error.h"
#include "host/io/dicom/data_set.h"
#include "host/io/file_io.h"

namespace closeup {

namespace fs = std::filesystem;

std::vector<std::pair<std::string, std::string>> StudyIdentifiers::fields() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [label, value] : std::vector<std::pair<std::string, std::string>>{
           {"Patient", patient_name},
           {"Patient ID", patient_id},
           {"Birth date", patient_birth_date},
           {"Sex", patient_sex},
           {"Study", study_description},
           {"Study date", study_date},
           {"Study time", study_time},
           {"Study ID", study_id},
           {"Accession", accession_number},
           {"Referring", referring_physician},
           {"Study UID", study_uid}})
    if (!value.empty()) out.push_back({label, value});
  return out;
}

namespace {

// A DICOM file is at least its 128-byte preamble and "DICM", or parses.
bool looks_dicom(const std::string& bytes) { return bytes.size() >= 132 && bytes.compare(128, 4, "DICM") == 0; }

constexpr size_t kHeaderLimit = size_t(512) << 20;  // a slice with its pixel data

StudyIdentifiers from_file(const std::string& path, const std::string& bytes) {
  using dicom::tag;
  const dicom::DicomFile f = dicom::parse_data_set(bytes);
  StudyIdentifiers s;
  s.source = path;
  auto get = [&](uint16_t g, uint16_t e) { return dicom::value_string(f, f.top, tag(g, e)); };
  s.patient_name = get(0x0010, 0x0010);
  s.patient_id = get(0x0010, 0x0020);
  s.patient_birth_date = get(0x0010, 0x0030);
  s.patient_sex = get(0x0010, 0x0040);
  s.study_uid = get(0x0020, 0x000D);
  s.study_id = get(0x0020, 0x0010);
  s.study_date = get(0x0008, 0x0020);
  s.study_time = get(0x0008, 0x0030);
  s.accession_number = get(0x0008, 0x0050);
  s.study_description = get(0x0008, 0x1030);
  s.referring_physician = get(0x0008, 0x0090);
  if (s.fields().empty()) s.source.clear();  // a DICOM file without any: unknown
  return s;
}

}  // namespace

StudyIdentifiers read_study_identifiers(const std::string& spec) {
  const auto hash = spec.find('#');
  const std::string path = hash == std::string::npos ? spec : spec.substr(0, hash);
  const std::string uid = hash == std::string::npos ? "" : spec.substr(hash + 1);
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    const std::string bytes = read_file(path, kHeaderLimit, "DICOM file");
    return looks_dicom(bytes) ? from_file(path, bytes) : StudyIdentifiers{};
  }
  if (!fs::is_directory(path, ec)) return {};
  // The first file (in name order) of the series: any DICOM file without a UID.
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(path, fs::directory_options::skip_permission_denied, ec))
    if (e.is_regular_file(ec)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& p : files) {
    const std::string bytes = read_file(p.string(), kHeaderLimit, "DICOM file");
    if (!looks_dicom(bytes)) continue;
    try {
      const dicom::DicomFile f = dicom::parse_data_set(bytes);
      if (!uid.empty() && dicom::value_string(f, f.top, dicom::tag(0x0020, 0x000E)) != uid) continue;
    } catch (const Error&) {
      continue;  // the loader reports broken files; identifiers come from a good one
    }
    return from_file(p.string(), bytes);
  }
  return {};
}

StudyIdentifiers scene_study_identifiers(const Scene& scene) {
  auto path_of = [](const VolumeStyle& v) { return v.resolved_path.empty() ? v.path : v.resolved_path; };
  if (const VolumeStyle* ref = find_volume(scene, scene.overview.reference)) {
    const StudyIdentifiers s = read_study_identifiers(path_of(*ref));
    if (s.known()) return s;
  }
  for (const VolumeStyle& v : scene.volumes) {
    const StudyIdentifiers s = read_study_identifiers(path_of(v));
    if (s.known()) return s;
  }
  return {};
}

}  // namespace closeup
