#pragma once
/// \file Csv.hpp
/// The few CSV helpers the calibration inputs share (targets, survey and approximate positions):
/// comma-separated fields with their 1-based columns for error messages.
#include <string>
#include <vector>

namespace rangenav {

struct CsvField {
  std::string text;  ///< the field, surrounding blanks removed
  int column = 1;    ///< 1-based character column of the field's first character
};

/// Splits one line at commas; blanks (and a trailing CR) around each field are dropped.
std::vector<CsvField> splitCsvLine(const std::string& line);

/// True for a line that is empty, blank or a comment (first non-blank character '#').
bool blankOrComment(const std::string& line);

}  // namespace rangenav
