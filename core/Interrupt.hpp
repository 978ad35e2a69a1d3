#pragma once
/// \file Interrupt.hpp
/// Requests to stop (SIGINT, SIGTERM). The program installs the signal handlers (apps/main.cpp);
/// a handler only calls requestStop(), which is async-signal-safe (a lock-free atomic store).
/// Long work polls stopRequested() at safe points (runPipeline between stages, runBatch between
/// inputs) and ends cleanly: temporaries removed, what is complete kept, Interrupted thrown or
/// reported. Libraries never install handlers themselves.
#include <string>

namespace rangenav {

/// Records a request to stop because of `signal`; the first request wins. Async-signal-safe.
void requestStop(int signal) noexcept;
/// 0, or the signal of the first stop request.
int stopRequested() noexcept;
/// Forgets the request (tests; a program that handled it).
void clearStopRequest() noexcept;
/// Throws Interrupted("interrupted by SIGTERM" ...) when a stop was requested; `where` is
/// appended ("interrupted by SIGTERM before stage 'x'").
void throwIfStopRequested(const std::string& where = "");

/// "SIGINT", "SIGTERM", "SIGHUP", ..., else "signal N".
std::string signalName(int signal);

}  // namespace rangenav
