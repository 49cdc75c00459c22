// The memory's state-file loader: no file crashes it; a rejected file leaves the memory as it
// was; an accepted one is this robot's, with finite, bounded geometry and unique ids.
//
// A raw byte string almost never passes the checksum, so the first byte picks what the rest is:
// 'P' a payload wrapped here in a valid header and checksum (to reach the record's checks), any
// other value the file's bytes as they are (to reach the envelope's).
#include <cmath>
#include <set>
#include <string>

#include "fuzz_entry.h"
#include "memory.h"
#include "memory_store.h"

namespace {

std::string Wrap(const std::string& payload) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a 64, as memory_store.cc writes it
  for (unsigned char c : payload) {
    h ^= c;
    h *= 1099511628211ull;
  }
  std::string out = "MNEMOME1";
  for (int k = 0; k < 8; ++k) out.push_back(static_cast<char>((h >> (8 * k)) & 0xff));
  return out + payload;
}

}  // namespace

MNEMO_FUZZ_TARGET(state_file) {
  using namespace mnemo::memory;
  if (size == 0) return 0;
  const std::string rest(reinterpret_cast<const char*>(data + 1), size - 1);
  const std::string bytes = data[0] == 'P' ? Wrap(rest) : std::string(reinterpret_cast<const char*>(data), size);
  const std::string path = std::string(mnemo::fuzz::ScratchDir()) + "/robot_0.memory.pb";
  mnemo::fuzz::WriteFile(path.c_str(), reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  Memory memory;
  memory.Reset({{"table_1", "DiningTable", "kitchen_1",
                 Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)), false, false}});
  const auto before = memory.entities().size();
  StoredMemory meta;
  std::string error;
  if (!LoadMemory(path, "robot_0", &memory, &meta, &error)) {
    MNEMO_FUZZ_CHECK(!error.empty());
    MNEMO_FUZZ_CHECK(memory.entities().size() == before && memory.version() == 0);
    return 0;
  }
  MNEMO_FUZZ_CHECK(meta.robot_id == "robot_0");
  std::set<uint32_t> ids;
  std::set<std::string> names;
  for (const auto& [id, e] : memory.entities()) {
    MNEMO_FUZZ_CHECK(id == e.id && ids.insert(e.id).second);
    MNEMO_FUZZ_CHECK(names.insert(e.name).second);
    MNEMO_FUZZ_CHECK(e.centroid.allFinite() && e.centroid.cwiseAbs().maxCoeff() <= 1000.0);
  }
  return 0;
}
