#pragma once
// "Has the memory consumed frame N (and applied action A's result)?": the one question every
// reader of the memory's acknowledgment asks. A memory's state (mnemo/memory/state) names the
// newest frame it consumed and the newest action result it applied; the camera's back-pressure
// waits on it, and so does the planner before it plans the next step.
#include <cstdint>
#include <string>

namespace mnemo {

/// What a memory state says of its progress.
struct MemoryProgress {
  std::string episode;
  uint64_t frame_seq = 0;      ///< newest frame consumed
  std::string last_action_id;  ///< newest action result applied
};

/// The progress a memory state (any type with episode_id(), frame_seq(), last_action_id(): the
/// mnemo/memory/state sample) reports.
template <class State>
MemoryProgress ProgressOf(const State& m) {
  return MemoryProgress{m.episode_id(), m.frame_seq(), m.last_action_id()};
}

/// True when `m` is of `episode`, has consumed frame `frame_seq` (any frame, with `any_frame`: the
/// memory has the episode's map), and, unless `action_id` is empty, has applied its result.
inline bool MemoryHas(const MemoryProgress& m, const std::string& episode, uint64_t frame_seq,
                      const std::string& action_id = "", bool any_frame = false) {
  if (m.episode != episode || (!any_frame && m.frame_seq < frame_seq)) return false;
  return action_id.empty() || m.last_action_id == action_id;
}

}  // namespace mnemo
