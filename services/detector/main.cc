// detector: a real detector on real images; publishes each frame's detections for the memory.
//   detector --config deploy/config/detector.pbtxt [--domain 5] [--set backend=ONNX --set onnx.model=m.onnx ...]
#include "detector_config.h"
#include "detector_node.h"
#include "detector_topics.h"
#include "service/service_main.h"

int main(int argc, char** argv) {
  return mnemo::RunServiceMain<mnemo::config::DetectorServiceConfig, mnemo::detector::DetectorNode>(
      argc, argv, "detector", "mnemo detector: objects in real colour images, for the memory",
      mnemo::detector::ValidateConfig, mnemo::detector::Endpoints());
}
