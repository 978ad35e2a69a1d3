#include "calibration/ConversionTable.hpp"

#include <limits>

#include "core/Error.hpp"

namespace rangenav {

ConversionTable::ConversionTable(const ScannerModel& model)
    : rows_(model.params().rows), cols_(model.params().cols), lut_(static_cast<std::size_t>(rows_) * cols_) {
  const double r0_delta = model.params().standoffDistance();
  const double delta = model.params().range_unit_m;
  for (int row = 0; row < rows_; ++row) {
    for (int col = 0; col < cols_; ++col) {
      const PixelRay r = model.ray(row, col);
      const Eigen::Vector3d A = r.origin + (r0_delta - r.internal_path_m) * r.direction;
      const Eigen::Vector3d B = delta * r.direction;
      lut_[static_cast<std::size_t>(row) * cols_ + col] =
          Entry{float(A.x()), float(A.y()), float(A.z()), float(B.x()), float(B.y()), float(B.z())};
    }
  }
}

namespace {
void checkSize(const RangeImage& image, int rows, int cols) {
  if (image.rows != rows || image.cols != cols)
    throw InputError("range image is " + std::to_string(image.rows) + "x" + std::to_string(image.cols) +
                     " but the scanner model expects " + std::to_string(rows) + "x" + std::to_string(cols) +
                     " (rows x cols)");
  image.checkConsistent("range image");
}
}  // namespace

void ConversionTable::convert(const RangeImage& image, OrganizedCloud& cloud) const {
  checkSize(image, rows_, cols_);
  const std::size_t n = image.size();
  cloud.rows = rows_;
  cloud.cols = cols_;
  cloud.points.resize(n);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double* range = image.range.data();
  const std::uint8_t* valid = image.valid.data();
  const double* inten = image.hasIntensity() ? image.intensity.data() : nullptr;
  const Entry* lut = lut_.data();
  CloudPoint* out = cloud.points.data();
  for (std::size_t i = 0; i < n; ++i) {
    const float r = valid[i] ? static_cast<float>(range[i]) : nan;
    const Entry& e = lut[i];
    out[i].x = e.ax + r * e.bx;
    out[i].y = e.ay + r * e.by;
    out[i].z = e.az + r * e.bz;
    out[i].intensity = inten ? static_cast<float>(inten[i]) : nan;
  }
}

OrganizedCloud ConversionTable::convert(const RangeImage& image) const {
  OrganizedCloud c;
  convert(image, c);
  return c;
}

void convertDirect(const ScannerModel& model, const RangeImage& image, OrganizedCloud& cloud) {
  checkSize(image, model.params().rows, model.params().cols);
  cloud.rows = image.rows;
  cloud.cols = image.cols;
  cloud.points.resize(image.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int row = 0; row < image.rows; ++row) {
    for (int col = 0; col < image.cols; ++col) {
      const std::size_t i = image.index(row, col);
      CloudPoint& q = cloud.points[i];
      q.intensity = image.hasIntensity() ? static_cast<float>(image.intensity[i]) : nan;
      if (!image.valid[i]) {
        q.x = q.y = q.z = nan;
        continue;
      }
      const Eigen::Vector3d p = model.toPoint(row, col, image.range[i]);
      q.x = float(p.x());
      q.y = float(p.y());
      q.z = float(p.z());
    }
  }
}

}  // namespace rangenav
