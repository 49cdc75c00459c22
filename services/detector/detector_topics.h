#pragma once
// What the detector writes and reads (dds/contract.h): declared once, enforced when its endpoints
// are made, printed in the docs' topic table.
#include "dds/contract.h"

namespace mnemo::detector {

inline const dds::Endpoints& Endpoints() {
  using namespace dds::topics;
  static const dds::Endpoints e{"detector", {{&kDetections, ""}, {&kRosDetections2D, "ros2"}}, {{&kFrames, "frames without detections of their own"}}};
  return e;
}

}  // namespace mnemo::detector
