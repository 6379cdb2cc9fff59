// map_server YAML + image loading: OccupancyMap::load and OccupancyMap::parse.
// Semantics follow map_server (ROS 1) and nav2_map_server; where they differ docs/maps.md says
// which one is followed and why. The YAML and image reading is map_file.cpp's.

#include <cmath>
#include <string>

#include "maps/map_file.hpp"
#include "maps/occupancy_map.hpp"

namespace safenav::maps {
namespace {

using map_file::fail;

/// Brightness of one pixel, map_server style: the mean of the colour channels, alpha ignored.
double mean_colour(const cv::Mat& img, int r, int c) {
  const int channels = img.channels();
  const int colour_channels = (channels == 2 || channels == 4) ? channels - 1 : channels;
  double sum = 0.0;
  for (int k = 0; k < colour_channels; ++k) {
    sum += img.depth() == CV_8U ? img.ptr<std::uint8_t>(r)[c * channels + k]
                                : img.ptr<std::uint16_t>(r)[c * channels + k];
  }
  return sum / colour_channels;
}

}  // namespace

OccupancyMap OccupancyMap::parse(std::string_view yaml_text,
                                 std::span<const std::uint8_t> image_bytes,
                                 const std::filesystem::path& source, int max_side) {
  MapMetadata meta = map_file::parse_yaml(yaml_text, source);
  meta.image = source.parent_path() / meta.image;
  const std::filesystem::path& image_name = meta.image;

  const map_file::DecodedImage decoded = map_file::decode_image(image_bytes, image_name, max_side);
  const cv::Mat& img = decoded.pixels;
  const double full_scale = decoded.full_scale;

  OccupancyMap map;
  map.set_frame(img.cols, img.rows, meta.resolution, meta.origin);
  map.metadata_ = meta;
  map.source_ = source;
  const std::size_t n = static_cast<std::size_t>(img.cols) * static_cast<std::size_t>(img.rows);
  map.cells_.resize(n);
  map.occupancy_.resize(n);
  const double occ_th = meta.occupied_thresh;
  const double free_th = meta.free_thresh;
  for (int r = 0; r < img.rows; ++r) {
    const int grid_row = img.rows - 1 - r;  // image top row = largest y
    for (int c = 0; c < img.cols; ++c) {
      // map_server: p = (255 - mean) / 255, or mean / 255 when negated.
      const double mean = mean_colour(img, r, c);
      const double occ = meta.negate ? mean / full_scale : (full_scale - mean) / full_scale;
      CellState state = CellState::Unknown;
      std::int8_t value = -1;
      if (meta.mode == MapMode::Raw) {
        // nav2 raw: the pixel value itself is the OccupancyGrid value, > 100 means unknown.
        // (negate does not apply in raw mode, as in nav2)
        const double raw = std::round(mean / full_scale * 255.0);
        if (raw <= 100.0) {
          value = static_cast<std::int8_t>(raw);
          state = raw / 100.0 > occ_th    ? CellState::Occupied
                  : raw / 100.0 < free_th ? CellState::Free
                                          : CellState::Unknown;
        }
      } else if (occ > occ_th) {
        state = CellState::Occupied;
        value = 100;
      } else if (occ < free_th) {
        state = CellState::Free;
        value = 0;
      } else if (meta.mode == MapMode::Scale) {
        // Between the thresholds: a graded cost for costmaps, but not known to be free.
        value = static_cast<std::int8_t>(1.0 + 98.0 * (occ - free_th) / (occ_th - free_th));
      }
      const std::size_t i =
          static_cast<std::size_t>(grid_row) * static_cast<std::size_t>(img.cols) +
          static_cast<std::size_t>(c);
      map.cells_[i] = state;
      map.occupancy_[i] = value;
    }
  }
  return map;
}

OccupancyMap OccupancyMap::load(const std::filesystem::path& yaml) {
  const std::vector<std::uint8_t> yaml_bytes =
      map_file::read_file(yaml, map_file::kMaxYamlBytes, "map YAML");
  const std::string_view text(reinterpret_cast<const char*>(yaml_bytes.data()), yaml_bytes.size());
  // Fail early on the YAML, before the image.
  const MapMetadata meta = map_file::parse_yaml(text, yaml);
  const std::vector<std::uint8_t> image =
      map_file::read_file(yaml.parent_path() / meta.image, map_file::kMaxImageBytes, "map image");
  return parse(text, image, yaml);
}

}  // namespace safenav::maps
