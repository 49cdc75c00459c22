#pragma once
// `mnemo export --recording FILE.mcap`: EPM update examples for fine-tuning a VLM to write the
// memory's ops (docs/services/memory.md, "EPM datasets"). The recording gives each frame's image
// and pose (mnemo/camera/frames_compressed), the detector's boxes (in the frame, or
// mnemo/perception/detections), the memory's ops for it (mnemo/memory/updates) and the memory
// before it (mnemo/memory/state: the newest state the memory wrote before the update, by its
// source timestamps, one clock). The feedback database gives what later picks and close looks
// said about the entities (memory::CorrectOps) and each episode's DDAFT weight.
#include <string>

#include "store/episode_store.h"

namespace mnemo::tools {

struct EpmExportOptions {
  std::string recording;
  std::string out_dir;        ///< epm.jsonl and epm_frames/ go here (it must exist)
  double temperature = 0.3;   ///< DDAFT's tau for the episode weights (the trainer's default)
};

struct EpmExportCounts {
  int updates = 0;  ///< memory updates in the recording
  int rows = 0;
  int no_frame = 0;          ///< updates whose frame the recording does not hold
  int no_memory_before = 0;  ///< ... or whose memory before it does not (a state the recorder lost)
  int relabelled = 0, dropped = 0;  ///< ops put right by feedback
  int inexpressible = 0;  ///< ops with no pixel whose entity projects off the image (memory::ExpressibleOps)
  int episodes = 0, episodes_with_feedback = 0, episodes_without_record = 0;
};

/// Writes `out_dir`/epm.jsonl and the frames' JPEGs in `out_dir`/epm_frames/. `store` may be null
/// (no corrections, weight 1). False with `error` naming the file and what was wrong.
bool ExportEpm(const EpmExportOptions& options, store::EpisodeStore* store, EpmExportCounts* counts, std::string* error);

}  // namespace mnemo::tools
