#include "host/analysis/registration.h"

#include "host/core/error.h"

namespace closeup {

RegistrationKind parse_registration_kind(const std::string& text, const std::string& what) {
  if (text == "rigid") return RegistrationKind::Rigid;
  if (text == "affine") return RegistrationKind::Affine;
  throw Error(what + ": '" + text + "' is not a registration (expected rigid or affine)");
}

const char* registration_kind_name(RegistrationKind k) { return k == RegistrationKind::Affine ? "affine" : "rigid"; }

RegistrationResult register_ct(const Volume&, const Volume&, const RegistrationOptions&) {
  throw Error("registration: interface only in this commit");
}

TransformDifference transform_difference(const glm::dmat4&, const glm::dmat4&, const glm::dvec3&) { return {}; }

std::string registration_summary(const RegistrationResult&) { return {}; }

}  // namespace closeup
