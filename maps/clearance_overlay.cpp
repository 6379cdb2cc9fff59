#include "maps/clearance_overlay.hpp"

#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace safenav::maps {

namespace {
// The smallest float f with double(f) >= x: `cell >= f` is then exactly `double(cell) >= x`,
// the comparison FreeSpace (the planner's validity checker) makes.
float float_threshold(double x) {
  float f = static_cast<float>(x);
  if (static_cast<double>(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}
}  // namespace

std::vector<ClearanceClass> classify_clearance(const ClearanceMap& field, const ClearanceBands& b) {
  const float keep_out = float_threshold(b.keep_out());
  const float required = float_threshold(b.required());
  const std::vector<float>& cells = field.cells();
  std::vector<ClearanceClass> out(cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const float c = cells[i];
    out[i] = c <= 0.0f      ? ClearanceClass::Blocked
             : c < keep_out ? ClearanceClass::TooClose
             : c < required ? ClearanceClass::Margin
                            : ClearanceClass::Free;
  }
  return out;
}

std::vector<std::uint8_t> encode_clearance_png(const ClearanceMap& field, const ClearanceBands& b) {
  const std::vector<ClearanceClass> classes = classify_clearance(field, b);
  const int width = field.frame().width;
  const int height = field.frame().height;
  std::vector<std::uint8_t> grey(classes.size());
  for (int r = 0; r < height; ++r) {
    const int out_row = height - 1 - r;
    for (int c = 0; c < width; ++c) {
      const auto k = static_cast<std::uint8_t>(classes[field.frame().index(c, r)]);
      grey[field.frame().index(c, out_row)] = static_cast<std::uint8_t>(85 * k);
    }
  }
  const cv::Mat image(height, width, CV_8UC1, grey.data());
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", image, png, {cv::IMWRITE_PNG_COMPRESSION, 3})) {
    throw std::runtime_error("clearance overlay: PNG encoding failed");
  }
  return png;
}

}  // namespace safenav::maps
