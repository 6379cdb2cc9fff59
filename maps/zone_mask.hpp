#pragma once
// Keepout and speed-limit zones in Nav2's costmap-filter format: each zone layer is a filter
// mask (a map_server YAML + image, decoded into OccupancyGrid values exactly as
// nav2_map_server's loadMapFromFile does) with its filter info (nav2_msgs/CostmapFilterInfo:
// type, base, multiplier, as costmap_filter_info_server publishes them). The values mean what
// Nav2's KeepoutFilter and SpeedFilter make of them. See docs/maps.md "Zones".

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "maps/occupancy_map.hpp"

namespace safenav::maps {

/// nav2_msgs/CostmapFilterInfo `type` (filter_values.hpp).
enum class ZoneFilterType : std::uint8_t {
  Keepout = 0,        ///< KEEPOUT_FILTER: mask value 100 = lethal, 1..99 = weighted cost
  SpeedPercent = 1,   ///< SPEED_FILTER_PERCENT: limit = base + multiplier x value [% of top speed]
  SpeedAbsolute = 2,  ///< SPEED_FILTER_ABSOLUTE: limit = base + multiplier x value [m/s]
};

/// "keepout", "speed_percent" or "speed_absolute".
const char* to_string(ZoneFilterType type);

/// The filter info of one mask. KeepoutFilter ignores base and multiplier, as in Nav2.
struct ZoneFilterInfo {
  ZoneFilterType type{ZoneFilterType::Keepout};
  double base{0.0};
  double multiplier{1.0};
};

/// Nav2 costmap cost of a mask value (CostmapFilter::getMaskCost): -1 -> 255 (no information),
/// 0..100 -> round(value x 254 / 100).
int mask_cost(std::int8_t value);
inline constexpr int kNoInformation = 255;
inline constexpr int kLethalCost = 254;

/// One filter mask: the OccupancyGrid (-1 unknown, 0..100) nav2_map_server would publish, with
/// its filter info. Masks may have any resolution and extent; Nav2's filters ignore the origin's
/// yaw, so a mask with a non-zero yaw is refused rather than placed differently.
class ZoneMask {
 public:
  /// Loads a mask's map_server YAML and image. Throws std::runtime_error naming the file.
  static ZoneMask load(const std::filesystem::path& yaml, ZoneFilterInfo info);
  /// Same from memory; `image_bytes` stands for the file the YAML's `image:` names.
  static ZoneMask parse(std::string_view yaml_text, std::span<const std::uint8_t> image_bytes,
                        ZoneFilterInfo info, const std::filesystem::path& source = "<memory>",
                        int max_side = kMaxMapSide);

  const ZoneFilterInfo& info() const { return info_; }
  const GridFrame& frame() const { return frame_; }
  const MapMetadata& metadata() const { return metadata_; }
  const std::filesystem::path& source() const { return source_; }
  /// OccupancyGrid values, row-major, row 0 = bottom (as nav_msgs/OccupancyGrid).
  std::span<const std::int8_t> values() const { return values_; }
  /// Value of the mask cell holding map-frame (x, y) [m]; false if outside the mask.
  bool value_at(double x, double y, std::int8_t* value) const;

 private:
  ZoneFilterInfo info_;
  GridFrame frame_;
  MapMetadata metadata_;
  std::filesystem::path source_;
  std::vector<std::int8_t> values_;
};

/// A mask's values as a PNG that nav2_map_server reads back the same in `mode: raw` (grey =
/// value, 255 = unknown; top row = largest y), e.g. for drawing it in the web UI.
std::vector<std::uint8_t> encode_mask_png(const ZoneMask& mask);

/// The zones of a map: any number of keepout and speed masks. Immutable; thread safe.
class ZoneSet {
 public:
  ZoneSet() = default;
  explicit ZoneSet(std::vector<ZoneMask> masks, std::filesystem::path source = {});

  /// Loads a zones file (docs/maps.md "Zones"):
  ///   filters:
  ///     - {type: 0, base: 0.0, multiplier: 1.0, yaml_filename: keepout_mask.yaml}
  /// Mask paths are relative to the zones file. All or nothing: throws std::runtime_error
  /// naming the file and problem, and nothing is loaded.
  static ZoneSet load(const std::filesystem::path& zones_yaml);

  bool empty() const { return masks_.empty(); }
  std::span<const ZoneMask> masks() const { return masks_; }
  const std::filesystem::path& source() const { return source_; }
  bool has_keepout() const;

  /// Nav2 KeepoutFilter at map-frame (x, y): the highest cost of the keepout masks there
  /// (0..254), or kNoInformation if none has information there.
  int keepout_cost(double x, double y) const;
  /// True where keepout makes a cell lethal (cost 254, mask value 100).
  bool is_keepout(double x, double y) const { return keepout_cost(x, y) == kLethalCost; }

  /// Nav2 SpeedFilter at map-frame (x, y) for a robot whose top speed is `max_speed` [m/s]:
  /// the lowest limit of the speed masks there [m/s]; +inf where none limits (value 0, outside
  /// every mask, or a limit Nav2 discards: < 0, > 100 %, or exactly 0, Nav2's "no limit"
  /// value); NaN where a mask cell is unknown (Nav2 keeps the previous limit there).
  double speed_limit(double x, double y, double max_speed) const;

 private:
  std::vector<ZoneMask> masks_;
  std::filesystem::path source_;
};

}  // namespace safenav::maps
