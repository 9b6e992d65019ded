// The message of the imunav::InputError a callable throws; fails the test when it throws none.
#pragma once

#include <string>

#include <gtest/gtest.h>

#include "imunav/base/error.hpp"

namespace imunav::test {

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const imunav::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

}  // namespace imunav::test
