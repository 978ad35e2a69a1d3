// rangenav: range images from scanning laser range cameras to calibrated clouds, and beyond.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <exception>
#include <iostream>

#include "apps/Commands.hpp"
#include "apps/Console.hpp"
#include "core/Error.hpp"
#include "core/Memory.hpp"

int main(int argc, char** argv) {
  rangenav::reuseLargeAllocations();  // one image after another: keep the big buffers (core/Memory.hpp)
  CLI::App app{"rangenav: calibrated point clouds from scanning laser range cameras (Perceptron 5000 mirror model)"};
  app.set_version_flag("--version", rangenav::cli::versionText(), "Print the version (and git commit) and exit");
  app.require_subcommand(1);
  rangenav::cli::installSignalHandlers();
  rangenav::cli::addConsoleFlags(app);
  rangenav::cli::addSimulateCommand(app);
  rangenav::cli::addConvertCommand(app);
  rangenav::cli::addInfoCommand(app);
  rangenav::cli::addDemoCommand(app);
  rangenav::cli::addNavigateCommand(app);
  rangenav::cli::addNavigateSuiteCommand(app);
  rangenav::cli::addCalibrateCommand(app);
  rangenav::cli::addSimulateCalibrationCommand(app);
  rangenav::cli::addReportCommand(app);
  rangenav::cli::addRenderCommand(app);
  rangenav::cli::addStagesCommand(app);
  rangenav::cli::addRunCommand(app);
  rangenav::cli::addBatchCommand(app);
  rangenav::cli::addMergeManifestsCommand(app);
  rangenav::cli::setCommandLine(argc, argv);
  const auto start = std::chrono::steady_clock::now();
  try {
    app.parse(argc, argv);
    if (!app.get_subcommands().empty())
      rangenav::cli::verboseTiming(app.get_subcommands().front()->get_name(), "done in",
                                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "rangenav: " << e.what() << " (see rangenav --help)\n";
    return 2;
  } catch (const rangenav::Interrupted& e) {
    std::cerr << "rangenav: " << e.what() << "\n";
    return 128 + e.signal();
  } catch (const rangenav::InputError& e) {
    std::cerr << "rangenav: " << e.what() << "\n";
    return 2;
  } catch (const rangenav::IoError& e) {
    std::cerr << "rangenav: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "rangenav: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
