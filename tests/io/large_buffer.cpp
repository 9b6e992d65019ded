// io/large_buffer.hpp: reserve_large reserves like reserve and, where the kernel offers
// transparent huge pages on request (THP mode "madvise" or "always"), the buffer's memory is
// eligible for huge pages (THPeligible of its mappings in /proc/self/smaps).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "imunav/io/large_buffer.hpp"

namespace {

std::string thp_mode() {
  std::ifstream is("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string s;
  std::getline(is, s);
  const auto b = s.find('['), e = s.find(']');
  return b == std::string::npos || e == std::string::npos ? "" : s.substr(b + 1, e - b - 1);
}

// Over the mappings that overlap [p, p + bytes) (madvise splits the buffer's mapping at the
// 2 MiB boundaries it advised): the kB of AnonHugePages, and whether any is THPeligible (-1 when
// the kernel does not report that field).
struct HugeInfo {
  long anon_huge_kb = 0;
  int eligible = -1;
};
HugeInfo huge_info(const void* p, std::size_t bytes) {
  std::ifstream is("/proc/self/smaps");
  const auto a = reinterpret_cast<std::uintptr_t>(p), z = a + bytes;
  bool in = false;
  HugeInfo h;
  for (std::string line; std::getline(is, line);) {
    unsigned long lo = 0, hi = 0;
    // A mapping's first line: "lo-hi perms offset dev inode path"; its fields follow.
    if (line.find(':') > line.find(' ') && std::sscanf(line.c_str(), "%lx-%lx ", &lo, &hi) == 2) {
      in = lo < z && a < hi;
      continue;
    }
    long kb = 0;
    int e = 0;
    if (in && std::sscanf(line.c_str(), "AnonHugePages: %ld kB", &kb) == 1) h.anon_huge_kb += kb;
    if (in && std::sscanf(line.c_str(), "THPeligible: %d", &e) == 1) h.eligible = std::max(h.eligible, e);
  }
  return h;
}

TEST(LargeBuffer, ReservesAndKeepsWhatIsPushed) {
  std::vector<double> v;
  imunav::io::reserve_large(v, 3'000'000);
  EXPECT_GE(v.capacity(), 3'000'000u);
  const double* data = v.data();
  for (int i = 0; i < 3'000'000; ++i) v.push_back(0.5 * i);
  EXPECT_EQ(v.data(), data);  // no reallocation
  EXPECT_EQ(v[2'999'999], 0.5 * 2'999'999);
  std::vector<int> small;
  imunav::io::reserve_large(small, 10);  // under the huge-page size: a plain reserve
  EXPECT_GE(small.capacity(), 10u);
  imunav::io::advise_huge_pages(nullptr, 1 << 30);  // no-op, no crash
}

TEST(LargeBuffer, ReservedBufferIsEligibleForHugePages) {
#if !defined(__linux__) || defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "Linux THP with the system allocator only";
#else
  const std::string mode = thp_mode();
  if (mode != "madvise" && mode != "always") GTEST_SKIP() << "transparent huge pages: '" << mode << "'";
  std::vector<double> v;
  imunav::io::reserve_large(v, 8u << 20);  // 64 MiB
  for (std::size_t i = 0; i < (8u << 20); ++i) v.push_back(static_cast<double>(i));
  const HugeInfo h = huge_info(v.data(), v.size() * sizeof(double));
  std::printf("THP mode %s: the 64 MiB buffer's mappings: THPeligible %d, AnonHugePages %ld kB\n", mode.c_str(),
              h.eligible, h.anon_huge_kb);
  // Eligibility is what the advice sets (in "madvise" mode nothing else does); whether the kernel
  // found free huge pages for it depends on the machine's memory, so it is only printed.
  if (h.eligible >= 0) EXPECT_EQ(h.eligible, 1);
  else EXPECT_GT(h.anon_huge_kb, 0);
#endif
}

}  // namespace
