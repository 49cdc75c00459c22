#include <unistd.h>

#include <string>

#include "fuzz_entry.h"

namespace mnemo::fuzz {

const char* ScratchDir() {
  static const std::string dir = [] {
    std::string templ = "/tmp/mnemo-fuzz-XXXXXX";
    if (!mkdtemp(templ.data())) std::abort();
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
