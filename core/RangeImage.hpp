#pragma once
/// \file RangeImage.hpp
/// A raw range image: rows x cols range values in the scanner's own range units, a validity
/// flag per pixel and an optional intensity channel. Row-major, row 0 at the top.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace rangenav {

/// Numeric type of a stored sample, so that writers can reproduce what readers saw.
enum class SampleType : std::uint8_t { U8, I8, U16, I16, U32, I32, F32, F64 };

/// Size in bytes of one sample of type t.
std::size_t sampleSize(SampleType t);
/// PCD TYPE letter ('U', 'I', 'F') of t.
char pcdTypeLetter(SampleType t);
/// Parse a PCD (TYPE letter, SIZE) pair; throws FormatError naming `where` if unsupported.
SampleType sampleTypeFromPcd(char letter, int size, const std::string& where);
std::string toString(SampleType t);

struct RangeImage {
  int rows = 0;
  int cols = 0;
  std::vector<double> range;          ///< raw range [range units], rows*cols, row-major
  std::vector<std::uint8_t> valid;    ///< 1 = valid measurement, 0 = no return
  std::vector<double> intensity;      ///< optional, empty or rows*cols [sensor units]

  /// How the samples were stored in the file they came from (writers keep it).
  SampleType range_type = SampleType::U16;
  SampleType intensity_type = SampleType::F32;

  RangeImage() = default;
  RangeImage(int rows_, int cols_);

  std::size_t size() const { return static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols); }
  std::size_t index(int row, int col) const {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(col);
  }
  bool hasIntensity() const { return !intensity.empty(); }
  std::size_t validCount() const;
  /// Throws InputError (naming `what`) if the buffers do not match rows x cols.
  void checkConsistent(const std::string& what) const;
};

}  // namespace rangenav
