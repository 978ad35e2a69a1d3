#pragma once
/// \file DataDir.hpp
/// Where the installed data (model profiles, scenes, worlds, pipelines, robots) lives, so that
/// built-in defaults such as `navigate-suite --worlds-dir` work from any directory.
/// Search order, first existing folder wins:
///   1. $RANGENAV_DATA_DIR
///   2. <folder of the running executable>/../share/rangenav   (an install prefix, and the build
///      tree: the build copies configs/ to <build>/share/rangenav)
///   3. the data folder compiled in at configure time (the install prefix's share/rangenav)
#include <string>
#include <vector>

namespace rangenav {

/// Every candidate data folder in search order (existing or not), for error messages.
std::vector<std::string> dataDirCandidates();
/// The first existing data folder, or "" if there is none.
std::string findDataDir();
/// `<data dir>/<relative>` if that exists; throws InputError naming `what` and every folder
/// searched otherwise.
std::string dataPath(const std::string& relative, const std::string& what);

}  // namespace rangenav
