#include "core/RangeImage.hpp"

#include "core/Error.hpp"
#include "core/Limits.hpp"

namespace rangenav {

std::size_t sampleSize(SampleType t) {
  switch (t) {
    case SampleType::U8:
    case SampleType::I8: return 1;
    case SampleType::U16:
    case SampleType::I16: return 2;
    case SampleType::U32:
    case SampleType::I32:
    case SampleType::F32: return 4;
    case SampleType::F64: return 8;
  }
  return 0;
}

char pcdTypeLetter(SampleType t) {
  switch (t) {
    case SampleType::U8:
    case SampleType::U16:
    case SampleType::U32: return 'U';
    case SampleType::I8:
    case SampleType::I16:
    case SampleType::I32: return 'I';
    case SampleType::F32:
    case SampleType::F64: return 'F';
  }
  return '?';
}

SampleType sampleTypeFromPcd(char letter, int size, const std::string& where) {
  if (letter == 'U' && size == 1) return SampleType::U8;
  if (letter == 'U' && size == 2) return SampleType::U16;
  if (letter == 'U' && size == 4) return SampleType::U32;
  if (letter == 'I' && size == 1) return SampleType::I8;
  if (letter == 'I' && size == 2) return SampleType::I16;
  if (letter == 'I' && size == 4) return SampleType::I32;
  if (letter == 'F' && size == 4) return SampleType::F32;
  if (letter == 'F' && size == 8) return SampleType::F64;
  throw FormatError(where + ": unsupported field type '" + std::string(1, letter) + "' of size " +
                    std::to_string(size) + " (expected U1/U2/U4, I1/I2/I4, F4 or F8)");
}

std::string toString(SampleType t) { return std::string(1, pcdTypeLetter(t)) + std::to_string(sampleSize(t)); }

RangeImage::RangeImage(int rows_, int cols_)
    : rows((checkImagePixels(rows_, cols_, "range image"), rows_)), cols(cols_), range(size(), 0.0), valid(size(), 0) {}

std::size_t RangeImage::validCount() const {
  std::size_t n = 0;
  for (auto v : valid) n += v ? 1 : 0;
  return n;
}

void RangeImage::checkConsistent(const std::string& what) const {
  if (rows < 1 || cols < 1)
    throw InputError(what + ": image size " + std::to_string(rows) + "x" + std::to_string(cols) +
                     " is empty");
  if (range.size() != size() || valid.size() != size())
    throw InputError(what + ": range/valid buffers do not match " + std::to_string(rows) + "x" +
                     std::to_string(cols));
  if (!intensity.empty() && intensity.size() != size())
    throw InputError(what + ": intensity buffer does not match " + std::to_string(rows) + "x" +
                     std::to_string(cols));
}

}  // namespace rangenav
