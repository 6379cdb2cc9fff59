#pragma once
// Internal to safenav_maps: reading a map_server YAML and its image, shared by the occupancy
// map loader (map_loader.cpp) and the zone mask loader (zone_mask.cpp), so that both check
// keys, sizes and pixel formats alike and fail with the same clear messages.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "maps/occupancy_map.hpp"

namespace safenav::maps::map_file {

inline constexpr std::uintmax_t kMaxYamlBytes = 1u << 20;   // 1 MiB: a map YAML is ~200 bytes
inline constexpr std::uintmax_t kMaxImageBytes = 1u << 30;  // 1 GiB: 20000^2 x RGBA uncompressed

/// Throws std::runtime_error("map '<file>': <problem>").
[[noreturn]] void fail(const std::filesystem::path& file, const std::string& problem);

/// The map_server keys of a YAML text (image, resolution, origin, negate, thresholds, mode),
/// validated; `image` as written (not yet resolved). Throws via fail().
MapMetadata parse_yaml(std::string_view text, const std::filesystem::path& file);

/// A decoded image: 8 or 16 bits per channel, 1 to 4 channels (OpenCV order: B, G, R, A).
struct DecodedImage {
  cv::Mat pixels;
  double full_scale{255.0};  ///< the value of white (255, 65535 or a PNM's maxval)
};

/// Decodes image bytes (PNG, PGM, ...), refusing empty, corrupt, oversized (either side >
/// max_side, checked from the header before decoding) or non 8/16-bit images.
DecodedImage decode_image(std::span<const std::uint8_t> bytes, const std::filesystem::path& image,
                          int max_side);

/// True for a grey+alpha or colour+alpha image.
inline bool has_alpha(const cv::Mat& img) { return img.channels() == 2 || img.channels() == 4; }

/// One channel value of pixel (r, c) as a number in [0, full_scale].
inline double channel(const cv::Mat& img, int r, int c, int k) {
  const int n = img.channels();
  return img.depth() == CV_8U ? img.ptr<std::uint8_t>(r)[c * n + k]
                              : img.ptr<std::uint16_t>(r)[c * n + k];
}

/// Reads a whole file of at most `cap` bytes; `what` names it in errors ("map YAML").
std::vector<std::uint8_t> read_file(const std::filesystem::path& path, std::uintmax_t cap,
                                    const char* what);

}  // namespace safenav::maps::map_file
