// The source study's identifiers, read from a DICOM volume's first file
// (our own parser, host/io/dicom/data_set.h), for the report and its DICOM
// Secondary Capture. NIfTI and NRRD carry none: they stay unknown, never
// made up.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "host/scene/scene.h"

namespace closeup {

struct StudyIdentifiers {
  std::string source;                                  // the file they were read from; "" = none known
  std::string patient_name, patient_id, patient_birth_date, patient_sex;
  std::string study_uid, study_id, study_date, study_time, accession_number, study_description,
      referring_physician;
  bool known() const { return !source.empty(); }
  // (label, value) pairs of the identifiers that are present, for the report.
  std::vector<std::pair<std::string, std::string>> fields() const;
};

// From the file of a DICOM volume spec (a file, DIR, or DIR#SeriesInstanceUID);
// unknown (empty) for anything else. Throws Error when the spec names DICOM
// that cannot be read.
StudyIdentifiers read_study_identifiers(const std::string& spec);

// The scene's: from its reference volume when it is DICOM, else from the
// first DICOM volume, else unknown.
StudyIdentifiers scene_study_identifiers(const Scene& scene);

}  // namespace closeup
