// Zone masks (Nav2 costmap filters): loading and the filters' rules. The pixel rules are
// nav2_map_server's loadMapFromFile (map_io.cpp), the cost and speed rules Nav2's
// CostmapFilter::getMaskCost, KeepoutFilter and SpeedFilter (docs/maps.md "Zones").

#include "maps/zone_mask.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

#include "maps/map_file.hpp"

namespace safenav::maps {
namespace {

[[noreturn]] void fail_zones(const std::filesystem::path& file, const std::string& problem) {
  throw std::runtime_error("zones '" + file.string() + "': " + problem);
}

/// nav2_map_server's value of one pixel (loadMapFromFile). `shade` is the pixel's brightness in
/// [0, 1]: the mean of R, G, B, and in trinary mode also of the alpha (opacity) channel when the
/// image has one.
std::int8_t nav2_value(const cv::Mat& img, double full_scale, int r, int c,
                       const MapMetadata& meta) {
  const int channels = img.channels();
  const bool alpha = map_file::has_alpha(img);
  const int colour = alpha ? channels - 1 : channels;
  // A grey pixel counts as R = G = B = grey: its mean is the grey value either way.
  double sum = 0.0;
  for (int k = 0; k < colour; ++k) sum += map_file::channel(img, r, c, k);
  double mean = sum / colour;
  const double opacity = alpha ? map_file::channel(img, r, c, channels - 1) : full_scale;
  if (meta.mode == MapMode::Trinary && alpha) mean = (3.0 * mean + opacity) / 4.0;
  const double shade = mean / full_scale;
  const double occ = meta.negate ? shade : 1.0 - shade;
  switch (meta.mode) {
    case MapMode::Trinary:
      if (meta.occupied_thresh < occ) return 100;
      if (occ < meta.free_thresh) return 0;
      return -1;
    case MapMode::Scale:
      if (opacity != full_scale) return -1;
      if (meta.occupied_thresh < occ) return 100;
      if (occ < meta.free_thresh) return 0;
      return static_cast<std::int8_t>(
          std::rint((occ - meta.free_thresh) / (meta.occupied_thresh - meta.free_thresh) * 100.0));
    case MapMode::Raw: {
      // The pixel value itself (negate does not apply); above 100 is unknown.
      const double raw = std::round(shade * 255.0);
      return raw >= 0.0 && raw <= 100.0 ? static_cast<std::int8_t>(raw) : std::int8_t{-1};
    }
  }
  return -1;
}

/// Reads an optional number key of a filter entry.
double number(const YAML::Node& entry, const char* key, double fallback,
              const std::filesystem::path& file, int index) {
  const YAML::Node node = entry[key];
  if (!node.IsDefined() || node.IsNull()) return fallback;
  double value = 0.0;
  if (!node.IsScalar() || !YAML::convert<double>::decode(node, value) || !std::isfinite(value)) {
    fail_zones(file, "filter " + std::to_string(index) + ": " + key + " must be a finite number");
  }
  return value;
}

}  // namespace

const char* to_string(ZoneFilterType type) {
  switch (type) {
    case ZoneFilterType::Keepout:
      return "keepout";
    case ZoneFilterType::SpeedPercent:
      return "speed_percent";
    case ZoneFilterType::SpeedAbsolute:
      return "speed_absolute";
  }
  return "keepout";
}

int mask_cost(std::int8_t value) {
  if (value < 0) return kNoInformation;
  return static_cast<int>(std::round(static_cast<double>(value) * kLethalCost / 100.0));
}

ZoneMask ZoneMask::parse(std::string_view yaml_text, std::span<const std::uint8_t> image_bytes,
                         ZoneFilterInfo info, const std::filesystem::path& source, int max_side) {
  MapMetadata meta = map_file::parse_yaml(yaml_text, source);
  if (meta.origin.yaw != 0.0) {
    map_file::fail(source,
                   "origin yaw must be 0 for a filter mask (Nav2's costmap filters ignore it, "
                   "so the mask would not cover what it shows)");
  }
  if (!std::isfinite(info.base) || !std::isfinite(info.multiplier)) {
    map_file::fail(source, "filter base and multiplier must be finite");
  }
  meta.image = source.parent_path() / meta.image;
  const map_file::DecodedImage decoded = map_file::decode_image(image_bytes, meta.image, max_side);
  const cv::Mat& img = decoded.pixels;

  ZoneMask mask;
  mask.info_ = info;
  mask.metadata_ = meta;
  mask.source_ = source;
  mask.frame_.width = img.cols;
  mask.frame_.height = img.rows;
  mask.frame_.resolution = meta.resolution;
  mask.frame_.origin = meta.origin;
  mask.values_.resize(static_cast<std::size_t>(img.cols) * static_cast<std::size_t>(img.rows));
  for (int r = 0; r < img.rows; ++r) {
    const int row = img.rows - 1 - r;  // the image's top row is the grid's last
    for (int c = 0; c < img.cols; ++c) {
      mask.values_[mask.frame_.index(c, row)] = nav2_value(img, decoded.full_scale, r, c, meta);
    }
  }
  return mask;
}

ZoneMask ZoneMask::load(const std::filesystem::path& yaml, ZoneFilterInfo info) {
  const std::vector<std::uint8_t> yaml_bytes =
      map_file::read_file(yaml, map_file::kMaxYamlBytes, "mask YAML");
  const std::string_view text(reinterpret_cast<const char*>(yaml_bytes.data()), yaml_bytes.size());
  const MapMetadata meta = map_file::parse_yaml(text, yaml);
  const std::vector<std::uint8_t> image =
      map_file::read_file(yaml.parent_path() / meta.image, map_file::kMaxImageBytes, "mask image");
  return parse(text, image, info, yaml);
}

bool ZoneMask::value_at(double x, double y, std::int8_t* value) const {
  int col = 0, row = 0;
  if (!frame_.world_to_cell(x, y, &col, &row)) return false;
  *value = values_[frame_.index(col, row)];
  return true;
}

std::vector<std::uint8_t> encode_mask_png(const ZoneMask& mask) {
  const GridFrame& f = mask.frame();
  cv::Mat img(f.height, f.width, CV_8UC1);
  for (int row = 0; row < f.height; ++row) {
    std::uint8_t* out = img.ptr<std::uint8_t>(f.height - 1 - row);
    for (int col = 0; col < f.width; ++col) {
      const std::int8_t v = mask.values()[f.index(col, row)];
      out[col] = v < 0 ? 255 : static_cast<std::uint8_t>(v);
    }
  }
  std::vector<std::uint8_t> png;
  cv::imencode(".png", img, png);
  return png;
}

ZoneSet::ZoneSet(std::vector<ZoneMask> masks, std::filesystem::path source)
    : masks_(std::move(masks)), source_(std::move(source)) {}

ZoneSet ZoneSet::load(const std::filesystem::path& zones_yaml) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = map_file::read_file(zones_yaml, map_file::kMaxYamlBytes, "zones");
  } catch (const std::runtime_error& e) {
    fail_zones(zones_yaml, e.what());
  }
  YAML::Node root;
  try {
    root = YAML::Load(std::string(bytes.begin(), bytes.end()));
  } catch (const YAML::Exception& e) {
    fail_zones(zones_yaml, std::string("not valid YAML: ") + e.what());
  }
  if (!root.IsMap() || root.size() != 1 || !root["filters"] || !root["filters"].IsSequence()) {
    fail_zones(zones_yaml, "must be a mapping with one key, 'filters': a list of masks");
  }
  std::vector<ZoneMask> masks;
  int index = 0;
  for (const YAML::Node& entry : root["filters"]) {
    ++index;
    const std::string which = "filter " + std::to_string(index);
    if (!entry.IsMap()) fail_zones(zones_yaml, which + " must be a mapping");
    static const std::set<std::string> kKeys = {"type", "base", "multiplier", "yaml_filename"};
    for (const auto& kv : entry) {
      const std::string key = kv.first.as<std::string>("");
      if (!kKeys.contains(key)) {
        fail_zones(zones_yaml, which + ": unknown key '" + key +
                                   "' (known: type, base, multiplier, yaml_filename)");
      }
    }
    int type = -1;
    if (!entry["type"] || !entry["type"].IsScalar() ||
        !YAML::convert<int>::decode(entry["type"], type) || type < 0 || type > 2) {
      fail_zones(zones_yaml, which +
                                 ": type must be 0 (keepout), 1 (speed limit in %) or 2 (speed "
                                 "limit in m/s)");
    }
    ZoneFilterInfo info;
    info.type = static_cast<ZoneFilterType>(type);
    info.base = number(entry, "base", 0.0, zones_yaml, index);
    info.multiplier = number(entry, "multiplier", 1.0, zones_yaml, index);
    const YAML::Node file = entry["yaml_filename"];
    if (!file || !file.IsScalar() || file.Scalar().empty()) {
      fail_zones(zones_yaml, which + ": yaml_filename (the mask's map_server YAML) is missing");
    }
    try {
      masks.push_back(ZoneMask::load(zones_yaml.parent_path() / file.Scalar(), info));
    } catch (const std::runtime_error& e) {
      fail_zones(zones_yaml, which + ": " + e.what());
    }
  }
  if (masks.size() > 16) fail_zones(zones_yaml, "at most 16 filters");
  return ZoneSet(std::move(masks), zones_yaml);
}

