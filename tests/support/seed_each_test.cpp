// Linked into every test executable: each test starts from the C library generator's initial
// state (srand(1), what a fresh process has), which Eigen's Random() draws from. A test's random
// matrices then do not depend on which tests ran before it in the same process: CTest runs each
// test alone, a developer runs the whole binary, and both see the same numbers.
#include <gtest/gtest.h>

#include <cstdlib>

namespace {

class SeedEachTest : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo&) override { std::srand(1); }
};

[[maybe_unused]] const bool kSeedEachTest = [] {
  ::testing::UnitTest::GetInstance()->listeners().Append(new SeedEachTest);
  return true;
}();

}  // namespace
