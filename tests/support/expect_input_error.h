#pragma once
// EXPECT_INPUT_ERROR: the check that user input is refused with a message naming what is wrong.

#include <gtest/gtest.h>

#include <string>

#include "facefit/util/errors.h"

// Expects `statement` to throw InputError whose message contains `substring`.
#define EXPECT_INPUT_ERROR(statement, substring)                                   \
  do {                                                                             \
    try {                                                                          \
      statement;                                                                   \
      ADD_FAILURE() << "expected InputError containing '" << (substring) << "'";   \
    } catch (const ::facefit::InputError& error) {                                 \
      EXPECT_NE(std::string(error.what()).find(substring), std::string::npos)      \
          << "message: " << error.what();                                          \
    }                                                                              \
  } while (0)
