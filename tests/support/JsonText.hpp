#pragma once
/// \file JsonText.hpp
/// Checks that a verb's text output and its --json document carry the same numbers: every number
/// printed in the text must be a number of the JSON (or the size of one of its arrays), rounded
/// as printed, in the JSON's unit or in milli-units (mm for m, ms for s) or as a percentage.
/// The JSON's strings (file names, ids, commands) are cut out of the text first where they stand
/// as whole words, so digits inside them are not taken for numbers. Durations ("545 ms", "1.2 s", "3.4 files/s") are left out: the
/// two runs that made the text and the JSON took different times.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

namespace rangenav::testsupport {

/// One number as the text printed it.
struct PrintedNumber {
  double value = 0.0;
  double half_ulp = 0.0;  ///< half a unit in the last printed digit
  std::string token;
  std::string context;    ///< the text around it (for messages)
};

inline void collectJson(const nlohmann::json& j, std::vector<double>& numbers, std::vector<std::string>& strings) {
  if (j.is_number()) {
    numbers.push_back(j.get<double>());
  } else if (j.is_string()) {
    strings.push_back(j.get<std::string>());
  } else if (j.is_array()) {
    numbers.push_back(static_cast<double>(j.size()));
    for (const auto& v : j) collectJson(v, numbers, strings);
  } else if (j.is_object()) {
    for (const auto& v : j.items()) collectJson(v.value(), numbers, strings);
  }
}

/// The numbers of `text` that stand alone (not part of a word such as H0, chi2 or 512x512).
inline std::vector<PrintedNumber> printedNumbers(const std::string& text) {
  std::vector<PrintedNumber> out;
  const auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.'; };
  std::size_t i = 0;
  while (i < text.size()) {
    const bool minus = text[i] == '-' && i + 1 < text.size() && std::isdigit(static_cast<unsigned char>(text[i + 1]));
    const bool digit = std::isdigit(static_cast<unsigned char>(text[i])) != 0;
    const bool starts = (digit || minus) && (i == 0 || !word(text[i - 1]));
    if (!starts) {
      ++i;
      continue;
    }
    const char* begin = text.c_str() + i;
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    std::string token(begin, static_cast<std::size_t>(end - begin));
    std::size_t next = i + token.size();
    if (next < text.size() && std::isalpha(static_cast<unsigned char>(text[next])) && text[next] != 'e') {
      i = next;  // a number glued to a word ("2x", "10m"): not a figure
      continue;
    }
    // Digits after the decimal point, and the exponent, give the rounding of what was printed.
    const auto epos = token.find_first_of("eE");
    const std::string mantissa = token.substr(0, epos);
    const auto dot = mantissa.find('.');
    const int decimals = dot == std::string::npos ? 0 : static_cast<int>(mantissa.size() - dot - 1);
    const int exponent = epos == std::string::npos ? 0 : std::atoi(token.c_str() + epos + 1);
    const std::string after = text.substr(next, 9);
    const bool duration = after.rfind(" ms", 0) == 0 || after.rfind(" files/s", 0) == 0 ||
                          (after.rfind(" s", 0) == 0 && (after.size() == 2 || !std::isalpha(static_cast<unsigned char>(after[2]))));
    if (!duration)
      out.push_back({v, 0.5 * std::pow(10.0, exponent - decimals) * (1 + 1e-9), token,
                     text.substr(i >= 30 ? i - 30 : 0, 60)});
    i = next;
  }
  return out;
}

/// Expects every printed number of `text` among the numbers of `j` (see the file comment).
inline void expectTextNumbersInJson(const std::string& text, const nlohmann::json& j, const std::string& what) {
  std::vector<double> numbers;
  std::vector<std::string> strings;
  collectJson(j, numbers, strings);
  // Longest strings first, so a path is cut before a name inside it.
  std::sort(strings.begin(), strings.end(), [](const std::string& a, const std::string& b) { return a.size() > b.size(); });
  std::string rest = text;
  for (const std::string& s : strings) {
    if (s.empty()) continue;
    for (std::size_t p = rest.find(s); p != std::string::npos; p = rest.find(s, p + 1)) {
      const auto alnum = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0; };
      const bool whole = (p == 0 || !alnum(rest[p - 1]) || !alnum(s.front())) &&
                         (p + s.size() == rest.size() || !alnum(rest[p + s.size()]) || !alnum(s.back()));
      if (whole) rest.replace(p, s.size(), std::string(s.size(), ' '));  // not the "H" of "H0"
    }
  }
  const std::vector<PrintedNumber> printed = printedNumbers(rest);
  EXPECT_FALSE(printed.empty()) << what << ": no numbers in the text\n" << text;
  for (const PrintedNumber& p : printed) {
    bool found = false;
    for (double v : numbers)
      for (double scale : {1.0, 1e3, 100.0})
        if (std::isfinite(v) && std::fabs(v * scale - p.value) <= p.half_ulp + 1e-12 * std::fabs(p.value)) found = true;
    EXPECT_TRUE(found) << what << ": the text's " << p.token << " (in '" << p.context << "') is in no JSON number";
  }
}

}  // namespace rangenav::testsupport
