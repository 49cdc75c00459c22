#include "memory_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "mnemo/records/memory.pb.h"

namespace mnemo::memory {
namespace {

constexpr uint32_t kFormatVersion = 1;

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
    pe->set_state(e.state);
    pe->set_relation(e.relation);
    pe->set_target(e.target);
    pe->set_is_static(e.is_static);
    pe->set_observations(e.observations);
    pe->set_last_seen_frame(e.last_seen_frame);
  }
  std::string bytes;
  if (!s.SerializeToString(&bytes)) {
    *error = path + ": could not serialise";
    return false;
  }
  const std::string tmp = path + ".tmp";
  const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    *error = tmp + ": " + std::strerror(errno);
    return false;
  }
  const bool ok = write(fd, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size()) && fsync(fd) == 0;
  close(fd);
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

bool LoadMemory(const std::string& path, Memory* memory, StoredMemory* meta, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open";
    return false;
  }
  std::stringstream buf;
  buf << in.rdbuf();
  records::MemorySnapshot s;
  if (!s.ParseFromString(buf.str())) {
    *error = path + ": not a memory snapshot (corrupt or another file)";
    return false;
  }
  if (s.format_version() != kFormatVersion) {
    *error = path + ": format version " + std::to_string(s.format_version()) + " is not supported (expected " +
             std::to_string(kFormatVersion) + ")";
    return false;
  }
  std::vector<Furniture> furniture;
  for (const auto& f : s.furniture()) {
    furniture.push_back({f.id(), f.type(), f.room(), Eigen::AlignedBox3d(FromProto(f.min()), FromProto(f.max())), f.openable(), f.open()});
  }
  std::map<uint32_t, Entity> entities;
  for (const auto& pe : s.entities()) {
    Entity e;
    e.id = pe.id();
    e.name = pe.name();
    e.category = pe.category();
    e.centroid = FromProto(pe.centroid());
    e.state = pe.state();
    e.relation = pe.relation();
    e.target = pe.target();
    e.is_static = pe.is_static();
    e.observations = pe.observations();
    e.last_seen_frame = pe.last_seen_frame();
    if (!e.centroid.allFinite() || e.id >= s.next_id()) {
      *error = path + ": entity " + std::to_string(e.id) + " is invalid";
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

}  // namespace mnemo::memory
