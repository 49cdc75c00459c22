#include "detector.h"

#include <algorithm>

namespace mnemo::detector {

void KeepBest(float min_score, size_t max_count, std::vector<Detection>* detections) {
  detections->erase(std::remove_if(detections->begin(), detections->end(), [&](const Detection& d) { return d.score < min_score; }),
                    detections->end());
  std::stable_sort(detections->begin(), detections->end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
  if (detections->size() > max_count) detections->resize(max_count);
}

}  // namespace mnemo::detector
