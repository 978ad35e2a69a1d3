#pragma once
/// \file CalibrationReport.hpp
/// The quality report of a calibrated model (`rangenav report`): reads the validation manifest
/// and its images, extracts and checks the validation planes and angles (filters/, calibration/
/// Report.hpp), the targets, the step reports, the truth when given, propagates the covariance
/// into an uncertainty map, draws the report's plots (VTK charts, Charts.hpp) and returns
/// report.json and the self-contained report.html (plots inlined). Plots:
///   - range fit and its residuals (range step);
///   - target residuals worst first, and the residual vectors drawn over the image;
///   - coverage: where targets and sampled plane pixels lie in the image;
///   - plane residual maps under the mirror and the orthogonal model (one colour scale for both),
///     histograms, and plane residuals against range and against incidence angle;
///   - the uncertainty map.
/// Nothing is printed; files are written only through `stage` (the caller commits them).
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "calibration/CalibrationSteps.hpp"
#include "calibration/Report.hpp"

namespace rangenav::viz {

struct CalibrationReportOptions {
  std::string model;        ///< calibrated model: YAML file or profile
  std::string validation;   ///< validation manifest
  std::string truth;        ///< the true model (simulated data); "" when not known
  /// Beam length of the uncertainty map [m]; NaN: midway between the standoff and the ambiguity interval.
  double uncertainty_range_m = std::numeric_limits<double>::quiet_NaN();
  std::string version;       ///< rangenav version (provenance)
  std::string command_line;  ///< (provenance)
};

struct CalibrationReport {
  ReportInputs inputs;
  std::vector<ReportPlot> plots;
  std::vector<Verdict> verdicts;
  std::string json;   ///< report.json
  std::string html;   ///< report.html
};

/// Staging of an output file named relative to the report folder; returns the path to write.
using StageFile = std::function<std::string(const std::string& name)>;

/// Builds the report; validation images are read through `read`, every PNG is written through
/// `stage` (and inlined into the HTML). Throws the rangenav errors of the inputs (file:line for
/// manifests).
/// `progress` is called after each validation image is checked (task "planes", total: the images),
/// after each plot (task "plots", total 0: not known ahead) and once when all plots are drawn
/// (task "plots", done = total = the number of plots).
CalibrationReport makeCalibrationReport(const CalibrationReportOptions& options, const ManifestImageReader& read,
                                        const StageFile& stage, const ProgressCallback& progress = {});

/// The plots of `in`, written through `stage` (name, caption and bytes of each).
/// `progress` is called after each plot (task "plots", total 0).
std::vector<ReportPlot> reportPlots(const ReportInputs& in, const std::string& refine_json, const StageFile& stage,
                                    const ProgressCallback& progress = {});

}  // namespace rangenav::viz
