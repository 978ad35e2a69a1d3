#pragma once
/// \file Error.hpp
/// One exception hierarchy for all of rangenav. Messages name the file, stage or key and what
/// was expected; the CLI maps InputError (and its children) to exit status 2.
#include <stdexcept>
#include <string>

namespace rangenav {

/// Base of every error rangenav throws.
class Error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// Bad input handed in by a user: a file, a key, a value, a command-line argument.
class InputError : public Error {
public:
  using Error::Error;
};

/// A configuration (model YAML, scene YAML, pipeline, manifest) has a missing, unknown or bad key.
class ConfigError : public InputError {
public:
  using InputError::InputError;
};

/// A data file (range image, PCD, map) is malformed.
class FormatError : public InputError {
public:
  using InputError::InputError;
};

/// The data cannot answer the question asked (degenerate geometry, too few observations).
class DegenerateError : public InputError {
public:
  using InputError::InputError;
};

/// The operating system refused something (file cannot be created, renamed, read).
class IoError : public Error {
public:
  using Error::Error;
};

/// The work was asked to stop (SIGINT, SIGTERM; core/Interrupt.hpp) and stopped cleanly at a safe
/// point. The CLI exits with 128 + signal (130 for SIGINT, 143 for SIGTERM).
class Interrupted : public Error {
public:
  Interrupted(int signal, const std::string& what) : Error(what), signal_(signal) {}
  int signal() const { return signal_; }

private:
  int signal_;
};

}  // namespace rangenav
