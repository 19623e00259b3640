// The report's DICOM Secondary Capture (report.h), written with GDCM.
#include <gdcmAttribute.h>
#include <gdcmImageWriter.h>
#include <gdcmUIDGenerator.h>

#include <ctime>

#include "host/analysis/report.h"
#include "host/core/error.h"
#include "host/io/file_io.h"

namespace closeup {

namespace {

void put(gdcm::DataSet& ds, uint16_t group, uint16_t element, const char* vr, const std::string& value) {
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(gdcm::VR::GetVRType(vr));
  std::string v = value;
  // Even lengths: UIDs pad with a NUL, text with a space.
  if (v.size() % 2) v += std::string(vr) == "UI" ? '\0' : ' ';
  de.SetByteValue(v.data(), uint32_t(v.size()));
  ds.Replace(de);
}

}  // namespace

void write_secondary_capture(const ReportImage& frame, const StudyIdentifiers& study, const std::string& description,
                             const std::string& path) {
  if (frame.width <= 0 || frame.height <= 0) throw Error(path + ": no image to write");
  gdcm::ImageWriter w;
  gdcm::Image& im = w.GetImage();
  im.SetNumberOfDimensions(2);
  im.SetDimension(0, unsigned(frame.width));
  im.SetDimension(1, unsigned(frame.height));
  gdcm::PixelFormat pf(gdcm::PixelFormat::UINT8);
  pf.SetSamplesPerPixel(3);
  im.SetPixelFormat(pf);
  im.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::RGB);
  im.SetPlanarConfiguration(0);
  im.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  std::string rgb(size_t(frame.width) * frame.height * 3, '\0');
  for (size_t i = 0; i < size_t(frame.width) * frame.height; ++i)
    for (int c = 0; c < 3; ++c) rgb[3 * i + c] = char(frame.rgba[4 * i + c]);
  gdcm::DataElement pixels(gdcm::Tag(0x7fe0, 0x0010));
  pixels.SetByteValue(rgb.data(), uint32_t(rgb.size()));
  im.SetDataElement(pixels);

  gdcm::DataSet& ds = w.GetFile().GetDataSet();
  gdcm::UIDGenerator uid;
  const std::string series_uid = uid.Generate(), sop_uid = uid.Generate();
  // A study of its own only when the source study's is unknown (DICOM needs one).
  const std::string study_uid = study.study_uid.empty() ? std::string(uid.Generate()) : study.study_uid;
  put(ds, 0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.7");  // Secondary Capture Image Storage
  put(ds, 0x0008, 0x0018, "UI", sop_uid);
  put(ds, 0x0008, 0x0060, "CS", "OT");
  put(ds, 0x0008, 0x0064, "CS", "WSD");  // ConversionType: workstation
  put(ds, 0x0008, 0x103E, "LO", "closeup report");
  put(ds, 0x0020, 0x000D, "UI", study_uid);
  put(ds, 0x0020, 0x000E, "UI", series_uid);
  put(ds, 0x0020, 0x0011, "IS", "9001");
  put(ds, 0x0020, 0x0013, "IS", "1");
  char date[16], time_s[16];
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::strftime(date, sizeof date, "%Y%m%d", &tm);
  std::strftime(time_s, sizeof time_s, "%H%M%S", &tm);
  put(ds, 0x0008, 0x0023, "DA", date);    // ContentDate
  put(ds, 0x0008, 0x0033, "TM", time_s);  // ContentTime
  // The patient module is type 2: present, empty when unknown.
  put(ds, 0x0010, 0x0010, "PN", study.patient_name);
  put(ds, 0x0010, 0x0020, "LO", study.patient_id);
  put(ds, 0x0010, 0x0030, "DA", study.patient_birth_date);
  put(ds, 0x0010, 0x0040, "CS", study.patient_sex);
  put(ds, 0x0008, 0x0020, "DA", study.study_date);
  put(ds, 0x0008, 0x0030, "TM", study.study_time);
  put(ds, 0x0008, 0x0050, "SH", study.accession_number);
  put(ds, 0x0008, 0x0090, "PN", study.referring_physician);
  put(ds, 0x0020, 0x0010, "SH", study.study_id);
  if (!study.study_description.empty()) put(ds, 0x0008, 0x1030, "LO", study.study_description);
  put(ds, 0x0020, 0x4000, "LT", description);  // ImageComments: the session file's text
  put(ds, 0x0028, 0x0004, "CS", "RGB");          // GDCM's helper looks here before the image's own

  AtomicPath out(path);
  w.SetFileName(out.temp().c_str());
  if (!w.Write()) throw Error(path + ": GDCM could not write the Secondary Capture");
  out.commit();
}

}  // namespace closeup
