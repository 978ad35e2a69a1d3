#pragma once
/// \file PclConsole.hpp
/// Libraries do not print, but PCL writes its errors to stderr and returns codes. Every library
/// that calls PCL calls silencePclConsole() first and checks PCL's results itself. PCL's
/// verbosity is process-wide, so it is set once and never restored: saving and restoring it
/// around each call would race when pipelines run on several threads.
namespace rangenav {
void silencePclConsole();
}
