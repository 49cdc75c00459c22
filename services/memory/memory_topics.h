#pragma once
// What the memory writes and reads (dds/contract.h): declared once, enforced when its endpoints
// are made, printed in the docs' topic table.
#include "dds/contract.h"

namespace mnemo::memory {

inline const dds::Endpoints& Endpoints() {
  using namespace dds::topics;
  static const dds::Endpoints e{"memory",
                                {{&kMemoryUpdates, ""}, {&kMemoryState, ""}, {&kRosMarkers, "ros2"}},
                                {{&kStaticMap, ""},
                                 {&kFrames, ""},
                                 {&kLentFrames, ""},
                                 {&kRobotState, ""},
                                 {&kActions, ""},
                                 {&kActionResults, ""},
                                 {&kDetections, "frames without detections of their own"},
                                 {&kPolicy, "follow_policy"}}};
  return e;
}

}  // namespace mnemo::memory
