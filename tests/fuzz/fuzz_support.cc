#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "fuzz_entry.h"

namespace mnemo::fuzz {

const char* ScratchDir() {
  static const std::string dir = [] {
    std::string templ = "/tmp/mnemo-fuzz-XXXXXX";
    if (!mkdtemp(templ.data())) std::abort();
    // A copy of its own: the atexit handler runs after this string is destroyed.
    static char removed_at_exit[sizeof("/tmp/mnemo-fuzz-XXXXXX")];
    templ.copy(removed_at_exit, sizeof(removed_at_exit) - 1);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(removed_at_exit, ec);
    });
    return templ;
  }();
  return dir.c_str();
}

void WriteFile(const char* path, const uint8_t* data, size_t size) {
  FILE* f = std::fopen(path, "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
}

}  // namespace mnemo::fuzz
