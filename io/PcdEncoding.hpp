#pragma once
/// \file PcdEncoding.hpp
/// The three data encodings of a PCD file.
#include <string>

namespace rangenav {

enum class PcdEncoding { Ascii, Binary, BinaryCompressed };

/// "ascii" | "binary" | "binary_compressed"; anything else throws InputError.
PcdEncoding pcdEncodingFromString(const std::string& name);
/// The PCD DATA keyword of e: "ascii", "binary" or "binary_compressed".
std::string toString(PcdEncoding e);

}  // namespace rangenav
