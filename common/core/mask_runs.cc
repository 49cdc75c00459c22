#include "core/mask_runs.h"

namespace mnemo {

std::vector<uint32_t> EncodeMaskRuns(const std::vector<uint8_t>& inside, int width, const PixelBox& box) {
  std::vector<uint32_t> runs;
  bool state = false;  // runs start with outside
  uint32_t count = 0;
  for (int v = box.v_min; v <= box.v_max; ++v) {
    for (int u = box.u_min; u <= box.u_max; ++u) {
      const bool in = inside[static_cast<size_t>(v) * width + u] != 0;
      if (in != state) {
        runs.push_back(count);
        count = 0;
        state = in;
      }
      ++count;
    }
  }
  runs.push_back(count);
  return runs;
}

int64_t DecodeMaskRuns(const std::vector<uint32_t>& runs, const PixelBox& box, const std::function<void(int u, int v)>& inside) {
  const int64_t area = box.Area(), w = box.Width();
  int64_t at = 0;
  bool in = false;
  for (uint32_t run : runs) {
    if (at + run > area) return at + run;  // more than the box: refused by the caller
    if (in) {
      for (int64_t i = at; i < at + run; ++i) inside(box.u_min + static_cast<int>(i % w), box.v_min + static_cast<int>(i / w));
    }
    at += run;
    in = !in;
  }
  return at;
}

}  // namespace mnemo
