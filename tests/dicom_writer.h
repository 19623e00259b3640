// Writes synthetic DICOM series with GDCM for the tests (CT and PET slices,
// any geometry, extra tags and a radiopharmaceutical item): used by
// dicom_io_test, the SUV end-to-end test and report_test.
#pragma once

#include <gdcmDataSet.h>
#include <gdcmItem.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmWriter.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

namespace closeup_test {

namespace fs = std::filesystem;

inline void put(gdcm::DataSet& ds, uint16_t g, uint16_t e, gdcm::VR vr, std::string value) {
  if (value.size() % 2) value += vr == gdcm::VR::UI ? '\0' : ' ';
  gdcm::DataElement de(gdcm::Tag(g, e));
  de.SetVR(vr);
  de.SetByteValue(value.data(), uint32_t(value.size()));
  ds.Replace(de);
}

inline void put_us(gdcm::DataSet& ds, uint16_t g, uint16_t e, uint16_t v) {
  gdcm::DataElement de(gdcm::Tag(g, e));
  de.SetVR(gdcm::VR::US);
  de.SetByteValue(reinterpret_cast<const char*>(&v), 2);
  ds.Replace(de);
}

inline std::string ds3(glm::dvec3 v) {
  char b[128];
  std::snprintf(b, sizeof b, "%.6f\\%.6f\\%.6f", v.x, v.y, v.z);
  return b;
}

struct SliceSpec {
  std::string series_uid = "1.2.826.0.1.3680043.2.1125.77.1";
  std::string modality = "CT";
  int rows = 4, cols = 5;
  glm::dvec3 ipp{0.0};
  glm::dvec3 row{1, 0, 0}, col{0, 1, 0};
  glm::dvec2 spacing{0.8, 0.6};  // (between rows, between columns)
  double slope = 1.0, intercept = -1024.0;
  std::vector<int16_t> pixels;   // rows*cols, row-major
  std::map<std::pair<uint16_t, uint16_t>, std::pair<gdcm::VR::VRType, std::string>> extra;
  std::map<std::pair<uint16_t, uint16_t>, std::string> radiopharmaceutical;  // (0054,0016) item, VR DS/TM/DT
  bool implicit_vr = false;      // Implicit VR Little Endian (private elements then carry no VR)
};

inline int g_instance = 0;

inline void write_slice(const fs::path& path, const SliceSpec& s) {
  gdcm::Writer w;
  w.SetFileName(path.string().c_str());
  gdcm::DataSet& ds = w.GetFile().GetDataSet();
  const bool pet = s.modality == "PT";
  put(ds, 0x0008, 0x0016, gdcm::VR::UI, pet ? "1.2.840.10008.5.1.4.1.1.128" : "1.2.840.10008.5.1.4.1.1.2");
  put(ds, 0x0008, 0x0018, gdcm::VR::UI, "1.2.826.0.1.3680043.2.1125.88." + std::to_string(++g_instance));
  put(ds, 0x0008, 0x0060, gdcm::VR::CS, s.modality);
  put(ds, 0x0008, 0x103e, gdcm::VR::LO, "synthetic " + s.modality);
  put(ds, 0x0020, 0x000d, gdcm::VR::UI, "1.2.826.0.1.3680043.2.1125.66.1");
  put(ds, 0x0020, 0x000e, gdcm::VR::UI, s.series_uid);
  put(ds, 0x0020, 0x0013, gdcm::VR::IS, std::to_string(g_instance));
  put(ds, 0x0020, 0x0032, gdcm::VR::DS, ds3(s.ipp));
  put(ds, 0x0020, 0x0037, gdcm::VR::DS, ds3(s.row) + "\\" + ds3(s.col));
  char sp[64];
  std::snprintf(sp, sizeof sp, "%.6f\\%.6f", s.spacing.x, s.spacing.y);
  put(ds, 0x0028, 0x0030, gdcm::VR::DS, sp);
  put(ds, 0x0018, 0x0050, gdcm::VR::DS, "7.5");  // deliberately not the spacing
  put_us(ds, 0x0028, 0x0002, 1);
  put(ds, 0x0028, 0x0004, gdcm::VR::CS, "MONOCHROME2");
  put_us(ds, 0x0028, 0x0010, uint16_t(s.rows));
  put_us(ds, 0x0028, 0x0011, uint16_t(s.cols));
  put_us(ds, 0x0028, 0x0100, 16);
  put_us(ds, 0x0028, 0x0101, 16);
  put_us(ds, 0x0028, 0x0102, 15);
  put_us(ds, 0x0028, 0x0103, 1);
  char num[64];
  std::snprintf(num, sizeof num, "%.10g", s.slope);
  put(ds, 0x0028, 0x1053, gdcm::VR::DS, num);
  std::snprintf(num, sizeof num, "%.10g", s.intercept);
  put(ds, 0x0028, 0x1052, gdcm::VR::DS, num);
  for (const auto& [tag, v] : s.extra) put(ds, tag.first, tag.second, gdcm::VR(v.first), v.second);
  if (!s.radiopharmaceutical.empty()) {
    gdcm::Item item;
    item.SetVLToUndefined();
    gdcm::DataSet& nested = item.GetNestedDataSet();
    for (const auto& [tag, v] : s.radiopharmaceutical) {
      const gdcm::VR vr = tag.second == 0x1072 ? gdcm::VR::TM : tag.second == 0x1078 ? gdcm::VR::DT : gdcm::VR::DS;
      put(nested, tag.first, tag.second, vr, v);
    }
    gdcm::SmartPointer<gdcm::SequenceOfItems> sq = new gdcm::SequenceOfItems;
    sq->SetLengthToUndefined();
    sq->AddItem(item);
    gdcm::DataElement de(gdcm::Tag(0x0054, 0x0016));
    de.SetVR(gdcm::VR::SQ);
    de.SetValue(*sq);
    de.SetVLToUndefined();
    ds.Replace(de);
  }
  std::vector<int16_t> px = s.pixels;
  px.resize(size_t(s.rows) * s.cols, 0);
  gdcm::DataElement pd(gdcm::Tag(0x7fe0, 0x0010));
  pd.SetVR(gdcm::VR::OW);
  pd.SetByteValue(reinterpret_cast<const char*>(px.data()), uint32_t(px.size() * 2));
  ds.Replace(pd);
  w.GetFile().GetHeader().SetDataSetTransferSyntax(s.implicit_vr ? gdcm::TransferSyntax::ImplicitVRLittleEndian
                                                                  : gdcm::TransferSyntax::ExplicitVRLittleEndian);
  ASSERT_TRUE(w.Write()) << path;
}

// Pixel value of slice z at (i, j): distinct per slice and voxel.
inline int16_t pattern(int z, int i, int j) { return int16_t(1000 + 100 * z + 10 * j + i); }

// Writes `positions.size()` slices along `normal` at the given offsets (mm)
// from `origin`, each with pattern(z), in the order given by `file_order`.
inline std::vector<SliceSpec> stack(const std::vector<double>& offsets, glm::dvec3 origin, glm::dvec3 row, glm::dvec3 col,
                             glm::dvec3 shift_per_mm = glm::dvec3(0.0)) {
  std::vector<SliceSpec> out;
  const glm::dvec3 n = glm::cross(row, col);
  for (size_t z = 0; z < offsets.size(); ++z) {
    SliceSpec s;
    s.row = row;
    s.col = col;
    s.ipp = origin + n * offsets[z] + shift_per_mm * offsets[z];
    for (int j = 0; j < s.rows; ++j)
      for (int i = 0; i < s.cols; ++i) s.pixels.push_back(pattern(int(z), i, j));
    out.push_back(s);
  }
  return out;
}

inline void write_stack(const fs::path& dir, const std::vector<SliceSpec>& slices, const std::vector<int>& file_order) {
  for (size_t f = 0; f < file_order.size(); ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "IM%04d", int(f) * 7 % 13);  // names unrelated to position
    write_slice(dir / (std::string(name) + "_" + std::to_string(f)), slices[size_t(file_order[f])]);
  }
}

}  // namespace closeup_test
