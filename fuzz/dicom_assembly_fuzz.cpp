// The geometry checks and sorting of a DICOM series, and the SUV rules, on
// header values chosen by the fuzzer (NaN, infinities, huge, tiny, equal),
// without GDCM in the way.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <limits>
#include <vector>

#include "fuzz/fuzz_common.h"
#include "host/io/dicom/series.h"
#include "host/io/suv.h"

namespace {

double any_double(FuzzedDataProvider& p) {
  switch (p.ConsumeIntegralInRange<int>(0, 7)) {
    case 0: return std::numeric_limits<double>::quiet_NaN();
    case 1: return std::numeric_limits<double>::infinity();
    case 2: return -std::numeric_limits<double>::infinity();
    case 3: return 0.0;
    case 4: return double(p.ConsumeIntegralInRange<int>(-4, 4));
    case 5: return p.ConsumeFloatingPointInRange<double>(-1e3, 1e3);
    default: return p.ConsumeFloatingPoint<double>();
  }
}

glm::dvec3 any_vec(FuzzedDataProvider& p) { return {any_double(p), any_double(p), any_double(p)}; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider p(data, size);
  std::vector<closeup::SliceHeader> slices(p.ConsumeIntegralInRange<size_t>(1, 12));
  const bool regular = p.ConsumeBool();  // a plausible stack to start from
  for (size_t i = 0; i < slices.size(); ++i) {
    closeup::SliceHeader& s = slices[i];
    s.source = "slice" + std::to_string(i);
    s.rows = p.ConsumeIntegralInRange<int>(-1, 70000);
    s.columns = p.ConsumeBool() ? s.rows : p.ConsumeIntegralInRange<int>(-1, 70000);
    s.frames = p.ConsumeIntegralInRange<int>(0, 3);
    s.bits_allocated = p.PickValueInArray({0, 8, 12, 16, 32, 64});
    s.samples_per_pixel = p.ConsumeIntegralInRange<int>(0, 3);
    s.has_position = p.ConsumeBool();
    s.has_orientation = p.ConsumeBool();
    s.has_spacing = p.ConsumeBool();
    if (regular) {
      s.position = glm::dvec3(0, 0, double(i) * 2.0) + any_vec(p) * 1e-3;
      s.row_dir = {1, 0, 0};
      s.col_dir = {0, 1, 0};
      s.pixel_spacing = {0.5, 0.5};
      if (p.ConsumeBool()) s.position = any_vec(p);
    } else {
      s.position = any_vec(p);
      s.row_dir = any_vec(p);
      s.col_dir = any_vec(p);
      s.pixel_spacing = {any_double(p), any_double(p)};
    }
    s.slice_thickness = any_double(p);
    s.spacing_between_slices = any_double(p);
  }
  try {
    const closeup::SeriesGeometry g = closeup::assemble_series(slices, "fuzz");
    if (g.order.size() != slices.size() || g.slot.size() != slices.size()) __builtin_trap();
    for (size_t z : g.slot)
      if (z >= size_t(g.nz)) __builtin_trap();
  } catch (const closeup::Error&) {
  }

  std::vector<closeup::PetTags> pet(1 + p.ConsumeIntegralInRange<int>(0, 2));
  for (closeup::PetTags& t : pet)
    for (std::string* f : {&t.units, &t.corrected_image, &t.decay_correction, &t.patient_weight, &t.patient_size,
                           &t.patient_sex, &t.total_dose, &t.half_life, &t.injection_datetime, &t.injection_time,
                           &t.series_date, &t.series_time, &t.acquisition_date, &t.acquisition_time,
                           &t.frame_duration, &t.ge_scan_datetime, &t.philips_suv_factor,
                           &t.philips_activity_factor})
      *f = p.ConsumeRandomLengthString(24);
  const closeup::SuvDerivation suv = closeup::derive_suv(pet);
  if (!(suv.suv_factor >= 0.0) || !std::isfinite(suv.suv_factor)) __builtin_trap();
  for (double s : suv.slice_scale)
    if (!std::isfinite(s)) __builtin_trap();
  return 0;
}
