// The message of the qtune::InvalidInput a callable throws, or "" if it throws none: for tests that check what a
// message names.
#pragma once

#include <string>

#include "qtune/core/error.h"

namespace qtune::testing {

template <class F>
std::string MessageOf(F&& f) {
  try {
    f();
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

}  // namespace qtune::testing
