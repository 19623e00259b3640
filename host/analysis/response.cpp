#include "host/analysis/response.h"

#include "host/core/error.h"

namespace closeup {

const char* percist_name(Percist p) {
  switch (p) {
    case Percist::CMR: return "CMR";
    case Percist::PMR: return "PMR";
    case Percist::SMD: return "SMD";
    case Percist::PMD: return "PMD";
    case Percist::NE: return "NE";
  }
  return "NE";
}

const char* lesion_status_name(LesionStatus s) {
  return s == LesionStatus::New ? "new" : s == LesionStatus::Gone ? "gone" : "matched";
}

Percist percist_category(double, double, double, bool) { return Percist::NE; }
Percist percist_patient_category(const ResponseResult&) { return Percist::NE; }

ResponseResult assess_response(const Volume&, const Volume&, const glm::dmat4&, const ResponseOptions&) {
  throw Error("response: interface only in this commit");
}

std::string response_csv(const ResponseResult&) { return {}; }
std::string response_table(const ResponseResult&) { return {}; }

}  // namespace closeup
