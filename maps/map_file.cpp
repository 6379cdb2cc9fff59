// map_server YAML and image reading shared by the map and zone mask loaders (map_file.hpp).

#include "maps/map_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

namespace safenav::maps::map_file {

[[noreturn]] void fail(const std::filesystem::path& file, const std::string& problem) {
  throw std::runtime_error("map '" + file.string() + "': " + problem);
}

namespace {

std::string describe(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "null";
}

YAML::Node required(const YAML::Node& root, const char* key, const std::filesystem::path& file) {
  YAML::Node node = root[key];
  if (!node.IsDefined() || node.IsNull()) fail(file, std::string("key '") + key + "' is missing");
  return node;
}

double finite_number(const YAML::Node& node, const std::string& what,
                     const std::filesystem::path& file) {
  double value = 0.0;
  if (!node.IsScalar() || !YAML::convert<double>::decode(node, value)) {
    fail(file, what + " = " + describe(node) + " is not a number");
  }
  if (!std::isfinite(value))
    fail(file, what + " = " + node.Scalar() + " is invalid: must be finite");
  return value;
}

double probability(const YAML::Node& root, const char* key, const std::filesystem::path& file) {
  const double p = finite_number(required(root, key, file), key, file);
  if (p < 0.0 || p > 1.0) {
    std::ostringstream msg;
    msg << key << " = " << p << " is invalid: must be in [0, 1]";
    fail(file, msg.str());
  }
  return p;
}

bool negate_flag(const YAML::Node& root, const std::filesystem::path& file) {
  const YAML::Node node = required(root, "negate", file);
  // map_server reads an int; nav2 also accepts a bool. Anything else is a mistake.
  int as_int = 0;
  bool as_bool = false;
  if (node.IsScalar() && YAML::convert<int>::decode(node, as_int) && (as_int == 0 || as_int == 1)) {
    return as_int == 1;
  }
  if (node.IsScalar() && YAML::convert<bool>::decode(node, as_bool)) return as_bool;
  fail(file, "negate = " + describe(node) + " is invalid: must be 0, 1, true or false");
}

MapMode map_mode(const YAML::Node& root, const std::filesystem::path& file) {
  const YAML::Node node = root["mode"];
  if (!node.IsDefined() || node.IsNull()) return MapMode::Trinary;
  const std::string mode = node.IsScalar() ? node.Scalar() : std::string();
  if (mode == "trinary") return MapMode::Trinary;
  if (mode == "scale") return MapMode::Scale;
  if (mode == "raw") return MapMode::Raw;
  fail(file, "mode = " + describe(node) + " is invalid: must be trinary, scale or raw");
}

std::uint32_t big_endian_u32(std::span<const std::uint8_t> b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
         (std::uint32_t{b[at + 2]} << 8) | std::uint32_t{b[at + 3]};
}

struct PnmHeader {
  std::uint64_t width{0}, height{0}, maxval{0};
};

/// Reads a binary/ASCII PNM header (P1..P6), skipping comments. Nothing if it is not one.
std::optional<PnmHeader> pnm_header(std::span<const std::uint8_t> b) {
  if (b.size() < 3 || b[0] != 'P' || b[1] < '1' || b[1] > '6') return std::nullopt;
  const bool bitmap = b[1] == '1' || b[1] == '4';
  std::size_t i = 2;
  std::uint64_t values[3] = {0, 0, 1};
  for (int k = 0; k < (bitmap ? 2 : 3); ++k) {
    while (i < b.size()) {
      if (b[i] == '#') {
        while (i < b.size() && b[i] != '\n' && b[i] != '\r') ++i;
      } else if (std::isspace(b[i])) {
        ++i;
      } else {
        break;
      }
    }
    if (i >= b.size() || !std::isdigit(b[i])) return std::nullopt;
    std::uint64_t v = 0;
    while (i < b.size() && std::isdigit(b[i])) {
      v = v * 10 + static_cast<std::uint64_t>(b[i] - '0');
      if (v > (1ull << 40)) return std::nullopt;
      ++i;
    }
    values[k] = v;
  }
  return PnmHeader{values[0], values[1], values[2]};
}

/// Width and height from a PNG or PNM header, checked before decoding so that a tiny file
/// declaring a huge image cannot make the decoder allocate gigabytes.
void check_declared_size(std::span<const std::uint8_t> bytes, const std::filesystem::path& image,
                         int max_side) {
  std::uint64_t w = 0, h = 0;
  static constexpr std::uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() >= 24 && std::equal(kPng, kPng + 8, bytes.begin())) {
    w = big_endian_u32(bytes, 16);
    h = big_endian_u32(bytes, 20);
  } else if (const auto pnm = pnm_header(bytes)) {
    w = pnm->width;
    h = pnm->height;
  } else {
    return;  // other formats: checked after decoding (OpenCV caps them at 2^30 pixels)
  }
  if (w > static_cast<std::uint64_t>(max_side) || h > static_cast<std::uint64_t>(max_side)) {
    fail(image, "image is " + std::to_string(w) + " x " + std::to_string(h) +
                    " pixels: too large, each side must be <= " + std::to_string(max_side));
  }
}

}  // namespace

