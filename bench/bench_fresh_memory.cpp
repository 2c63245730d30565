// What memory the process has never touched costs on this machine: the first write to a fresh
// 1.5 GB block against a second write to it, with 4 KB pages, with transparent huge pages
// (madvise), and with huge pages that madvise(MADV_POPULATE_WRITE) faults in at once, as the
// loader's image cache takes them (the populating counts in the first write). On a virtual machine the first touch can
// cost far more than the kernel's page clearing, and it lands in the first epoch, which fills
// the cache. Usage: bench_fresh_memory [megabytes]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#ifdef __linux__
#include <sys/mman.h>
#endif

namespace {

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

int main(int argc, char** argv) {
  const size_t megabytes = argc > 1 ? size_t(std::atol(argv[1])) : 1536;
  const size_t bytes = megabytes << 20, huge = size_t(2) << 20;
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);)
    if (line.rfind("model name", 0) == 0) {
      std::printf("%s\n", line.c_str());
      break;
    }
  enum Pages { kSmall, kHuge, kHugePopulated };
  for (const Pages pages : {kSmall, kHuge, kHugePopulated}) {
    char* block = static_cast<char*>(std::aligned_alloc(huge, bytes));
    if (!block) return 1;
    auto start = std::chrono::steady_clock::now();
#ifdef __linux__
    if (pages != kSmall) madvise(block, bytes, MADV_HUGEPAGE);
#ifdef MADV_POPULATE_WRITE
    if (pages == kHugePopulated) madvise(block, bytes, MADV_POPULATE_WRITE);
#endif
#endif
    std::memset(block, 1, bytes);
    const double first = ms_since(start);
    start = std::chrono::steady_clock::now();
    std::memset(block, 2, bytes);
    const double second = ms_since(start);
    std::printf("%s pages: first write of %zu MB %.0f ms (%.2f ms per MB), second %.0f ms: %.0fx\n",
                pages == kSmall ? "4 KB" : pages == kHuge ? "huge" : "populated huge", megabytes, first, first / double(megabytes), second,
                first / second);
    std::free(block);
  }
}
