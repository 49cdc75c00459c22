// The EPM ops parser and Memory::Apply: no input may crash them, and a rejected batch must leave
// the memory untouched.
#include <string>
#include <vector>

#include "memory.h"
#include "ops.h"
#include "fuzz_entry.h"

MNEMO_FUZZ_TARGET(ops) {
  using namespace mnemo::memory;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<Op> ops;
  std::string error;
  if (!ParseOps(text, &ops, &error)) {
    MNEMO_FUZZ_CHECK(!error.empty());  // a rejection must say why
    return 0;
  }
  MNEMO_FUZZ_CHECK(!FormatOps(ops).empty());
  static std::vector<uint16_t> depth(32 * 24, 1500);
  depth[5] = 0;
  FrameView f;
  f.width = 32;
  f.height = 24;
  f.fx = f.fy = 30;
  f.cx = 15.5;
  f.cy = 11.5;
  f.depth = depth.data();
  Memory m;
  m.Reset({{"table_1", "DiningTable", "kitchen_1", Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)), false, false}});
  const auto before = m.entities().size();
  if (!m.Apply(&ops, f, &error)) {
    MNEMO_FUZZ_CHECK(m.entities().size() == before && m.version() == 0 && !error.empty());  // no partial apply
  }
  return 0;
}
