#include "bench/arrival/building_maps.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace safenav::arrival {
namespace {

using maps::CellState;

constexpr double kRes = 0.05;   // [m/cell], as the real maps
constexpr double kWall = 0.15;  // [m] wall thickness

/// splitmix64: small, fast, the same numbers on every platform.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed * 0x9e3779b97f4a7c15ULL + 0x632be59bd9b4e019ULL) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53;
  }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }

 private:
  std::uint64_t s_;
};

struct Rect {
  double x0, y0, x1, y1;
  bool overlaps(const Rect& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
  Rect grown(double d) const { return {x0 - d, y0 - d, x1 + d, y1 + d}; }
};

/// A map being drawn, in metres from the lower-left corner.
class Canvas {
 public:
  Canvas(int width, int height)
      : w_(width), h_(height), cells_(static_cast<std::size_t>(width) * height, CellState::Free) {}
  double width_m() const { return w_ * kRes; }
  double height_m() const { return h_ * kRes; }
  void fill(const Rect& r, CellState state) {
    const int c0 = std::max(0, static_cast<int>(std::floor(r.x0 / kRes)));
    const int c1 = std::min(w_, static_cast<int>(std::ceil(r.x1 / kRes)));
    const int r0 = std::max(0, static_cast<int>(std::floor(r.y0 / kRes)));
    const int r1 = std::min(h_, static_cast<int>(std::ceil(r.y1 / kRes)));
    for (int row = r0; row < r1; ++row) {
      std::fill(cells_.begin() + static_cast<std::ptrdiff_t>(row) * w_ + c0,
                cells_.begin() + static_cast<std::ptrdiff_t>(row) * w_ + c1, state);
    }
  }
  void border() {
    const double W = width_m(), H = height_m();
    fill({0, 0, W, kWall}, CellState::Occupied);
    fill({0, H - kWall, W, H}, CellState::Occupied);
    fill({0, 0, kWall, H}, CellState::Occupied);
    fill({W - kWall, 0, W, H}, CellState::Occupied);
  }
  /// A horizontal wall from x0 to x1 at y (lower face) with openings (centre, width) cut out.
  void hwall(double x0, double x1, double y, const std::vector<std::pair<double, double>>& doors) {
    fill({x0, y, x1, y + kWall}, CellState::Occupied);
    for (const auto& [c, dw] : doors) fill({c - dw / 2, y, c + dw / 2, y + kWall}, CellState::Free);
  }
  void vwall(double y0, double y1, double x, const std::vector<std::pair<double, double>>& doors) {
    fill({x, y0, x + kWall, y1}, CellState::Occupied);
    for (const auto& [c, dw] : doors) fill({x, c - dw / 2, x + kWall, c + dw / 2}, CellState::Free);
  }
  maps::OccupancyMap finish() && {
    return maps::OccupancyMap::from_cells(std::move(cells_), w_, h_, kRes, Pose2{0.0, 0.0, 0.0});
  }

 private:
  int w_, h_;
  std::vector<CellState> cells_;
};

/// Up to `count` boxes inside `room` (shrunk by `inset`), none within `keep` of a keep-out rect.
void furnish(Canvas* canvas, Rng* rng, const Rect& room, int count, double inset,
             const std::vector<Rect>& keep_out, double keep, double unknown_share) {
  for (int k = 0, tries = 0; k < count && tries < 50 * count; ++tries) {
    double bw = rng->uniform(0.6, 1.8), bh = rng->uniform(0.5, 0.9);
    if (rng->chance(0.5)) std::swap(bw, bh);
    const double x0 = rng->uniform(room.x0 + inset, room.x1 - inset - bw);
    const double y0 = rng->uniform(room.y0 + inset, room.y1 - inset - bh);
    if (!(x0 >= room.x0 && y0 >= room.y0)) continue;
    const Rect box{x0, y0, x0 + bw, y0 + bh};
    bool clear = true;
    for (const Rect& r : keep_out) clear = clear && !box.grown(keep).overlaps(r);
    if (!clear) continue;
    canvas->fill(box, rng->chance(unknown_share) ? CellState::Unknown : CellState::Occupied);
    ++k;
  }
}

/// A door of 1.5-2.0 m somewhere in [lo, hi] (0.3 m from either end), as (centre, width).
std::pair<double, double> door_in(Rng* rng, double lo, double hi) {
  const double dw = rng->uniform(1.5, 2.0);
  return {rng->uniform(lo + 0.3 + dw / 2, std::max(lo + 0.3 + dw / 2, hi - 0.3 - dw / 2)), dw};
}

}  // namespace

const char* to_string(Family family) {
  switch (family) {
    case Family::Office:
      return "office";
    case Family::Hall:
      return "hall";
    case Family::Floor:
      return "floor";
  }
  return "?";
}

