// The response of a follow-up reading (Scene::response) as a table: the
// viewer's panel shows its lines, the report PDF its cells in columns.
//
// Columns: lesion, status, <U>peak at baseline and follow-up, its change,
// <U>max at both, MTV (ml) at both, TLG at both, PERCIST category; <U> is
// SUL or SUV (ResponseSummary::units). A figure absent at a time point (a
// lesion new or gone) is "-"; the last row is the patient's: the
// hottest-lesion rule's change and category.
#pragma once

#include <string>
#include <vector>

#include "host/scene/scene.h"

namespace closeup {

// The header, then one row per lesion, then the patient's; empty when the
// scene has no response.
std::vector<std::vector<std::string>> response_cells(const ResponseSummary& r);

// The same as lines of aligned columns, for a text panel.
std::vector<std::string> response_lines(const ResponseSummary& r);

}  // namespace closeup
