#include "host/analysis/registration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>

#include <itkAffineTransform.h>
#include <itkCommand.h>
#include <itkImage.h>
#include <itkImageMaskSpatialObject.h>
#include <itkImageRegistrationMethodv4.h>
#include <itkMattesMutualInformationImageToImageMetricv4.h>
#include <itkRegistrationParameterScalesFromPhysicalShift.h>
#include <itkRegularStepGradientDescentOptimizerv4.h>
#include <itkVersorRigid3DTransform.h>

#include "host/core/error.h"

namespace closeup {
namespace {

using Image = itk::Image<float, 3>;
using MaskImage = itk::Image<unsigned char, 3>;
using Mask = itk::ImageMaskSpatialObject<3>;
using Rigid = itk::VersorRigid3DTransform<double>;
using Affine = itk::AffineTransform<double, 3>;
using Optimizer = itk::RegularStepGradientDescentOptimizerv4<double>;
using Metric = itk::MattesMutualInformationImageToImageMetricv4<Image, Image>;

// RAS <-> LPS: D = diag(-1, -1, 1), its own inverse.
const glm::dmat4 kLps(glm::dvec4(-1, 0, 0, 0), glm::dvec4(0, -1, 0, 0), glm::dvec4(0, 0, 1, 0), glm::dvec4(0, 0, 0, 1));

// A CT block-averaged to about `spacing_mm` per axis, as an ITK image in LPS
// (voxel_to_world is the grid's map into its world), with its body mask
// (voxels above body_hu) and the mask's centre of mass (LPS).
struct Working {
  Image::Pointer image;
  MaskImage::Pointer mask;
  glm::dvec3 body_center_lps{0.0};
  size_t body_voxels = 0;
};

Working working_image(const Volume& v, const glm::dmat4& voxel_to_world, double spacing_mm, double body_hu) {
  glm::ivec3 f(1), n(1);
  for (int a = 0; a < 3; ++a) {
    const double sp = glm::length(glm::dvec3(voxel_to_world[a]));
    f[a] = std::clamp(int(std::lround(spacing_mm / sp)), 1, std::max(1, v.dims[a] / 2));
    n[a] = std::max(1, v.dims[a] / f[a]);
  }
  // The block's centre: index (f - 1) / 2 of the source grid.
  const glm::dmat4 lps = kLps * voxel_to_world;
  Image::Pointer img = Image::New();
  MaskImage::Pointer mask = MaskImage::New();
  Image::RegionType region;
  Image::SpacingType spacing;
  Image::PointType origin;
  Image::DirectionType direction;
  const glm::dvec3 o(lps * glm::dvec4(0.5 * (f.x - 1), 0.5 * (f.y - 1), 0.5 * (f.z - 1), 1.0));
  for (int a = 0; a < 3; ++a) {
    region.SetSize(a, n[a]);
    const glm::dvec3 col(lps[a]);
    spacing[a] = glm::length(col) * f[a];
    origin[a] = o[a];
    for (int r = 0; r < 3; ++r) direction[r][a] = col[r] / glm::length(col);
  }
  for (auto* im : {static_cast<itk::ImageBase<3>*>(img.GetPointer()), static_cast<itk::ImageBase<3>*>(mask.GetPointer())}) {
    im->SetRegions(region);
    im->SetSpacing(spacing);
    im->SetOrigin(origin);
    im->SetDirection(direction);
  }
  img->Allocate();
  mask->Allocate();
  float* out = img->GetBufferPointer();
  unsigned char* m = mask->GetBufferPointer();
  const double inv = 1.0 / (double(f.x) * f.y * f.z);
  Working w;
  glm::dvec3 sum(0.0);
  for (int k = 0; k < n.z; ++k)
    for (int j = 0; j < n.y; ++j)
      for (int i = 0; i < n.x; ++i) {
        double acc = 0;
        for (int c = 0; c < f.z; ++c)
          for (int b = 0; b < f.y; ++b)
            for (int a = 0; a < f.x; ++a) acc += v.value(i * f.x + a, j * f.y + b, k * f.z + c);
        const size_t at = (size_t(k) * n.y + j) * n.x + i;
        out[at] = float(acc * inv);
        m[at] = acc * inv > body_hu ? 1 : 0;
        if (m[at]) {
          sum += glm::dvec3(i, j, k);
          ++w.body_voxels;
        }
      }
  if (w.body_voxels) {
    const glm::dvec3 c = sum / double(w.body_voxels);
    Image::PointType p;
    img->TransformContinuousIndexToPhysicalPoint(itk::ContinuousIndex<double, 3>(&c[0]), p);
    w.body_center_lps = {p[0], p[1], p[2]};
  }
  w.image = img;
  w.mask = mask;
  return w;
}

// An ITK transform x -> M x + offset (LPS) as a 4x4 (glm [col][row]).
template <class T>
glm::dmat4 itk_matrix(const T& t) {
  glm::dmat4 m(1.0);
  const auto a = t.GetMatrix();
  const auto off = t.GetOffset();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m[c][r] = a[r][c];
    m[3][r] = off[r];
  }
  return m;
}

// Counts the optimiser's iterations over every level.
class IterationCounter : public itk::Command {
 public:
  using Self = IterationCounter;
  using Pointer = itk::SmartPointer<Self>;
  itkNewMacro(Self)
  int count = 0;
  void Execute(itk::Object* caller, const itk::EventObject& e) override { Execute(static_cast<const itk::Object*>(caller), e); }
  void Execute(const itk::Object*, const itk::EventObject& e) override {
    if (itk::IterationEvent().CheckEvent(&e)) ++count;
  }
};

struct Stage {
  double metric = 0;
  int iterations = 0;
};

// One multi-resolution registration of `transform` (modified in place).
template <class Transform>
Stage run_stage(const Working& fixed, const Working& moving, Transform* transform, const RegistrationOptions& opt,
                int levels) {
  using Method = itk::ImageRegistrationMethodv4<Image, Image, Transform>;
  auto metric = Metric::New();
  metric->SetNumberOfHistogramBins(opt.histogram_bins);
  metric->SetUseMovingImageGradientFilter(false);
  metric->SetUseFixedImageGradientFilter(false);
  auto mask = Mask::New();
  mask->SetImage(fixed.mask);
  mask->Update();
  metric->SetFixedImageMask(mask);

  auto scales = itk::RegistrationParameterScalesFromPhysicalShift<Metric>::New();
  scales->SetMetric(metric);
  auto optimizer = Optimizer::New();
  optimizer->SetScalesEstimator(scales);
  optimizer->SetDoEstimateLearningRateOnce(false);  // per level: the step follows the level's spacing
  optimizer->SetDoEstimateLearningRateAtEachIteration(false);
  optimizer->SetLearningRate(1.0);
  optimizer->SetMinimumStepLength(opt.min_step);
  optimizer->SetRelaxationFactor(0.5);
  optimizer->SetGradientMagnitudeTolerance(1e-8);
  optimizer->SetNumberOfIterations(opt.max_iterations);
  optimizer->SetReturnBestParametersAndValue(true);
  auto counter = IterationCounter::New();
  optimizer->AddObserver(itk::IterationEvent(), counter);

  auto method = Method::New();
  method->SetFixedImage(fixed.image);
  method->SetMovingImage(moving.image);
  method->SetMetric(metric);
  method->SetOptimizer(optimizer);
  method->SetInitialTransform(transform);
  method->InPlaceOn();
  typename Method::ShrinkFactorsArrayType shrink(levels);
  typename Method::SmoothingSigmasArrayType sigmas(levels);
  typename Method::MetricSamplingPercentageArrayType sampling(levels);
  for (int l = 0; l < levels; ++l) {
    const int s = levels - 1 - l;  // coarsest first
    shrink[l] = 1u << s;
    sigmas[l] = s;                  // voxels of the working grid
    // The same number of samples at every level: the coarse levels use
    // nearly all their voxels, the finest the requested fraction.
    sampling[l] = std::min(1.0, opt.sampling_fraction * double(1u << (3 * s)));
  }
  method->SetNumberOfLevels(levels);
  method->SetShrinkFactorsPerLevel(shrink);
  method->SetSmoothingSigmasPerLevel(sigmas);
  method->SetSmoothingSigmasAreSpecifiedInPhysicalUnits(false);
  method->SetMetricSamplingStrategy(Method::MetricSamplingStrategyEnum::REGULAR);
  method->SetMetricSamplingPercentagePerLevel(sampling);
  method->MetricSamplingReinitializeSeed(20240521);
  method->Update();
  return {optimizer->GetValue(), counter->count};
}

}  // namespace

