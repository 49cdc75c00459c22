#include "frame_codec.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace mnemo::camera_source {

bool EncodeJpeg(const uint8_t* rgb, int width, int height, int quality, std::vector<uint8_t>* out, std::string* error) {
  try {
    cv::Mat m(height, width, CV_8UC3, const_cast<uint8_t*>(rgb)), bgr;
    cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
    return cv::imencode(".jpg", bgr, *out, {cv::IMWRITE_JPEG_QUALITY, quality});
  } catch (const cv::Exception& e) {
    *error = std::string("JPEG encode: ") + e.what();
    return false;
  }
}

bool EncodePng16(const uint16_t* data, int width, int height, std::vector<uint8_t>* out, std::string* error) {
  try {
    cv::Mat m(height, width, CV_16UC1, const_cast<uint16_t*>(data));
    return cv::imencode(".png", m, *out, {cv::IMWRITE_PNG_COMPRESSION, 1});
  } catch (const cv::Exception& e) {
    *error = std::string("PNG encode: ") + e.what();
    return false;
  }
}

bool DecodeJpeg(const std::vector<uint8_t>& in, int* width, int* height, std::vector<uint8_t>* rgb, std::string* error) {
  try {
    cv::Mat bgr = cv::imdecode(in, cv::IMREAD_COLOR), m;
    if (bgr.empty()) {
      *error = "not a JPEG image";
      return false;
    }
    cv::cvtColor(bgr, m, cv::COLOR_BGR2RGB);
    *width = m.cols;
    *height = m.rows;
    rgb->assign(m.data, m.data + m.total() * 3);
    return true;
  } catch (const cv::Exception& e) {
    *error = std::string("JPEG decode: ") + e.what();
    return false;
  }
}

bool DecodePng16(const std::vector<uint8_t>& in, int* width, int* height, std::vector<uint16_t>* data, std::string* error) {
  try {
    cv::Mat m = cv::imdecode(in, cv::IMREAD_UNCHANGED);
    if (m.empty() || m.type() != CV_16UC1) {
      *error = "not a 16-bit 1-channel PNG";
      return false;
    }
    *width = m.cols;
    *height = m.rows;
    data->assign(reinterpret_cast<const uint16_t*>(m.data), reinterpret_cast<const uint16_t*>(m.data) + m.total());
    return true;
  } catch (const cv::Exception& e) {
    *error = std::string("PNG decode: ") + e.what();
    return false;
  }
}

}  // namespace mnemo::camera_source
