#include "test_support.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

#include "maps/default_map.hpp"

namespace safenav::maps::test {

GreyImage read_p5(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < 2 || bytes[0] != 'P' || bytes[1] != '5') {
    throw std::runtime_error("not P5: " + path.string());
  }
  std::size_t i = 2;
  auto token = [&]() {
    for (;;) {
      while (i < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[i]))) ++i;
      if (i < bytes.size() && bytes[i] == '#') {
        while (i < bytes.size() && bytes[i] != '\n') ++i;
        continue;
      }
      break;
    }
    std::size_t start = i;
    while (i < bytes.size() && std::isdigit(static_cast<unsigned char>(bytes[i]))) ++i;
    return std::stoi(bytes.substr(start, i - start));
  };
  GreyImage img;
  img.width = token();
  img.height = token();
  const int maxval = token();
  if (maxval > 255) throw std::runtime_error("16-bit P5 not supported by the test reader");
  img.full_scale = maxval;
  ++i;  // exactly one whitespace byte after maxval
  const std::size_t n = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
  if (bytes.size() < i + n) throw std::runtime_error("truncated P5: " + path.string());
  img.mean.resize(n);
  for (std::size_t k = 0; k < n; ++k) img.mean[k] = static_cast<unsigned char>(bytes[i + k]);
  return img;
}

GreyImage read_image_mean(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[2] = {0, 0};
  in.read(magic, 2);
  if (magic[0] == 'P' && magic[1] == '5') return read_p5(path);
  const cv::Mat m = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (m.empty() || m.depth() != CV_8U) throw std::runtime_error("cannot read " + path.string());
  GreyImage img;
  img.width = m.cols;
  img.height = m.rows;
  const int ch = m.channels();
  const int colour = ch == 4 ? 3 : ch == 2 ? 1 : ch;
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c) {
      double sum = 0;
      for (int k = 0; k < colour; ++k) sum += m.ptr<std::uint8_t>(r)[c * ch + k];
      img.mean.push_back(sum / colour);
    }
  }
  return img;
}

std::map<std::string, std::string> read_flat_yaml(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::map<std::string, std::string> out;
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos || line[0] == '#') continue;
    auto trim = [](std::string s) {
      s.erase(0, s.find_first_not_of(" \t\r"));
      s.erase(s.find_last_not_of(" \t\r") + 1);
      return s;
    };
    out[trim(line.substr(0, colon))] = trim(line.substr(colon + 1));
  }
  return out;
}

std::vector<double> parse_list(const std::string& text) {
  std::string t = text;
  std::replace_if(
      t.begin(), t.end(), [](char c) { return c == '[' || c == ']' || c == ','; }, ' ');
  std::istringstream in(t);
  std::vector<double> v;
  double x = 0;
  while (in >> x) v.push_back(x);
  return v;
}

std::filesystem::path test_map(const std::string& relative) {
  return std::filesystem::path(SAFENAV_SOURCE_DIR) / "tests/data/maps" / relative;
}

std::vector<std::filesystem::path> test_map_yamls() {
  // The depot is not copied into tests/data: it is the bundled default map.
  std::vector<std::filesystem::path> out{default_map_yaml()};
  const std::filesystem::path root = std::filesystem::path(SAFENAV_SOURCE_DIR) / "tests/data/maps";
  for (const auto& dir : std::filesystem::directory_iterator(root)) {
    if (!dir.is_directory()) continue;
    for (const auto& f : std::filesystem::directory_iterator(dir.path())) {
      if (f.path().extension() == ".yaml") out.push_back(f.path());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

TempDir::TempDir() {
  static std::mt19937_64 rng(std::random_device{}());
  path_ = std::filesystem::temp_directory_path() / ("safenav_maps_test_" + std::to_string(rng()));
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::filesystem::path TempDir::write(const std::string& name, const std::string& bytes) const {
  const auto p = path_ / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

std::filesystem::path TempDir::write(const std::string& name,
                                     const std::vector<std::uint8_t>& bytes) const {
  return write(name, std::string(bytes.begin(), bytes.end()));
}

std::vector<std::uint8_t> make_pgm(int width, int height, const std::vector<std::uint8_t>& px,
                                   int maxval) {
  const std::string header = "P5\n# test image\n" + std::to_string(width) + " " +
                             std::to_string(height) + "\n" + std::to_string(maxval) + "\n";
  std::vector<std::uint8_t> out(header.begin(), header.end());
  out.insert(out.end(), px.begin(), px.end());
  return out;
}

std::string make_yaml(const std::string& image, double resolution, const std::string& origin,
                      int negate, double occupied_thresh, double free_thresh,
                      const std::string& extra) {
  std::ostringstream y;
  y.precision(17);
  y << "image: " << image << "\nresolution: " << resolution << "\norigin: " << origin
    << "\nnegate: " << negate << "\noccupied_thresh: " << occupied_thresh
    << "\nfree_thresh: " << free_thresh << "\n"
    << extra;
  return y.str();
}

OccupancyMap random_map(std::mt19937& rng, int width, int height, double resolution, Pose2 origin,
                        int blocks) {
  std::vector<CellState> cells(static_cast<std::size_t>(width) * static_cast<std::size_t>(height),
                               CellState::Free);
  std::uniform_int_distribution<int> col(0, width - 1), row(0, height - 1), size(1, 6), kind(0, 3);
  for (int b = 0; b < blocks; ++b) {
    const int c0 = col(rng), r0 = row(rng), w = size(rng), h = size(rng);
    const CellState s = kind(rng) == 0 ? CellState::Unknown : CellState::Occupied;
    for (int r = r0; r < std::min(height, r0 + h); ++r) {
      for (int c = c0; c < std::min(width, c0 + w); ++c) {
        cells[static_cast<std::size_t>(r) * static_cast<std::size_t>(width) +
              static_cast<std::size_t>(c)] = s;
      }
    }
  }
  return OccupancyMap::from_cells(std::move(cells), width, height, resolution, origin);
}

}  // namespace safenav::maps::test
