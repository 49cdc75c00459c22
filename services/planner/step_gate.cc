#include "step_gate.h"

namespace mnemo::planner {

bool StepGate::MemoryReady(const MemoryProgress* m) const {
  return m && MemoryHas(*m, expect_.episode, expect_.frame_seq, expect_.action_id);
}

bool StepGate::RobotReady(const RobotProgress* r) const {
  return r && r->episode == expect_.episode && r->sim_steps >= expect_.sim_steps;
}

bool StepGate::TruthReady(const TruthProgress* t) const {
  return !expect_.truth || (t && t->episode == expect_.episode && t->frame_seq >= expect_.frame_seq);
}

StepGate::Verdict StepGate::Check(const MemoryProgress* memory, const RobotProgress* robot, const TruthProgress* truth,
                                  Clock::time_point now) {
  if (!armed_) return Verdict::kIdle;
  if (MemoryReady(memory) && RobotReady(robot) && TruthReady(truth)) {
    armed_ = false;
    return Verdict::kReady;
  }
  if (now >= deadline_) {
    armed_ = false;
    return Verdict::kTimedOut;
  }
  return Verdict::kWaiting;
}

std::string StepGate::Missing(const MemoryProgress* m, const RobotProgress* r, const TruthProgress* t) const {
  std::string out;
  if (!MemoryReady(m)) {
    out += "memory of episode " + expect_.episode + " at frame " + std::to_string(expect_.frame_seq);
    if (!expect_.action_id.empty()) out += " with result " + expect_.action_id + " applied";
    out += m ? " (has episode " + m->episode + ", frame " + std::to_string(m->frame_seq) + ", result '" + m->last_action_id + "')"
             : " (no memory state yet)";
  }
  if (!RobotReady(r)) {
    if (!out.empty()) out += "; ";
    out += "robot state at step " + std::to_string(expect_.sim_steps) +
           (r ? " (has " + std::to_string(r->sim_steps) + " of episode " + r->episode + ")" : " (none yet)");
  }
  if (!TruthReady(t)) {
    if (!out.empty()) out += "; ";
    out += "ground truth at frame " + std::to_string(expect_.frame_seq) +
           (t ? " (has frame " + std::to_string(t->frame_seq) + " of episode " + t->episode + ")" : " (none yet)");
  }
  return out;
}

}  // namespace mnemo::planner
