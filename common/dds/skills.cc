#include "dds/skills.h"

namespace mnemo::dds {
namespace {
constexpr std::pair<const char*, msg::Skill> kSkills[] = {
    {"navigate", msg::SKILL_NAVIGATE}, {"explore", msg::SKILL_EXPLORE}, {"open", msg::SKILL_OPEN},
    {"close", msg::SKILL_CLOSE},       {"pick", msg::SKILL_PICK},       {"place", msg::SKILL_PLACE},
    {"wait", msg::SKILL_WAIT},         {"done", msg::SKILL_DONE}};
}  // namespace

const char* SkillName(msg::Skill skill) {
  for (const auto& [name, s] : kSkills) {
    if (s == skill) return name;
  }
  return nullptr;
}

bool ParseSkill(const std::string& name, msg::Skill* out) {
  for (const auto& [n, s] : kSkills) {
    if (name == n) {
      *out = s;
      return true;
    }
  }
  return false;
}

std::string RoomTypeName(msg::RoomType t) {
  switch (t) {
    case msg::ROOM_KITCHEN: return "kitchen";
    case msg::ROOM_LIVING_ROOM: return "living_room";
    case msg::ROOM_BEDROOM: return "bedroom";
    case msg::ROOM_BATHROOM: return "bathroom";
    default: return "room";
  }
}

static_assert(static_cast<int>(msg::CAUSE_EPISODE_DONE) == static_cast<int>(FailureCause::kEpisodeDone),
              "msg::FailureCause and FailureCause are in the same order");

msg::FailureCause ToMsg(FailureCause cause) { return static_cast<msg::FailureCause>(static_cast<int>(cause)); }

FailureCause FromMsg(msg::FailureCause cause) {
  const int c = static_cast<int>(cause);
  if (c < 0 || c > static_cast<int>(FailureCause::kEpisodeDone)) return FailureCause::kBadCall;
  return static_cast<FailureCause>(c);
}

}  // namespace mnemo::dds
