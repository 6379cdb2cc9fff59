// The recording library's pure parts (CRC-32, base64, the Foxglove encoding) and the
// Recorder's queue contract (bounded, drops counted, a push never waits for the disk).
// The MCAP files themselves are checked by an independent reader: mcap_read.test.mjs.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <vector>

#include "maps/clearance_map.hpp"
#include "maps/occupancy_map.hpp"

#include "server/recording/crc32.hpp"
#include "server/recording/foxglove_encode.hpp"
#include "server/recording/foxglove_schemas.hpp"
#include "server/recording/mcap_reader.hpp"
#include "server/recording/mcap_writer.hpp"
#include "server/recording/recorder.hpp"

using namespace safenav;
using nlohmann::json;

TEST(Crc32, MatchesTheStandardCheckValue) {
  EXPECT_EQ(recording::crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(recording::crc32("", 0), 0u);
  // Incremental == one shot.
  auto s = recording::crc32_update(recording::kCrc32Init, "1234", 4);
  s = recording::crc32_update(s, "56789", 5);
  EXPECT_EQ(recording::crc32_final(s), 0xCBF43926u);
}

TEST(Base64, Rfc4648Vectors) {
  EXPECT_EQ(recording::base64("", 0), "");
  EXPECT_EQ(recording::base64("f", 1), "Zg==");
  EXPECT_EQ(recording::base64("fo", 2), "Zm8=");
  EXPECT_EQ(recording::base64("foo", 3), "Zm9v");
  EXPECT_EQ(recording::base64("foobar", 6), "Zm9vYmFy");
  const unsigned char neg[] = {0xFF, 0x00, 0x9C};  // int8 -1, 0, 100 -> bytes
  EXPECT_EQ(recording::base64(neg, 3), "/wCc");
}

TEST(Schemas, EveryTopicHasATitledJsonSchema) {
  for (const auto& t : recording::topics()) {
    const json s = json::parse(recording::schema_of(t.topic));
    EXPECT_EQ(s.at("title"), t.schema_name) << t.name;
    EXPECT_EQ(s.at("type"), "object");
    EXPECT_FALSE(s.at("required").empty());
  }
  EXPECT_EQ(recording::spec_of(recording::Topic::Scan).name, std::string("/scan"));
}

server::TelemetryFrame frame() {
  server::TelemetryFrame f;
  f.seq = 7;
  f.t = 1.5;
  f.pose = {2.0, 1.0, M_PI / 2};
  f.laser_pose = {2.0, 1.3, M_PI / 2};  // 0.3 m ahead of base_link along its heading (+y)
  f.scan_seq = 3;
  f.scan_angle_min = -1.0;
  f.scan_angle_increment = 0.5;
  f.beam_count = 5;
  f.ranges[0] = 1.0f;
  f.ranges[1] = INFINITY;
  f.obstacle_count = 1;
  f.obstacles[0] = {4.0, 1.0, 0.1, 0.0, 0.0};
  f.robot_radius = 0.3;
  f.z_safe = 0.2;
  f.min_clearance = INFINITY;
  return f;
}

TEST(Encode, TimeStampsAreEpochPlusFrameTime) {
  EXPECT_EQ(recording::frame_time_ns(1000, 1.5), 1000 + 1'500'000'000ull);
  const json m = recording::robot_pose_message(frame(), 3'000'000'001ull);
  EXPECT_EQ(m["timestamp"]["sec"], 3);
  EXPECT_EQ(m["timestamp"]["nsec"], 1);
  EXPECT_NEAR(m["pose"]["orientation"]["z"].get<double>(), std::sin(M_PI / 4), 1e-12);
}

TEST(Encode, ScanIsInTheLaserFrameAndTfHasTheMounting) {
  const auto f = frame();
  const json scan = recording::scan_message(f, 0);
  EXPECT_EQ(scan["frame_id"], "laser");
  EXPECT_DOUBLE_EQ(scan["end_angle"].get<double>(), 1.0);  // -1 + 4 * 0.5
  EXPECT_EQ(scan["ranges"].size(), 5u);
  EXPECT_EQ(scan["ranges"][1], 0.0);  // no return
  const json tf = recording::tf_message(f, 0);
  ASSERT_EQ(tf["transforms"].size(), 3u);
  EXPECT_EQ(tf["transforms"][0]["parent_frame_id"], "map");
  EXPECT_EQ(tf["transforms"][0]["child_frame_id"], "odom");
  EXPECT_EQ(tf["transforms"][2]["child_frame_id"], "laser");
  EXPECT_NEAR(tf["transforms"][2]["translation"]["x"].get<double>(), 0.3, 1e-12);
  EXPECT_NEAR(tf["transforms"][2]["translation"]["y"].get<double>(), 0.0, 1e-12);
}

TEST(Encode, SceneDrawsTheBarrierCircleAtRPlusRhoPlusZsafe) {
  const json scene = recording::scene_message(frame(), 0);
  const json& obstacles = scene["entities"][1];
  EXPECT_EQ(obstacles["id"], "obstacles");
  ASSERT_EQ(obstacles["cylinders"].size(), 1u);
  const json& p = obstacles["lines"][0]["points"][0];              // angle 0: (cx + r, cy)
  EXPECT_NEAR(p["x"].get<double>(), 4.0 + 0.1 + 0.3 + 0.2, 1e-4);  // drawn to 0.1 mm
  const json c = recording::controller_message(frame(), 0);
  EXPECT_TRUE(c["clearance"].is_null());  // +inf: no obstacle row in range
}

TEST(Encode, EachPersonTrackIsItsOwnEntityWithItsVelocityArrow) {
  auto f = frame();
  f.track_count = 2;
  f.tracks[0] = {7, 3.0, 2.0, 0.0, -0.6};  // walking in -y at 0.6 m/s
  f.tracks[1] = {9, 5.0, 1.0, 0.0, 0.0};   // standing
  const json scene = recording::scene_message(f, 0);
  ASSERT_EQ(scene["entities"].size(), 5u);  // route, obstacles, robot, 2 people
  const json& walker = scene["entities"][3];
  EXPECT_EQ(walker["id"], "person/7");
  EXPECT_EQ(walker["frame_id"], "map");
  EXPECT_EQ(walker["lifetime"]["nsec"], 500000000);  // an ended track disappears
  EXPECT_EQ(walker["metadata"][0]["value"], "7");
  ASSERT_EQ(walker["cylinders"].size(), 1u);
  EXPECT_DOUBLE_EQ(walker["cylinders"][0]["pose"]["position"]["x"].get<double>(), 3.0);
  ASSERT_EQ(walker["arrows"].size(), 1u);
  EXPECT_DOUBLE_EQ(walker["arrows"][0]["shaft_length"].get<double>(), 0.6);
  // Heading -pi/2: quaternion z = sin(-pi/4).
  EXPECT_NEAR(walker["arrows"][0]["pose"]["orientation"]["z"].get<double>(), -std::sqrt(0.5), 1e-9);
  const json& stander = scene["entities"][4];
  EXPECT_EQ(stander["id"], "person/9");
  EXPECT_TRUE(stander["arrows"].empty());
  EXPECT_EQ(recording::scene_message(frame(), 0)["entities"].size(), 3u);  // no tracks, no people
}

TEST(Encode, ClearanceGridIsTheDistanceToTheNearestBlockingCell) {
  // A 20 x 10 map at 0.1 m with one occupied column at col 4: a cell's clearance is its
  // distance to that column or to the map's edge, whichever is nearer (counted here).
  std::vector<maps::CellState> cells(20 * 10, maps::CellState::Free);
  for (int row = 0; row < 10; ++row)
    cells[static_cast<std::size_t>(row * 20 + 4)] = maps::CellState::Occupied;
  const maps::OccupancyMap map =
      maps::OccupancyMap::from_cells(cells, 20, 10, 0.1, Pose2{-1.0, 2.0, 0.0});
  const json g = recording::clearance_grid_message(maps::ClearanceMap(map), 0);
  EXPECT_EQ(g["column_count"], 20);
  EXPECT_EQ(g["cell_stride"], 4);
  EXPECT_EQ(g["row_stride"], 80);
  EXPECT_EQ(g["fields"][0]["name"], "clearance");
  EXPECT_EQ(g["fields"][0]["type"], 7);  // FLOAT32
  EXPECT_DOUBLE_EQ(g["pose"]["position"]["x"].get<double>(), -1.0);
  const std::string b64 = g["data"].get<std::string>();
  // Decode base64 (RFC 4648) independently of the encoder's own function.
  std::string bytes;
  int bits = 0, acc = 0;
  const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  for (const char c : b64) {
    if (c == '=') break;
    acc = (acc << 6) | static_cast<int>(alphabet.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bytes.push_back(static_cast<char>((acc >> bits) & 0xFF));
    }
  }
  ASSERT_EQ(bytes.size(), 20u * 10u * 4u);
  for (int row = 0; row < 10; ++row) {
    for (int col = 0; col < 20; ++col) {
      float v = 0;
      std::memcpy(&v, bytes.data() + (row * 20 + col) * 4, 4);
      // From the cell's centre to the nearest blocking cell's edge; beyond the map edge
      // counts as blocking (maps::ClearanceMap).
      const int cells_away = std::min({std::abs(col - 4), col + 1, 20 - col, row + 1, 10 - row});
      const double expected = (cells_away - 0.5) * 0.1;
      if (col == 4) {
        EXPECT_EQ(v, 0.0f);
      } else {
        EXPECT_NEAR(v, expected, 1e-5) << "cell " << col << "," << row;
      }
    }
  }
}

TEST(Recorder, FullQueueDropsAndCountsWithoutWaiting) {
  const auto dir = std::filesystem::temp_directory_path() / "safenav_recorder_test";
  std::filesystem::create_directories(dir);
  recording::RecorderConfig cfg;
  cfg.file = dir / "drops.mcap";
  cfg.queue_capacity = 4;
  recording::Recorder rec(cfg);
  const auto f = frame();
  const auto t0 = std::chrono::steady_clock::now();
  int refused = 0;
  for (int i = 0; i < 2000; ++i) refused += rec.record_frame(f, 1000u + i) ? 0 : 1;
  const double per_push_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() /
      2000;
  rec.stop();
  const auto st = rec.stats();
  EXPECT_GT(refused, 0);
  EXPECT_EQ(st.dropped, static_cast<std::uint64_t>(refused));
  EXPECT_EQ(st.accepted + st.dropped, 2000u);
  EXPECT_LT(per_push_us, 200.0);  // a copy and a push, never a write
  EXPECT_GT(std::filesystem::file_size(cfg.file), 8u);
  EXPECT_FALSE(rec.record_frame(f, 1));  // after stop
}

// The writer's output through the replay reader: what went in comes out, in order, also from
// a file cut inside its last chunk (only whole chunks come back).
TEST(McapReader, ReadsTheWritersFilesAndStopsCleanlyAtACut) {
  const auto dir = std::filesystem::temp_directory_path() / "safenav_recorder_test";
  std::filesystem::create_directories(dir);
  for (const auto compression : {recording::Compression::None, recording::Compression::Zstd}) {
    const auto file = dir / "roundtrip.mcap";
    recording::McapWriterOptions options;
    options.compression = compression;
    options.chunk_size = 4096;  // several chunks
    {
      recording::McapWriter w;
      w.open(file, options);
      const auto schema = w.add_schema("s", "jsonschema", "{}");
      const auto a = w.add_channel(schema, "/a", "json");
      const auto b = w.add_channel(schema, "/b", "json");
      for (std::uint32_t i = 0; i < 500; ++i) {
        w.write_message(i % 3 == 0 ? b : a, i, 1000 + i, 1000 + i,
                        "{\"i\":" + std::to_string(i) + "}");
      }
      w.close();
      EXPECT_GT(w.stats().chunks, 3u);
    }
    {
      recording::McapReader r(file);
      recording::McapMessage m;
      std::uint32_t n = 0;
      while (r.next(&m)) {
        EXPECT_EQ(m.sequence, n);
        EXPECT_EQ(m.log_time, 1000u + n);
        EXPECT_EQ(m.data, "{\"i\":" + std::to_string(n) + "}");
        EXPECT_EQ(m.channel_id, n % 3 == 0 ? 2 : 1);
        ++n;
      }
      EXPECT_EQ(n, 500u);
      EXPECT_TRUE(r.reached_data_end());
      EXPECT_EQ(r.error(), "");
      EXPECT_EQ(r.channels().at(2).topic, "/b");
      EXPECT_EQ(r.schemas().at(1).encoding, "jsonschema");
    }
    const auto size = std::filesystem::file_size(file);
    std::filesystem::resize_file(file, size / 2);
    recording::McapReader cut(file);
    recording::McapMessage m;
    std::uint32_t n = 0;
    while (cut.next(&m)) EXPECT_EQ(m.sequence, n++);
    EXPECT_GT(n, 0u);
    EXPECT_LT(n, 500u);
    EXPECT_FALSE(cut.reached_data_end());
  }
}

// foxglove/mcap's conformance case TenMessages, variant ch-chx-mx-rch-rsh-st-sum (chunked,
// message and chunk indexes, schemas and channels repeated in the summary, statistics, summary
// offsets): the same content written by our writer must give the byte layout the case records,
// offsets and both CRCs included (tests/conformance/data/TenMessages/...-sum.json, whose .mcap
// files are Git LFS objects; the expected values are copied from its JSON).
TEST(McapWriter, MatchesTheConformanceCaseTenMessages) {
  const auto file = std::filesystem::temp_directory_path() / "safenav_conformance_ten.mcap";
  recording::McapWriterOptions options;
  options.compression = recording::Compression::None;
  options.library = "";
  recording::McapWriter w;
  w.open(file, options);
  const auto schema = w.add_schema("Example", "c", std::string("\x04\x05\x06", 3));
  const auto channel = w.add_channel(schema, "example", "a", {{"foo", "bar"}});
  const std::uint64_t times[] = {0, 2, 1, 3, 3, 5, 4, 7, 8, 9};
  for (std::uint32_t i = 0; i < 10; ++i) {
    w.write_message(channel, i, times[i], times[i], std::string("\x01\x02\x03", 3));
  }
  w.close();

  std::ifstream in(file, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto u64 = [&](std::size_t at) {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i)
      v |= std::uint64_t{static_cast<unsigned char>(bytes[at + i])} << (8 * i);
    return v;
  };
  auto u32 = [&](std::size_t at) { return static_cast<std::uint32_t>(u64(at) & 0xFFFFFFFFu); };
  ASSERT_GT(bytes.size(), 8u + 29u);
  // Footer: opcode, length 20, summary_start, summary_offset_start, summary_crc; then magic.
  const std::size_t footer = bytes.size() - 8 - 29;
  EXPECT_EQ(static_cast<unsigned char>(bytes[footer]), 0x02);
  EXPECT_EQ(u64(footer + 9), 683u);          // summary_start
  EXPECT_EQ(u64(footer + 17), 912u);         // summary_offset_start
  EXPECT_EQ(u32(footer + 25), 2261599816u);  // summary_crc
  // Data End just before the summary: data_section_crc.
  const std::size_t data_end = 683 - 13;
  EXPECT_EQ(static_cast<unsigned char>(bytes[data_end]), 0x0F);
  EXPECT_EQ(u32(data_end + 9), 2749581515u);
  // The chunk at 25, 470 bytes, its message index at 495 (175 bytes).
  EXPECT_EQ(static_cast<unsigned char>(bytes[25]), 0x06);
  EXPECT_EQ(u64(26) + 9, 470u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[495]), 0x07);
  EXPECT_EQ(u64(496) + 9, 175u);
}
