#include "facefit/util/errors.h"

namespace facefit {

std::string ExpectedFound(const std::string& where, const std::string& expected,
                          const std::string& found) {
  return where + ": expected " + expected + ", found " + found;
}

void ThrowExpected(const std::string& where, const std::string& expected,
                   const std::string& found) {
  throw InputError(ExpectedFound(where, expected, found));
}

}  // namespace facefit
