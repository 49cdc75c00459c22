#pragma once
// Compression for off-board links: JPEG colour, 16-bit PNG depth/label images (OpenCV).
#include <cstdint>
#include <string>
#include <vector>

namespace mnemo::camera_source {

/// False with `error` if OpenCV fails (exceptions are caught here).
bool EncodeJpeg(const uint8_t* rgb, int width, int height, int quality, std::vector<uint8_t>* out, std::string* error);
bool EncodePng16(const uint16_t* data, int width, int height, std::vector<uint8_t>* out, std::string* error);
bool DecodeJpeg(const std::vector<uint8_t>& in, int* width, int* height, std::vector<uint8_t>* rgb, std::string* error);
bool DecodePng16(const std::vector<uint8_t>& in, int* width, int* height, std::vector<uint16_t>* data, std::string* error);

}  // namespace mnemo::camera_source
