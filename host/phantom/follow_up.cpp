#include "host/phantom/follow_up.h"

#include "host/core/error.h"

namespace closeup {

FollowUpTruth follow_up_truth() { return {}; }
PhantomStudy follow_up_baseline_study() { return baseline_study(); }
PhantomStudy follow_up_study() { return baseline_study(); }
Phantom make_follow_up_phantom(double scale) { return make_phantom_study(follow_up_study(), scale); }
FollowUpFiles write_follow_up_files(const Phantom&, const std::string&, bool) {
  throw Error("follow-up phantom: interface only in this commit");
}
std::string follow_up_truth_csv(const FollowUpTruth&) { return {}; }

}  // namespace closeup
