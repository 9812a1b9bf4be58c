#pragma once
// Error model: user input (files, flags, impossible requests) throws InputError, which the command
// line turns into one message and exit code 2. CHECK is kept for programmer errors only.

#include <stdexcept>
#include <string>

namespace facefit {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// Builds "where: expected <expected>, found <found>" so every message has the same shape.
std::string ExpectedFound(const std::string& where, const std::string& expected,
                          const std::string& found);

// Throws InputError(ExpectedFound(...)).
[[noreturn]] void ThrowExpected(const std::string& where, const std::string& expected,
                                const std::string& found);

}  // namespace facefit
