#pragma once
// Test helpers for tests/maps: an independent P5 reader, a tiny map_server YAML reader, temp
// folders, synthetic maps and the list of the repository's test maps.

#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "maps/occupancy_map.hpp"

namespace safenav::maps::test {

/// Pixels of an image as (mean of colour channels, alpha ignored), top row first.
struct GreyImage {
  int width{0};
  int height{0};
  double full_scale{255.0};
  std::vector<double> mean;  ///< per pixel, row-major, top row first
};

/// Reads a binary PGM (P5, maxval <= 255) by hand: header tokens with # comments.
GreyImage read_p5(const std::filesystem::path& path);
/// Reads any image: P5 by hand, other formats through OpenCV (channels averaged here).
GreyImage read_image_mean(const std::filesystem::path& path);

/// "key: value" lines of a flat map_server YAML (origin kept as its "[x, y, yaw]" text).
std::map<std::string, std::string> read_flat_yaml(const std::filesystem::path& path);
/// The three numbers of an "[x, y, yaw]" text.
std::vector<double> parse_list(const std::string& text);

/// The repository's real maps: maps/default/depot.yaml (the bundled depot) and every YAML one
/// folder below tests/data/maps (tests/data/maps/SOURCES.md), sorted.
std::vector<std::filesystem::path> test_map_yamls();

/// A map of tests/data/maps by its path there, e.g.
/// "willow_garage_2010/willow-2010-02-18-0.10.yaml".
std::filesystem::path test_map(const std::string& relative);

/// How many maps test_map_yamls() must find (a missing folder must fail, not shrink the tests).
inline constexpr std::size_t kTestMapCount = 7;

/// A fresh empty folder under the system temp dir, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path write(const std::string& name, const std::string& bytes) const;
  std::filesystem::path write(const std::string& name,
                              const std::vector<std::uint8_t>& bytes) const;

 private:
  std::filesystem::path path_;
};

/// Bytes of a P5 PGM with the given pixels (top row first).
std::vector<std::uint8_t> make_pgm(int width, int height, const std::vector<std::uint8_t>& px,
                                   int maxval = 255);

/// A map YAML text with the usual keys.
std::string make_yaml(const std::string& image, double resolution = 0.05,
                      const std::string& origin = "[0.0, 0.0, 0.0]", int negate = 0,
                      double occupied_thresh = 0.65, double free_thresh = 0.196,
                      const std::string& extra = "");

/// Random map of free cells with `blocks` random rectangles of occupied/unknown cells.
OccupancyMap random_map(std::mt19937& rng, int width, int height, double resolution, Pose2 origin,
                        int blocks);

}  // namespace safenav::maps::test
