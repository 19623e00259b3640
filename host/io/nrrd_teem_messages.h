// teem's error messages (biff) turned into closeup's one line
// "<file>: <field>: <why>": the field is the header field teem was parsing
// (or what it was reading), the reason teem's innermost message, reworded by
// the table in nrrd_teem_messages.cpp where ours says it better. Private to
// the NRRD reader (host/io/nrrd_io.cpp).
#pragma once

#include <cstddef>
#include <string>

namespace closeup::teem {

// Throws the Error for the messages teem's NRRD library left in biff (and
// clears them). `need`: the bytes the header's data needs, for messages.
[[noreturn]] void fail_from_biff(const std::string& source, size_t need);

}  // namespace closeup::teem
