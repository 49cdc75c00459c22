#pragma once
// The mask of one detection inside its box as run lengths: row-major over the box (the box's width
// per row), counts alternating outside, inside, outside, ..., starting with outside (0 first when
// the box's first pixel is inside), summing to the box's area. The form of Detection2D.mask_rle
// (idl/mnemo/msg/perception.idl), written by detectors and read by the memory.
#include <cstdint>
#include <functional>
#include <vector>

namespace mnemo {

/// An inclusive pixel box.
struct PixelBox {
  int u_min = 0, v_min = 0, u_max = 0, v_max = 0;
  int64_t Width() const { return u_max - u_min + 1; }
  int64_t Area() const { return Width() * (v_max - v_min + 1); }
};

/// The runs of `box` in `inside` (an image `width` pixels wide, nonzero = inside the object).
std::vector<uint32_t> EncodeMaskRuns(const std::vector<uint8_t>& inside, int width, const PixelBox& box);

/// Calls `inside(u, v)` for every pixel the runs mark inside `box`. Returns the number of pixels
/// the runs cover (the box's area for well-formed runs; the caller refuses anything else).
int64_t DecodeMaskRuns(const std::vector<uint32_t>& runs, const PixelBox& box, const std::function<void(int u, int v)>& inside);

}  // namespace mnemo
