// OccupancyMap loading: every test map (tests/data/maps, maps/default) against an independent
// classification, map_server pitfalls (grey 205, colour averaging, alpha, negate, row order, modes)
// and geometry.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <opencv2/imgcodecs.hpp>

#include "maps/default_map.hpp"
#include "maps/occupancy_map.hpp"
#include "test_support.hpp"

namespace safenav::maps {
namespace {

using test::TempDir;

CellState expected_class(double mean, double full, bool negate, double occ_th, double free_th) {
  // map_server: p = (255 - mean) / 255 (mean / 255 when negated).
  const double p = negate ? mean / full : (full - mean) / full;
  return p > occ_th ? CellState::Occupied : p < free_th ? CellState::Free : CellState::Unknown;
}

TEST(OccupancyMapShared, EveryMapMatchesAnIndependentClassification) {
  const auto yamls = test::test_map_yamls();
  ASSERT_EQ(yamls.size(), test::kTestMapCount) << "test maps missing under tests/data/maps";
  for (const auto& yaml : yamls) {
    SCOPED_TRACE(yaml.string());
    const auto keys = test::read_flat_yaml(yaml);
    const auto origin = test::parse_list(keys.at("origin"));
    const test::GreyImage img = test::read_image_mean(yaml.parent_path() / keys.at("image"));
    const double occ_th = std::stod(keys.at("occupied_thresh"));
    const double free_th = std::stod(keys.at("free_thresh"));
    const bool negate = std::stoi(keys.at("negate")) != 0;

    const OccupancyMap map = OccupancyMap::load(yaml);
    EXPECT_EQ(map.width(), img.width);
    EXPECT_EQ(map.height(), img.height);
    EXPECT_DOUBLE_EQ(map.resolution(), std::stod(keys.at("resolution")));
    ASSERT_EQ(origin.size(), 3u);
    EXPECT_DOUBLE_EQ(map.origin().x, origin[0]);
    EXPECT_DOUBLE_EQ(map.origin().y, origin[1]);
    EXPECT_DOUBLE_EQ(map.origin().yaw, origin[2]);
    EXPECT_EQ(map.source(), yaml);

    CellCounts expected;
    std::size_t mismatches = 0;
    for (int r = 0; r < img.height; ++r) {
      for (int c = 0; c < img.width; ++c) {
        const double mean = img.mean[static_cast<std::size_t>(r) * img.width + c];
        const CellState want = expected_class(mean, img.full_scale, negate, occ_th, free_th);
        (want == CellState::Free       ? expected.free
         : want == CellState::Occupied ? expected.occupied
                                       : expected.unknown)++;
        // Image row r is grid row height-1-r (image top = largest y).
        if (map.at(c, img.height - 1 - r) != want) ++mismatches;
      }
    }
    EXPECT_EQ(mismatches, 0u);
    const CellCounts got = map.counts();
    EXPECT_EQ(got.free, expected.free);
    EXPECT_EQ(got.occupied, expected.occupied);
    EXPECT_EQ(got.unknown, expected.unknown);
  }
}

// tests/data/maps/SOURCES.md item 1, with the counts it documents as the oracle: depot.pgm holds
// 8,894 pixels of grey 205 and free_thresh 0.25 makes them free; none is unknown.
TEST(OccupancyMapShared, DepotGrey205IsFreeBecauseFreeThreshIs025) {
  const auto yaml = default_map_yaml();  // the depot ships as the bundled map
  const test::GreyImage img = test::read_p5(yaml.parent_path() / "depot.pgm");
  const OccupancyMap map = OccupancyMap::load(yaml);
  std::size_t grey205 = 0, grey205_free = 0;
  for (int r = 0; r < img.height; ++r) {
    for (int c = 0; c < img.width; ++c) {
      if (img.mean[static_cast<std::size_t>(r) * img.width + c] == 205.0) {
        ++grey205;
        grey205_free += map.at(c, img.height - 1 - r) == CellState::Free;
      }
    }
  }
  EXPECT_EQ(grey205, 8894u);
  EXPECT_EQ(grey205_free, grey205);
  EXPECT_EQ(map.counts().unknown, 0u);
}

// tests/data/maps/SOURCES.md item 2: the warehouse shelves (grey 205, free_thresh 0.1) are unknown.
TEST(OccupancyMapShared, WarehouseShelvesAreUnknown) {
  const auto yaml = test::test_map("nav2_warehouse/warehouse.yaml");
  const test::GreyImage img = test::read_p5(yaml.parent_path() / "warehouse.pgm");
  const OccupancyMap map = OccupancyMap::load(yaml);
  std::size_t shelves = 0, unknown = 0;
  for (int r = 0; r < img.height; ++r) {
    for (int c = 0; c < img.width; ++c) {
      if (img.mean[static_cast<std::size_t>(r) * img.width + c] == 205.0) {
        ++shelves;
        unknown += map.at(c, img.height - 1 - r) == CellState::Unknown;
      }
    }
  }
  EXPECT_EQ(shelves, 230801u);  // SOURCES.md value count
  EXPECT_EQ(unknown, shelves);
}

TEST(OccupancyMapShared, BundledDefaultMapLoads) {
  const OccupancyMap map = OccupancyMap::load(default_map_yaml());
  EXPECT_EQ(map.width(), 604);
  EXPECT_EQ(map.height(), 307);
  EXPECT_TRUE(std::filesystem::exists(default_map_yaml().parent_path() / "LICENSE.Apache-2.0.txt"));
}

OccupancyMap load_pgm(const TempDir& dir, int w, int h, const std::vector<std::uint8_t>& px,
                      const std::string& yaml) {
  dir.write("m.pgm", test::make_pgm(w, h, px));
  return OccupancyMap::load(dir.write("m.yaml", yaml));
}

TEST(OccupancyMapPitfalls, Grey205IsUnknownAt0196AndFreeAt025) {
  TempDir dir;
  // p(205) = 50/255 = 0.19607843...: not < 0.196, but < 0.1960785 and < 0.25.
  EXPECT_EQ(load_pgm(dir, 1, 1, {205}, test::make_yaml("m.pgm", 0.05, "[0,0,0]", 0, 0.65, 0.196))
                .at(0, 0),
            CellState::Unknown);
  EXPECT_EQ(
      load_pgm(dir, 1, 1, {205}, test::make_yaml("m.pgm", 0.05, "[0,0,0]", 0, 0.65, 0.1960785))
          .at(0, 0),
      CellState::Free);
  EXPECT_EQ(
      load_pgm(dir, 1, 1, {205}, test::make_yaml("m.pgm", 0.05, "[0,0,0]", 0, 0.65, 0.25)).at(0, 0),
      CellState::Free);
  // Strict comparisons on both sides: p exactly at a threshold is unknown.
  // grey 0 -> p = 1.0; occupied_thresh 1.0 -> not > 1.0 -> unknown.
  EXPECT_EQ(
      load_pgm(dir, 1, 1, {0}, test::make_yaml("m.pgm", 0.05, "[0,0,0]", 0, 1.0, 0.196)).at(0, 0),
      CellState::Unknown);
}

TEST(OccupancyMapPitfalls, RowsAreFlippedAndOriginIsTheLowerLeftCorner) {
  TempDir dir;
  // 3 x 2 image, top row: black, white, white; bottom row: white, white, black.
  const OccupancyMap map = load_pgm(dir, 3, 2, {0, 255, 255, 255, 255, 0},
                                    test::make_yaml("m.pgm", 0.5, "[-1.0, 2.0, 0.0]"));
  EXPECT_EQ(map.at(0, 1), CellState::Occupied);  // image top-left = grid top row
  EXPECT_EQ(map.at(2, 0), CellState::Occupied);  // image bottom-right = grid row 0
  EXPECT_EQ(map.at(0, 0), CellState::Free);
  int col = -1, row = -1;
  ASSERT_TRUE(map.world_to_cell(-0.9, 2.1, &col, &row));
  EXPECT_EQ(col, 0);
  EXPECT_EQ(row, 0);
  ASSERT_TRUE(map.world_to_cell(0.49, 2.99, &col, &row));
  EXPECT_EQ(col, 2);
  EXPECT_EQ(row, 1);
  EXPECT_FALSE(map.world_to_cell(-1.01, 2.1, &col, &row));
  EXPECT_FALSE(map.world_to_cell(0.51, 2.1, &col, &row));
  EXPECT_FALSE(map.world_to_cell(NAN, 2.1, &col, &row));
  EXPECT_FALSE(map.world_to_cell(1e300, 2.1, &col, &row));
  const Point2 c = map.cell_center(2, 1);
  EXPECT_DOUBLE_EQ(c.x, 0.25);
  EXPECT_DOUBLE_EQ(c.y, 2.75);
}

TEST(OccupancyMapPitfalls, OriginYawRotatesTheGrid) {
  TempDir dir;
  const OccupancyMap map =
      load_pgm(dir, 4, 2, std::vector<std::uint8_t>(8, 255),
               test::make_yaml("m.pgm", 1.0, "[10.0, 0.0, 1.5707963267948966]"));
  // Grid +x points along map +y: cell (3, 0) has its centre at (10 - 0.5, 3.5).
  const Point2 c = map.cell_center(3, 0);
  EXPECT_NEAR(c.x, 9.5, 1e-12);
  EXPECT_NEAR(c.y, 3.5, 1e-12);
  int col = -1, row = -1;
  ASSERT_TRUE(map.world_to_cell(9.5, 3.5, &col, &row));
  EXPECT_EQ(col, 3);
  EXPECT_EQ(row, 0);
  EXPECT_FALSE(map.world_to_cell(10.5, 3.5, &col, &row));
}

TEST(OccupancyMapPitfalls, NegateMakesWhiteOccupied) {
  TempDir dir;
  const OccupancyMap map =
      load_pgm(dir, 2, 1, {255, 0}, test::make_yaml("m.pgm", 0.05, "[0,0,0]", 1));
  EXPECT_EQ(map.at(0, 0), CellState::Occupied);
  EXPECT_EQ(map.at(1, 0), CellState::Free);
}

TEST(OccupancyMapPitfalls, NegateAcceptsBooleans) {
  TempDir dir;
  dir.write("m.pgm", test::make_pgm(1, 1, {255}));
  const std::string yaml =
      "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: true\noccupied_thresh: 0.65\n"
      "free_thresh: 0.196\n";
  EXPECT_EQ(OccupancyMap::load(dir.write("m.yaml", yaml)).at(0, 0), CellState::Occupied);
}

TEST(OccupancyMapPitfalls, ColourIsTheMeanOfTheChannelsNotLuma) {
  TempDir dir;
  // Pure green: mean 85 -> p = 0.667 > 0.65, occupied. Luma (0.587 * 255 = 150) would say
  // p = 0.41, unknown; that is what cvtColor-based loaders get wrong.
  cv::Mat rgb(1, 2, CV_8UC3);
  rgb.at<cv::Vec3b>(0, 0) = {0, 255, 0};
  rgb.at<cv::Vec3b>(0, 1) = {255, 255, 255};
  ASSERT_TRUE(cv::imwrite((dir.path() / "m.png").string(), rgb));
  const OccupancyMap map = OccupancyMap::load(dir.write("m.yaml", test::make_yaml("m.png")));
  EXPECT_EQ(map.at(0, 0), CellState::Occupied);
  EXPECT_EQ(map.at(1, 0), CellState::Free);
}

TEST(OccupancyMapPitfalls, AlphaIsIgnored) {
  TempDir dir;
  cv::Mat rgba(1, 2, CV_8UC4);
  rgba.at<cv::Vec4b>(0, 0) = {255, 255, 255, 0};  // white, fully transparent
  rgba.at<cv::Vec4b>(0, 1) = {0, 0, 0, 0};        // black, fully transparent
  ASSERT_TRUE(cv::imwrite((dir.path() / "m.png").string(), rgba));
  const OccupancyMap map = OccupancyMap::load(dir.write("m.yaml", test::make_yaml("m.png")));
  EXPECT_EQ(map.at(0, 0), CellState::Free);
  EXPECT_EQ(map.at(1, 0), CellState::Occupied);
}

TEST(OccupancyMapPitfalls, SixteenBitImagesUseTheirFullScale) {
  TempDir dir;
  cv::Mat grey(1, 3, CV_16UC1);
  grey.at<std::uint16_t>(0, 0) = 65535;  // p = 0 -> free
  grey.at<std::uint16_t>(0, 1) = 0;      // p = 1 -> occupied
  grey.at<std::uint16_t>(0, 2) = 32768;  // p = 0.49999 -> unknown
  ASSERT_TRUE(cv::imwrite((dir.path() / "m.png").string(), grey));
  const OccupancyMap map = OccupancyMap::load(dir.write("m.yaml", test::make_yaml("m.png")));
  EXPECT_EQ(map.at(0, 0), CellState::Free);
  EXPECT_EQ(map.at(1, 0), CellState::Occupied);
  EXPECT_EQ(map.at(2, 0), CellState::Unknown);
}

TEST(OccupancyMapPitfalls, PgmMaxvalBelow255IsScaled) {
  TempDir dir;
  // maxval 100: 100 is white (free), 0 black (occupied), 50 mid (unknown).
  dir.write("m.pgm", test::make_pgm(3, 1, {100, 0, 50}, 100));
  const OccupancyMap map = OccupancyMap::load(dir.write("m.yaml", test::make_yaml("m.pgm")));
  EXPECT_EQ(map.at(0, 0), CellState::Free);
  EXPECT_EQ(map.at(1, 0), CellState::Occupied);
  EXPECT_EQ(map.at(2, 0), CellState::Unknown);
}

TEST(OccupancyMapModes, ScaleGivesGradedOccupancyBetweenTheThresholds) {
  TempDir dir;
  // grey 128: p = 127/255 = 0.498; value = 1 + 98 (p - 0.196) / (0.65 - 0.196) (ROS 1 formula).
  const OccupancyMap map =
      load_pgm(dir, 3, 1, {128, 255, 0},
               test::make_yaml("m.pgm", 0.05, "[0,0,0]", 0, 0.65, 0.196, "mode: scale\n"));
  const double p = 127.0 / 255.0;
  EXPECT_EQ(map.occupancy(0, 0), static_cast<int>(1 + 98 * (p - 0.196) / (0.65 - 0.196)));
  EXPECT_EQ(map.at(0, 0), CellState::Unknown);
  EXPECT_EQ(map.occupancy(1, 0), 0);
  EXPECT_EQ(map.occupancy(2, 0), 100);
  EXPECT_EQ(map.metadata().mode, MapMode::Scale);
}

TEST(OccupancyMapModes, RawUsesThePixelValueAsOccupancy) {
  TempDir dir;
  const OccupancyMap map =
      load_pgm(dir, 4, 1, {0, 50, 100, 200},
               test::make_yaml("m.pgm", 0.05, "[0,0,0]", 0, 0.65, 0.196, "mode: raw\n"));
  EXPECT_EQ(map.occupancy(0, 0), 0);
  EXPECT_EQ(map.occupancy(1, 0), 50);
  EXPECT_EQ(map.occupancy(2, 0), 100);
  EXPECT_EQ(map.occupancy(3, 0), -1);  // > 100: unknown
  EXPECT_EQ(map.at(0, 0), CellState::Free);
  EXPECT_EQ(map.at(1, 0), CellState::Unknown);
  EXPECT_EQ(map.at(2, 0), CellState::Occupied);
  EXPECT_EQ(map.at(3, 0), CellState::Unknown);
}

TEST(OccupancyMapModes, TrinaryOccupancyValuesMatchNavMsgs) {
  TempDir dir;
  const OccupancyMap map = load_pgm(dir, 3, 1, {254, 0, 205}, test::make_yaml("m.pgm"));
  EXPECT_EQ(map.occupancy(0, 0), 0);
  EXPECT_EQ(map.occupancy(1, 0), 100);
  EXPECT_EQ(map.occupancy(2, 0), -1);
}

TEST(OccupancyMapPaths, ImageIsResolvedAgainstTheYamlFolderNotTheWorkingDirectory) {
  TempDir dir;
  dir.write("maps/sub/m.pgm", test::make_pgm(2, 2, {0, 0, 0, 0}));
  const auto yaml = dir.write("maps/m.yaml", test::make_yaml("sub/m.pgm"));
  const OccupancyMap map = OccupancyMap::load(yaml);
  EXPECT_EQ(map.counts().occupied, 4u);
  EXPECT_EQ(map.metadata().image, dir.path() / "maps/sub/m.pgm");
}

TEST(OccupancyMapPaths, AbsoluteImagePathIsUsedAsIs) {
  TempDir dir;
  const auto image = dir.write("elsewhere/m.pgm", test::make_pgm(1, 1, {255}));
  const auto yaml = dir.write("maps/m.yaml", test::make_yaml(image.string()));
  EXPECT_EQ(OccupancyMap::load(yaml).at(0, 0), CellState::Free);
}

TEST(OccupancyMapImage, GreyImageAndPngShowTheTopRowFirst) {
  TempDir dir;
  // Top row: free, occupied; bottom row: unknown, free.
  const OccupancyMap map = load_pgm(dir, 2, 2, {255, 0, 205, 255}, test::make_yaml("m.pgm"));
  const std::vector<std::uint8_t> expected = {254, 0, 205, 254};
  EXPECT_EQ(map.grey_image(), expected);
  const std::vector<std::uint8_t> png = map.encode_png();
  const cv::Mat decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(decoded.type(), CV_8UC1);
  ASSERT_EQ(decoded.rows, 2);
  ASSERT_EQ(decoded.cols, 2);
  EXPECT_EQ(decoded.at<std::uint8_t>(0, 0), 254);
  EXPECT_EQ(decoded.at<std::uint8_t>(0, 1), 0);
  EXPECT_EQ(decoded.at<std::uint8_t>(1, 0), 205);
  EXPECT_EQ(decoded.at<std::uint8_t>(1, 1), 254);
  // Round trip: the PNG loads back as the same map.
  dir.write("back.png", png);
  const OccupancyMap back = OccupancyMap::load(dir.write("back.yaml", test::make_yaml("back.png")));
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) EXPECT_EQ(back.at(c, r), map.at(c, r));
  }
}

TEST(OccupancyMapCells, FromCellsChecksItsArguments) {
  EXPECT_THROW(OccupancyMap::from_cells({CellState::Free}, 2, 1, 0.05), std::invalid_argument);
  try {
    OccupancyMap::from_cells({CellState::Free}, 1, 1, -0.05);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("resolution"));
  }
}

}  // namespace
}  // namespace safenav::maps
