#pragma once
/// \file Json.hpp
/// The one way rangenav turns a JSON value into text. Strings in our JSON can carry bytes from
/// input files (an error message quoting a malformed header, a target id, a world name), and
/// those need not be UTF-8; nlohmann::json's plain dump() throws type_error.316 on them. Every
/// writer calls dumpJson instead, which writes each invalid byte as U+FFFD (the replacement
/// character), so the document is always valid UTF-8 and the command never fails for it.
/// Header-only and templated on the JSON type, so core does not link nlohmann_json.
#include <string>

namespace rangenav {

/// `j.dump(indent)` with invalid UTF-8 replaced by U+FFFD (indent < 0: one line).
template <typename JsonT>
std::string dumpJson(const JsonT& j, int indent = 2) {
  return j.dump(indent, ' ', false, JsonT::error_handler_t::replace);
}

}  // namespace rangenav
