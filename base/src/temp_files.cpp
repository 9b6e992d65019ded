#include "imunav/base/temp_files.hpp"

#include <atomic>
#include <csignal>
#include <cstring>
#include <mutex>

#include <unistd.h>

namespace imunav {
namespace {

// A fixed registry: a signal handler may not allocate or lock, so paths live in static slots and
// a slot's flag is set only after its path is complete (release) and read before it (acquire).
constexpr int kSlots = 64;
constexpr std::size_t kMaxPath = 4096;
char g_paths[kSlots][kMaxPath];
std::atomic<bool> g_used[kSlots];
std::mutex g_mutex;  // between registering threads only; the handler does not take it

extern "C" void on_signal(int sig) {
  remove_registered_temp_files();
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

}  // namespace

TempFileGuard::TempFileGuard(const std::string& path) noexcept : slot_(-1) {
  if (path.size() >= kMaxPath) return;
  const std::lock_guard<std::mutex> lock(g_mutex);
  for (int i = 0; i < kSlots; ++i) {
    if (g_used[i].load(std::memory_order_relaxed)) continue;
    std::memcpy(g_paths[i], path.c_str(), path.size() + 1);
    g_used[i].store(true, std::memory_order_release);
    slot_ = i;
    return;
  }
}

TempFileGuard::~TempFileGuard() {
  if (slot_ < 0) return;
  const std::lock_guard<std::mutex> lock(g_mutex);
  g_used[slot_].store(false, std::memory_order_release);
}

void remove_registered_temp_files() noexcept {
  for (int i = 0; i < kSlots; ++i)
    if (g_used[i].load(std::memory_order_acquire)) ::unlink(g_paths[i]);
}

void install_temp_file_cleanup() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

}  // namespace imunav
