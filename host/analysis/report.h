// The report that goes back to the PACS: a PDF (cairo) of
// the rendered frame, the study's identifiers when known and a table of the
// closeups (kind, modalities, style, SUV figures, annotation); and the frame
// as a DICOM Secondary Capture image (GDCM) in a new series of the source
// study, carrying the session file's text as its description. Both are
// written to a temporary file and renamed (host/io/file_io.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "host/analysis/closeup_table.h"
#include "host/analysis/study_identifiers.h"
#include "host/scene/scene.h"

namespace closeup {

struct ReportImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;        // rows top to bottom, W x H x 4
};

struct ReportContent {
  std::string title = "closeup report";
  std::string session_name;         // the session file, as given
  StudyIdentifiers study;
  ReportImage frame;
  std::vector<CloseupRow> rows;
  std::string mtv_threshold;        // "41%", for the table's note
  // A follow-up reading's response (Scene::response): its table follows
  // the closeups'; empty: none.
  ResponseSummary response;
};

// A4 pages: the header and identifiers, the frame, then the closeups' table
// and the response's (over as many pages as they need). Throws Error when the file cannot be written.
void write_report_pdf(const ReportContent& r, const std::string& path);

// A Secondary Capture Image Storage file (1.2.840.10008.5.1.4.1.1.7), RGB,
// explicit VR little endian: the patient and study identifiers of `study`
// where known (none where not: never made up), a new SeriesInstanceUID and
// SOPInstanceUID, Modality OT, SeriesDescription "closeup report", and
// `description` (the session file's text) as ImageComments (0020,4000).
void write_secondary_capture(const ReportImage& frame, const StudyIdentifiers& study, const std::string& description,
                             const std::string& path);

}  // namespace closeup
