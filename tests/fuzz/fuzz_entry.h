#pragma once
// One fuzz target per parser that reads outside input. Each target is one function of bytes:
//   - built by tools/fuzz (clang, -DMNEMO_LIBFUZZER) it is libFuzzer's LLVMFuzzerTestOneInput;
//   - in the normal build it is mnemo_fuzz_<name>, and corpus_test.cc runs every file of
//     tests/fuzz/corpus/<name>/ through it, so inputs that once mattered keep being checked.
// A target returns 0 for any input it handled (accepted or rejected with a reason) and aborts,
// naming the broken property, when the parser misbehaves: crashes, a rejection without a reason,
// an accepted value that breaks the parser's own contract.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#ifdef MNEMO_LIBFUZZER
#define MNEMO_FUZZ_TARGET(name) extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
#else
#define MNEMO_FUZZ_TARGET(name) int mnemo_fuzz_##name(const uint8_t* data, size_t size)
#endif

// Not assert(): it must hold in release builds too, where the corpus test runs.
#define MNEMO_FUZZ_CHECK(cond)                                                        \
  do {                                                                                \
    if (!(cond)) {                                                                    \
      std::fprintf(stderr, "%s:%d: fuzz property failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                   \
    }                                                                                 \
  } while (0)

namespace mnemo::fuzz {

/// A directory of this process's own for targets whose parser reads files (created once).
const char* ScratchDir();

/// Writes `size` bytes to `path` (truncating).
void WriteFile(const char* path, const uint8_t* data, size_t size);

}  // namespace mnemo::fuzz