MapMetadata parse_yaml(std::string_view text, const std::filesystem::path& file) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    fail(file, std::string("not valid YAML: ") + e.what());
  }
  if (!root.IsMap()) fail(file, "not a map_server YAML: the top level must be a mapping of keys");

  MapMetadata meta;
  const YAML::Node image = required(root, "image", file);
  if (!image.IsScalar() || image.Scalar().empty()) {
    fail(file, "image = " + describe(image) + " is invalid: must be a file name");
  }
  meta.image = image.Scalar();

  meta.resolution = finite_number(required(root, "resolution", file), "resolution", file);
  if (meta.resolution <= 0.0) {
    fail(file,
         "resolution = " + std::to_string(meta.resolution) + " m/cell is invalid: must be > 0");
  }

  const YAML::Node origin = required(root, "origin", file);
  if (!origin.IsSequence() || origin.size() != 3) {
    fail(file,
         "origin = " + describe(origin) + " is invalid: must be [x, y, yaw] ([m], [m], [rad])");
  }
  meta.origin.x = finite_number(origin[0], "origin x", file);
  meta.origin.y = finite_number(origin[1], "origin y", file);
  meta.origin.yaw = finite_number(origin[2], "origin yaw", file);

  meta.negate = negate_flag(root, file);
  meta.occupied_thresh = probability(root, "occupied_thresh", file);
  meta.free_thresh = probability(root, "free_thresh", file);
  if (meta.free_thresh > meta.occupied_thresh) {
    std::ostringstream msg;
    msg << "free_thresh = " << meta.free_thresh
        << " is invalid: must be <= occupied_thresh = " << meta.occupied_thresh;
    fail(file, msg.str());
  }
  meta.mode = map_mode(root, file);
  return meta;
}

DecodedImage decode_image(std::span<const std::uint8_t> bytes, const std::filesystem::path& image,
                          int max_side) {
  if (bytes.empty()) fail(image, "image file is empty");
  check_declared_size(bytes, image, max_side);
  cv::Mat img;
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                         const_cast<std::uint8_t*>(bytes.data()));
    img = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    fail(image, std::string("image could not be decoded: ") + e.what());
  }
  if (img.empty()) fail(image, "image could not be decoded (corrupt or unsupported format)");
  if (img.depth() != CV_8U && img.depth() != CV_16U) {
    fail(image, "image has an unsupported pixel depth: must be 8 or 16 bits per channel");
  }
  if (img.cols > max_side || img.rows > max_side) {
    fail(image, "image is " + std::to_string(img.cols) + " x " + std::to_string(img.rows) +
                    " pixels: too large, each side must be <= " + std::to_string(max_side));
  }
  // PNM maxval other than 255/65535: OpenCV returns the stored values unscaled, so scale here.
  double full_scale = img.depth() == CV_8U ? 255.0 : 65535.0;
  if (const auto pnm = pnm_header(bytes); pnm && pnm->maxval > 1 && pnm->maxval < 65536) {
    full_scale = static_cast<double>(pnm->maxval);
  }
  return {img, full_scale};
}

std::vector<std::uint8_t> read_file(const std::filesystem::path& path, std::uintmax_t cap,
                                    const char* what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    fail(path, std::string(what) + " file does not exist or is not a regular file");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) fail(path, std::string("cannot read the ") + what + " file: " + ec.message());
  if (size > cap) {
    fail(path, std::string(what) + " file is " + std::to_string(size) +
                   " bytes: too large, must be <= " + std::to_string(cap));
  }
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) fail(path, std::string("cannot read the ") + what + " file");
  return bytes;
}

}  // namespace safenav::maps::map_file
