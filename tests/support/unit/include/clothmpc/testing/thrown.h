// Test-only: the message of the exception a call throws, for tests that pin error texts.
#ifndef CLOTHMPC_TESTING_THROWN_H_
#define CLOTHMPC_TESTING_THROWN_H_

#include <exception>
#include <string>

#include <gtest/gtest.h>

namespace clothmpc::testing {

/// The what() of the exception of type E that `body()` throws; a test failure (and "") when
/// it throws none (another type escapes, and fails the test).
template <class E = std::exception, class Body>
std::string ThrownMessage(Body&& body) {
  try {
    body();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an exception";
  return "";
}

}  // namespace clothmpc::testing

#endif  // CLOTHMPC_TESTING_THROWN_H_
