// Exception hierarchy of AnisoQuad (after pmp-library): every failure the user
// can cause is an InvalidInputError or IOError with a one-line message; anything
// else escaping the core is an internal failure.
#pragma once

#include <stdexcept>
#include <string>

namespace aq {

/// Base of all errors raised deliberately by the core.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The input data is malformed or unusable (bad file contents, no triangles, NaN...).
class InvalidInputError : public Error {
 public:
  using Error::Error;
};

/// A file could not be read or written.
class IOError : public Error {
 public:
  using Error::Error;
};

/// The input exceeds a configured resource limit (size, memory).
class ResourceLimitError : public Error {
 public:
  using Error::Error;
};

/// The run was cancelled through the progress callback.
class CancelledError : public Error {
 public:
  CancelledError() : Error("cancelled") {}
};

}  // namespace aq
