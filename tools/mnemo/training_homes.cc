#include "training_homes.h"

#include <unistd.h>

#include <map>
#include <set>

#include <google/protobuf/text_format.h>

#include "mnemo/records/likelihood.pb.h"

namespace mnemo::tools {

std::string WriteModelFile(const planning::LearnedLikelihood& model, std::string* error) {
  records::LikelihoodModel proto;
  model.ToProto(&proto);
  return WriteModelFile(proto, error);
}

std::string WriteModelFile(const records::LikelihoodModel& proto, std::string* error) {
  std::string text;
  google::protobuf::TextFormat::PrintToString(proto, &text);
  char path[] = "/tmp/mnemo-likelihood-XXXXXX";
  const int fd = mkstemp(path);
  const bool ok = fd >= 0 && write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  if (fd >= 0) close(fd);
  if (!ok) {
    *error = std::string("cannot write a likelihood model to ") + path;
    return "";
  }
  return path;
}

planning::ReceptacleMap ReceptacleMapOf(const world::Home& h) {
  std::vector<planning::ReceptacleInfo> rec;
  for (const auto& f : h.furniture) {
    rec.push_back({f.id, f.type, world::RoomTypeName(h.rooms[f.room].type), f.box, f.kind == world::ReceptacleKind::kContainer});
  }
  return planning::ReceptacleMap(h.grid, rec, h.start);
}

planning::LearnedLikelihood TrainFromHomes(uint64_t first, uint64_t last, size_t* observations, bool instances) {
  std::set<std::string> vocabulary;
  std::vector<world::Home> homes;
  for (uint64_t s = first; s <= last; ++s) {
    homes.push_back(world::GenerateHome(s));
    for (const auto& o : homes.back().objects) vocabulary.insert(o.type);
  }
  planning::LearnedLikelihood model;
  *observations = 0;
  for (const auto& h : homes) {
    std::vector<std::set<std::string>> contents(h.furniture.size());
    for (size_t o = 0; o < h.objects.size(); ++o) contents[h.initial[o].furniture].insert(h.objects[o].type);
    for (size_t f = 0; f < h.furniture.size(); ++f) {
      for (const auto& t : vocabulary) {
        model.Observe(world::RoomTypeName(h.rooms[h.furniture[f].room].type), h.furniture[f].type, t, contents[f].count(t) > 0);
        ++*observations;
      }
    }
    if (!instances) continue;
    std::map<std::string, int> count;
    for (const auto& o : h.objects) ++count[o.type];
    for (const auto& [t, c] : count) model.ObserveInstances(t, c);
  }
  return model;
}

}  // namespace mnemo::tools
