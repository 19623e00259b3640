// The follow-up reading on the phantom pair (follow_up.h): the registration
// of the follow-up CT to the baseline's (rigid, then affine) against the
// true pose, its time and final metric, then the response table. --scale
// picks the phantom's size (1: the paper's, CT 512x512x162).
#include <cmath>
#include <cstdio>

#include "bench/bench_common.h"
#include "host/analysis/registration.h"
#include "host/analysis/response.h"
#include "host/io/file_io.h"
#include "host/phantom/follow_up.h"

namespace closeup::bench {

int bench_follow_up(const Options& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const Phantom baseline = make_phantom_study(follow_up_baseline_study(), opt.scale);
  const Phantom follow_up = make_follow_up_phantom(opt.scale);
  std::printf("phantom pair at scale %.2f (CT %dx%dx%d): %.1f s to make\n", opt.scale, baseline.ct.dims.x,
              baseline.ct.dims.y, baseline.ct.dims.z, ms_since(t0) / 1000);
  const FollowUpTruth truth = follow_up_truth();
  std::printf("true pose: shift %.1f %.1f %.1f mm, turn %.1f %.1f %.1f deg about x y z\n", truth.shift_mm.x,
              truth.shift_mm.y, truth.shift_mm.z, truth.rotation_deg.x, truth.rotation_deg.y, truth.rotation_deg.z);
  glm::dmat4 found(1.0);
  for (RegistrationKind kind : {RegistrationKind::Rigid, RegistrationKind::Affine}) {
    RegistrationOptions ro;
    ro.kind = kind;
    const RegistrationResult r = register_ct(baseline.ct, follow_up.ct, ro);
    // The error at the baseline's lesions (the worst of them).
    double shift = 0, turn = 0;
    for (const Lesion& l : baseline.lesions) {
      const TransformDifference d = transform_difference(r.follow_up_to_baseline, truth.follow_up_to_baseline, l.center_mm);
      shift = std::max(shift, d.shift_mm);
      turn = d.rotation_deg;
    }
    std::printf("%s; error at the lesions %.3f mm, %.3f deg\n", registration_summary(r).c_str(), shift, turn);
    // The recovered pose (inverse of the registration): what the phantom was made with.
    const glm::dmat4 pose = glm::inverse(r.follow_up_to_baseline);
    // R = Rz(c) Ry(b) Rx(a), as the pose is made: R[0][2] = -sin b, R[1][2] =
    // cos b sin a, R[0][1] = sin c cos b (glm [col][row]).
    const double b = -std::asin(pose[0][2]), a = std::atan2(pose[1][2], pose[2][2]), c = std::atan2(pose[0][1], pose[0][0]);
    std::printf("  recovered pose: shift %.2f %.2f %.2f mm, turn %.3f %.3f %.3f deg\n", pose[3][0], pose[3][1], pose[3][2],
                glm::degrees(a), glm::degrees(b), glm::degrees(c));
    if (kind == RegistrationKind::Rigid) found = r.follow_up_to_baseline;
  }
  const auto t1 = std::chrono::steady_clock::now();
  const ResponseResult resp = assess_response(baseline.pet, follow_up.pet, found);
  std::printf("response (rigid registration) in %.1f s:\n%s", ms_since(t1) / 1000, response_table(resp).c_str());
  if (!opt.csv.empty()) write_file_atomic(opt.csv, response_csv(resp));
  return 0;
}

}  // namespace closeup::bench
