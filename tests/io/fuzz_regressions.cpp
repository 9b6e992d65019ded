// Replays the inputs that fuzzing found (tests/data/fuzz-regressions/<target>/, saved by
// scripts/fuzz.sh) through the same entry functions as the libFuzzer targets
// (tests/fuzz/fuzz_entries.hpp), plus deterministic mutations of the seed corpus, so that
// every normal test run guards the fixes. A failure is a crash, a sanitizer report (in a
// sanitized build) or a broken invariant (a trap).
#include <gtest/gtest.h>

#include "fuzz/fuzz_entries.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

using Entry = std::function<int(const std::uint8_t*, std::size_t)>;

struct Target {
  const char* name;
  Entry entry;
};

const std::vector<Target>& targets() {
  static const std::vector<Target> t = {{"imunav_bin", imunav::fuzz::imunav_bin},
                                        {"ubx", imunav::fuzz::ubx},
                                        {"nmea", imunav::fuzz::nmea},
                                        {"csv", imunav::fuzz::csv},
                                        {"config", imunav::fuzz::config},
                                        {"ulog", imunav::fuzz::ulog},
                                        {"phone", imunav::fuzz::phone},
                                        {"ros2", imunav::fuzz::ros2}};
  return t;
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "README.md") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

void feed(const Entry& entry, const std::string& bytes) {
  entry(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
}

}  // namespace

TEST(FuzzRegressions, SavedInputs) {
  std::size_t n = 0;
  for (const Target& t : targets())
    for (const fs::path& f : files_in(fs::path(IMUNAV_TEST_DATA_DIR) / "fuzz-regressions" / t.name)) {
      SCOPED_TRACE(f.string());
      feed(t.entry, imunav::read_file(f.string()));
      ++n;
    }
  std::printf("[ replayed ] %zu saved fuzz input(s)\n", n);
}

TEST(FuzzRegressions, SeedCorpusAndDeterministicMutations) {
  std::mt19937 rng(20250828);
  for (const Target& t : targets()) {
    const auto seeds = files_in(fs::path(IMUNAV_TEST_DATA_DIR) / "fuzz-seeds" / t.name);
    ASSERT_FALSE(seeds.empty()) << t.name;
    for (const fs::path& f : seeds) {
      SCOPED_TRACE(f.string());
      const std::string seed = imunav::read_file(f.string());
      feed(t.entry, seed);
      feed(t.entry, "");
      for (std::size_t cut = 1; cut < seed.size(); cut += 1 + seed.size() / 64) feed(t.entry, seed.substr(0, cut));
      for (int k = 0; k < 200; ++k) {
        std::string m = seed;
        const int flips = 1 + static_cast<int>(rng() % 4);
        for (int i = 0; i < flips && !m.empty(); ++i) {
          const std::size_t at = rng() % m.size();
          switch (rng() % 4) {
            case 0: m[at] = static_cast<char>(rng()); break;
            case 1: m.erase(at, 1 + rng() % 8); break;
            case 2: m.insert(at, m.substr(rng() % m.size(), 1 + rng() % 16)); break;
            default: m[at] = static_cast<char>(m[at] ^ (1 << (rng() % 8))); break;
          }
        }
        feed(t.entry, m);
      }
    }
  }
}
