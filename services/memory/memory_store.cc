#include "memory_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include "mnemo/records/memory.pb.h"

namespace mnemo::memory {
namespace {

constexpr uint32_t kFormatVersion = 1;
constexpr char kMagic[8] = {'M', 'N', 'E', 'M', 'O', 'M', 'E', '1'};
constexpr double kMaxCoordinate = 1000.0;    // metres: nothing in a home lies farther out
constexpr double kMaxFurnitureSize = 50.0;   // metres, any side

uint64_t Fnv1a64(const std::string& bytes) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

// On disk: 8 magic bytes, the payload's FNV-1a 64 (little-endian), the payload. A flipped bit
// anywhere fails the checksum instead of parsing into a silently wrong memory.
std::string Envelope(const std::string& payload) {
  std::string out(kMagic, sizeof(kMagic));
  const uint64_t h = Fnv1a64(payload);
  for (int k = 0; k < 8; ++k) out.push_back(static_cast<char>((h >> (8 * k)) & 0xff));
  return out + payload;
}

bool OpenEnvelope(const std::string& bytes, std::string* payload, std::string* error) {
  if (bytes.size() < 16 || bytes.compare(0, 8, std::string(kMagic, sizeof(kMagic))) != 0) {
    *error = "not a mnemo memory file (no MNEMOME1 header)";
    return false;
  }
  uint64_t h = 0;
  for (int k = 0; k < 8; ++k) h |= static_cast<uint64_t>(static_cast<unsigned char>(bytes[8 + k])) << (8 * k);
  *payload = bytes.substr(16);
  if (Fnv1a64(*payload) != h) {
    *error = "checksum mismatch (the file is corrupt)";
    return false;
  }
  return true;
}

void ToProto(const Eigen::Vector3d& v, records::Vec3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}
Eigen::Vector3d FromProto(const records::Vec3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

bool SaveMemory(const std::string& path, const Memory& memory, const StoredMemory& meta, std::string* error) {
  records::MemorySnapshot s;
  s.set_format_version(kFormatVersion);
  s.set_robot_id(meta.robot_id);
  s.set_episode_id(meta.episode_id);
  s.set_frame_seq(meta.frame_seq);
  s.set_version(memory.version());
  s.set_next_id(memory.next_id());
  for (const auto& f : memory.furniture()) {
    auto* pf = s.add_furniture();
    pf->set_id(f.id);
    pf->set_type(f.type);
    pf->set_room(f.room);
    ToProto(f.box.min(), pf->mutable_min());
    ToProto(f.box.max(), pf->mutable_max());
    pf->set_openable(f.openable);
    pf->set_open(f.open);
  }
  for (const auto& [id, e] : memory.entities()) {
    auto* pe = s.add_entities();
    pe->set_id(e.id);
    pe->set_name(e.name);
    pe->set_category(e.category);
    ToProto(e.centroid, pe->mutable_centroid());
    pe->set_state(std::string(EntityStateName(e.state)));
    pe->set_relation(e.relation);
    pe->set_target(e.target);
    pe->set_is_static(e.is_static);
    pe->set_observations(e.observations);
    pe->set_confidence(e.confidence);
    pe->set_last_seen_frame(e.last_seen_frame);
  }
  std::string payload;
  if (!s.SerializeToString(&payload)) {
    *error = path + ": could not serialise";
    return false;
  }
  const std::string bytes = Envelope(payload);
  const std::string tmp = path + ".tmp";
  const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    *error = tmp + ": " + std::strerror(errno);
    return false;
  }
  const bool ok = write(fd, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size()) && fsync(fd) == 0;
  close(fd);
  // The current file becomes the last good copy before the new one takes its place: a crash
  // between the two renames leaves the copy, which Load falls back to.
  if (ok && access(path.c_str(), F_OK) == 0) rename(path.c_str(), (path + ".prev").c_str());
  if (!ok || rename(tmp.c_str(), path.c_str()) != 0) {
    *error = path + ": " + std::strerror(errno);
    unlink(tmp.c_str());
    return false;
  }
  // The rename itself is durable once the directory is synced.
  const std::string dir = path.substr(0, path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/'));
  const int dfd = open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    fsync(dfd);
    close(dfd);
  }
  return true;
}

bool LoadMemory(const std::string& path, const std::string& robot_id, Memory* memory, StoredMemory* meta,
                std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open";
    return false;
  }
  std::stringstream buf;
  buf << in.rdbuf();
  std::string payload;
  if (!OpenEnvelope(buf.str(), &payload, error)) {
    *error = path + ": " + *error;
    return false;
  }
  records::MemorySnapshot s;
  if (!s.ParseFromString(payload)) {
    *error = path + ": not a memory snapshot (corrupt or another file)";
    return false;
  }
  if (s.format_version() != kFormatVersion) {
    *error = path + ": format version " + std::to_string(s.format_version()) + " is not supported (expected " +
             std::to_string(kFormatVersion) + ")";
    return false;
  }
  if (s.robot_id() != robot_id) {
    *error = path + ": holds the memory of robot '" + s.robot_id().substr(0, 64) + "', not of '" + robot_id + "'";
    return false;
  }
  auto sane = [](const Eigen::Vector3d& v) { return v.allFinite() && v.cwiseAbs().maxCoeff() <= kMaxCoordinate; };
  std::vector<Furniture> furniture;
  std::set<std::string> furniture_ids;
  for (const auto& f : s.furniture()) {
    const Eigen::Vector3d lo = FromProto(f.min()), hi = FromProto(f.max());
    if (!sane(lo) || !sane(hi) || (hi - lo).minCoeff() < 0 || (hi - lo).maxCoeff() > kMaxFurnitureSize) {
      *error = path + ": furniture '" + f.id().substr(0, 64) + "' has a bad box";
      return false;
    }
    if (!furniture_ids.insert(f.id()).second) {
      *error = path + ": furniture id '" + f.id().substr(0, 64) + "' appears twice";
      return false;
    }
    furniture.push_back({f.id(), f.type(), f.room(), Eigen::AlignedBox3d(lo, hi), f.openable(), f.open()});
  }
  std::map<uint32_t, Entity> entities;
  std::set<std::string> names;
  for (const auto& pe : s.entities()) {
    Entity e;
    e.id = pe.id();
    e.name = pe.name();
    e.category = pe.category();
    e.centroid = FromProto(pe.centroid());
    const auto state = ParseEntityState(pe.state());
    if (!state) {
      *error = path + ": entity " + std::to_string(e.id) + " has an unknown state '" + pe.state().substr(0, 32) + "'";
      return false;
    }
    e.state = *state;
    e.relation = pe.relation();
    e.target = pe.target();
    e.is_static = pe.is_static();
    e.observations = pe.observations();
    e.confidence = pe.confidence();
    e.last_seen_frame = pe.last_seen_frame();
    if (!sane(e.centroid) || e.id >= s.next_id() || e.name.empty()) {
      *error = path + ": entity " + std::to_string(e.id) + " is invalid";
      return false;
    }
    if (entities.count(e.id) || !names.insert(e.name).second) {
      *error = path + ": entity id " + std::to_string(e.id) + " or name '" + e.name.substr(0, 64) + "' appears twice";
      return false;
    }
    entities[e.id] = e;
  }
  memory->Restore(std::move(furniture), std::move(entities), s.next_id(), s.version());
  meta->robot_id = s.robot_id();
  meta->episode_id = s.episode_id();
  meta->frame_seq = s.frame_seq();
  return true;
}

bool LoadOrRecover(const std::string& path, const std::string& robot_id, Memory* memory, StoredMemory* meta,
                   std::vector<RecoveryNote>* notes) {
  std::string why;
  if (access(path.c_str(), F_OK) == 0) {
    if (LoadMemory(path, robot_id, memory, meta, &why)) return true;
    const std::string aside = Quarantine(path);
    notes->push_back({true, why + (aside.empty() ? " (could not move it aside)" : "; moved aside to " + aside)});
  }
  const std::string prev = path + ".prev";
  if (access(prev.c_str(), F_OK) != 0) return false;
  if (LoadMemory(prev, robot_id, memory, meta, &why)) {
    notes->push_back({false, "resumed from the last good copy " + prev});
    return true;
  }
  const std::string aside = Quarantine(prev);
  notes->push_back({true, why + (aside.empty() ? " (could not move it aside)" : "; moved aside to " + aside)});
  return false;
}

}  // namespace mnemo::memory
