// Errors shared by every module.
//
// Modules never throw on data: estimators and solvers return a status, options
// structs answer IsValid(std::string* error). UpsimError is reserved for a
// broken contract of the API (a caller passing options it did not validate,
// a file that cannot be opened), and the command line catches it at the top so
// that no input ends in an uncaught exception.
#pragma once

#include <stdexcept>
#include <string>

namespace upsim {

class UpsimError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Sets *error (when not null) and returns false: the one-liner used by IsValid().
inline bool Fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

}  // namespace upsim
