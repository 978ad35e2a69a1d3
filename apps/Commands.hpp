#pragma once
/// \file Commands.hpp
/// The verbs of the `rangenav` command line. Each add*Command() declares its options on a CLI11
/// subcommand and sets the callback; callbacks throw rangenav errors, which main() turns into one
/// line on stderr and exit status 2 (bad input) or 1 (anything else).
#include <CLI/CLI.hpp>

#include <optional>
#include <string>

namespace rangenav::cli {

void addSimulateCommand(CLI::App& app);
void addConvertCommand(CLI::App& app);
void addInfoCommand(CLI::App& app);
void addDemoCommand(CLI::App& app);
void addNavigateCommand(CLI::App& app);
void addNavigateSuiteCommand(CLI::App& app);
void addCalibrateCommand(CLI::App& app);
/// Adds `targets` (sub-pixel target centres) under the given `calibrate` subcommand.
void addCalibrateTargetsCommand(CLI::App& calibrate);
void addSimulateCalibrationCommand(CLI::App& app);
void addReportCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addStagesCommand(CLI::App& app);
void addRunCommand(CLI::App& app);

/// Parses "none" or a number for --invalid-value; "" keeps the default (0).
std::optional<double> parseInvalidValue(const std::string& text);

}  // namespace rangenav::cli