BuildingMap office_map(unsigned seed) {
  Rng rng(0x0FF1CE00ULL + seed);
  Canvas canvas(960, 640);  // 48 m x 32 m
  const double W = canvas.width_m(), H = canvas.height_m();
  canvas.border();
  const double cy0 = 14.8, cy1 = 17.2;        // the corridor
  const double mid_lo = 7.35, mid_hi = 24.5;  // partitions between front and back rooms
  canvas.hwall(0, W, cy0 - kWall, {});
  canvas.hwall(0, W, cy1, {});
  canvas.hwall(0, W, mid_lo, {});
  canvas.hwall(0, W, mid_hi, {});
  std::vector<Rect> doors;
  for (int side = 0; side < 2; ++side) {
    double x = kWall;
    while (x < W - kWall - 1.0) {
      double x1 = std::min(W - kWall, x + rng.uniform(5.0, 8.0));
      if (W - kWall - x1 < 4.0) x1 = W - kWall;  // no sliver room at the end
      // Partition walls between neighbouring rooms (front and back).
      if (x1 < W - kWall) {
        if (side == 0)
          canvas.vwall(cy1, H, x1, {});
        else
          canvas.vwall(0, cy0, x1, {});
      }
      const auto front = door_in(&rng, x, x1);
      const auto back = door_in(&rng, x, x1);
      const double front_y = side == 0 ? cy1 : cy0 - kWall;
      const double back_y = side == 0 ? mid_hi : mid_lo;
      canvas.fill({front.first - front.second / 2, front_y, front.first + front.second / 2,
                   front_y + kWall},
                  CellState::Free);
      canvas.fill(
          {back.first - back.second / 2, back_y, back.first + back.second / 2, back_y + kWall},
          CellState::Free);
      doors.push_back({front.first - front.second / 2, front_y - 0.1,
                       front.first + front.second / 2, front_y + kWall + 0.1});
      doors.push_back({back.first - back.second / 2, back_y - 0.1, back.first + back.second / 2,
                       back_y + kWall + 0.1});
      x = x1 + kWall;
    }
  }
  // Rooms: front and back on each side, between partitions; furniture keeps 1.2 m off doors.
  const Rect bands[] = {{0, cy1 + kWall, W, mid_hi},
                        {0, mid_hi + kWall, W, H - kWall},
                        {kWall, kWall, W, mid_lo},
                        {0, mid_lo + kWall, W, cy0 - kWall}};
  for (const Rect& band : bands) {
    for (double x = kWall; x < W - 2.0; x += 6.0) {
      const Rect room{x, band.y0, std::min(W - kWall, x + 6.0), band.y1};
      furnish(&canvas, &rng, room, 2 + static_cast<int>(rng.uniform(0, 3)), 0.2, doors, 1.2, 0.0);
    }
  }
  return {"office-s" + std::to_string(seed), Family::Office, std::move(canvas).finish()};
}

BuildingMap hall_map(unsigned seed) {
  Rng rng(0x4A11ULL + seed);
  Canvas canvas(800, 600);  // 40 m x 30 m
  const double W = canvas.width_m(), H = canvas.height_m();
  canvas.border();
  for (double px = 3.0; px < W - 1.0; px += 6.0) {
    for (double py = 3.0; py < H - 1.0; py += 6.0) {
      const double x = px + rng.uniform(-0.5, 0.5), y = py + rng.uniform(-0.5, 0.5);
      const double s = rng.uniform(0.4, 0.8);
      canvas.fill({x - s / 2, y - s / 2, x + s / 2, y + s / 2}, CellState::Occupied);
    }
  }
  furnish(&canvas, &rng, {kWall, kWall, W - kWall, H - kWall}, 60, 0.0, {}, 0.0, 0.25);
  return {"hall-s" + std::to_string(seed), Family::Hall, std::move(canvas).finish()};
}

BuildingMap floor_map(unsigned seed, int side_cells) {
  Rng rng(0xF1002ULL + seed);
  Canvas canvas(side_cells, side_cells);
  const double S = canvas.width_m();
  canvas.border();
  constexpr double kRoom = 20.0;
  const int rooms = static_cast<int>(S / kRoom);
  for (int i = 1; i < rooms; ++i) {
    const double at = i * kRoom;
    std::vector<std::pair<double, double>> hdoors, vdoors;
    for (int j = 0; j < rooms; ++j) {
      hdoors.push_back(door_in(&rng, j * kRoom + 1.0, (j + 1) * kRoom - 1.0));
      vdoors.push_back(door_in(&rng, j * kRoom + 1.0, (j + 1) * kRoom - 1.0));
    }
    canvas.hwall(0, S, at, hdoors);
    canvas.vwall(0, S, at, vdoors);
  }
  // Shelves, a quarter drawn unknown; kept 1.2 m off the walls so doors stay open.
  const int shelves = static_cast<int>(1500.0 * (S / 200.0) * (S / 200.0));
  for (int k = 0; k < shelves; ++k) {
    const int ri = static_cast<int>(rng.uniform(0, rooms)),
              rj = static_cast<int>(rng.uniform(0, rooms));
    const Rect room{ri * kRoom + 1.4, rj * kRoom + 1.4, (ri + 1) * kRoom - 1.2,
                    (rj + 1) * kRoom - 1.2};
    double bw = rng.uniform(0.5, 3.0), bh = rng.uniform(0.4, 1.0);
    if (rng.chance(0.5)) std::swap(bw, bh);
    const double x0 = rng.uniform(room.x0, room.x1 - bw), y0 = rng.uniform(room.y0, room.y1 - bh);
    canvas.fill({x0, y0, x0 + bw, y0 + bh},
                rng.chance(0.25) ? CellState::Unknown : CellState::Occupied);
  }
  // The unmapped band: 3 m across 60 % of the floor, mid-height (routes go around it).
  canvas.fill({0, S / 2 - 1.5 + 10.0, 0.6 * S, S / 2 + 1.5 + 10.0}, CellState::Unknown);
  return {"floor" + std::to_string(side_cells) + "-s" + std::to_string(seed), Family::Floor,
          std::move(canvas).finish()};
}

}  // namespace safenav::arrival