RegistrationKind parse_registration_kind(const std::string& text, const std::string& what) {
  if (text == "rigid") return RegistrationKind::Rigid;
  if (text == "affine") return RegistrationKind::Affine;
  throw Error(what + ": '" + text + "' is not a registration (expected rigid or affine)");
}

const char* registration_kind_name(RegistrationKind k) { return k == RegistrationKind::Affine ? "affine" : "rigid"; }

RegistrationResult register_ct(const Volume& baseline_ct, const Volume& follow_up_ct, const RegistrationOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(opt.working_spacing_mm > 0) || opt.levels < 1 || opt.levels > 5 || !(opt.sampling_fraction > 0) ||
      opt.sampling_fraction > 1 || opt.histogram_bins < 8 || opt.max_iterations < 1)
    throw Error("registration: bad options (spacing > 0, 1-5 levels, sampling in (0, 1], >= 8 bins, >= 1 iteration)");
  // Fixed: the baseline in its world; moving: the follow-up in its own
  // world (its registration is what this finds).
  const Working fixed = working_image(baseline_ct, baseline_ct.voxel_to_world(), opt.working_spacing_mm, opt.body_hu);
  const Working moving = working_image(follow_up_ct, follow_up_ct.index_to_world, opt.working_spacing_mm, opt.body_hu);
  for (const auto& [w, who] : {std::pair{&fixed, &baseline_ct}, {&moving, &follow_up_ct}})
    if (w->body_voxels == 0)
      throw Error("registration: " + who->name + " holds no voxel above " + std::to_string(int(opt.body_hu)) +
                  " HU (is it a CT?)");

  RegistrationResult r;
  r.kind = opt.kind;
  try {
    // ITK maps fixed points to moving points (LPS): the start is the inverse
    // of `initial` conjugated into LPS, or the shift between the bodies'
    // centres of mass.
    auto rigid = Rigid::New();
    Rigid::InputPointType center;
    for (int a = 0; a < 3; ++a) center[a] = fixed.body_center_lps[a];
    rigid->SetCenter(center);
    if (opt.initial) {
      const glm::dmat4 start = kLps * glm::inverse(*opt.initial) * kLps;
      Rigid::MatrixType m;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) m[i][j] = start[j][i];
      rigid->SetMatrix(m, 1e-6);
      const glm::dvec3 c = fixed.body_center_lps;
      const glm::dvec3 t = glm::dvec3(start * glm::dvec4(c, 1.0)) - c;
      rigid->SetTranslation(Rigid::OutputVectorType(&t[0]));
    } else {
      const glm::dvec3 t = moving.body_center_lps - fixed.body_center_lps;
      rigid->SetTranslation(Rigid::OutputVectorType(&t[0]));
    }
    Stage s = run_stage(fixed, moving, rigid.GetPointer(), opt, opt.levels);
    glm::dmat4 itk_map = itk_matrix(*rigid);
    if (opt.kind == RegistrationKind::Affine) {
      auto affine = Affine::New();
      affine->SetCenter(rigid->GetCenter());
      affine->SetMatrix(rigid->GetMatrix());
      affine->SetTranslation(rigid->GetTranslation());
      const Stage a = run_stage(fixed, moving, affine.GetPointer(), opt, std::min(opt.levels, 2));
      s = {a.metric, s.iterations + a.iterations};
      itk_map = itk_matrix(*affine);
    }
    r.metric = s.metric;
    r.iterations = s.iterations;
    r.follow_up_to_baseline = glm::inverse(kLps * itk_map * kLps);
  } catch (const std::exception& e) {
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    throw Error("registration: ITK failed: " + what);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

TransformDifference transform_difference(const glm::dmat4& a, const glm::dmat4& b, const glm::dvec3& at) {
  // The rotation between them: the polar parts' relative rotation, its
  // angle from the trace.
  auto rotation = [](const glm::dmat3& m) {
    glm::dmat3 q = m;
    for (int it = 0; it < 30; ++it) q = 0.5 * (q + glm::transpose(glm::inverse(q)));  // polar decomposition
    return q;
  };
  const glm::dmat3 rel = glm::transpose(rotation(glm::dmat3(a))) * rotation(glm::dmat3(b));
  const double c = std::clamp(0.5 * (rel[0][0] + rel[1][1] + rel[2][2] - 1.0), -1.0, 1.0);
  TransformDifference d;
  d.rotation_deg = glm::degrees(std::acos(c));
  d.shift_mm = glm::length(glm::dvec3(a * glm::dvec4(at, 1.0)) - glm::dvec3(b * glm::dvec4(at, 1.0)));
  return d;
}

std::string registration_summary(const RegistrationResult& r) {
  char b[160];
  std::snprintf(b, sizeof b, "%s registration: metric %.4f, %d iterations, %.1f s", registration_kind_name(r.kind),
                r.metric, r.iterations, r.seconds);
  return b;
}

}  // namespace closeup