bool ZoneSet::has_keepout() const {
  return std::any_of(masks_.begin(), masks_.end(),
                     [](const ZoneMask& m) { return m.info().type == ZoneFilterType::Keepout; });
}

int ZoneSet::keepout_cost(double x, double y) const {
  int best = kNoInformation;
  for (const ZoneMask& m : masks_) {
    if (m.info().type != ZoneFilterType::Keepout) continue;
    std::int8_t value = -1;
    if (!m.value_at(x, y, &value)) continue;
    const int cost = mask_cost(value);
    if (cost == kNoInformation) continue;
    // KeepoutFilter: a mask cost replaces what is there if higher or if nothing is known.
    if (best == kNoInformation || cost > best) best = cost;
  }
  return best;
}

double ZoneSet::speed_limit(double x, double y, double max_speed) const {
  double limit = std::numeric_limits<double>::infinity();
  for (const ZoneMask& m : masks_) {
    const ZoneFilterInfo& info = m.info();
    if (info.type == ZoneFilterType::Keepout) continue;
    std::int8_t value = 0;
    if (!m.value_at(x, y, &value)) continue;  // outside the mask: no limit from it
    if (value < 0) return std::numeric_limits<double>::quiet_NaN();
    if (value == 0) continue;  // SPEED_MASK_NO_LIMIT
    double v = value * info.multiplier + info.base;
    const bool percent = info.type == ZoneFilterType::SpeedPercent;
    // SpeedFilter discards limits out of range, and 0 is its NO_SPEED_LIMIT value.
    if (v < 0.0 || (percent && v > 100.0) || v == 0.0) continue;
    if (percent) v = v / 100.0 * max_speed;
    limit = std::min(limit, v);
  }
  return limit;
}

}  // namespace safenav::maps
