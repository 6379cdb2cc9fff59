#include "bench/arrival/draw_run.hpp"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace safenav::arrival {

void draw_run(const maps::OccupancyMap& map, const server::OfflineTrace& trace, Pose2 start,
              Pose2 goal, const std::filesystem::path& png) {
  const maps::GridFrame& f = map.frame();
  // Crop to the trajectory and routes (+5 m), 4 px per cell at most.
  double x0 = std::min(start.x, goal.x), x1 = std::max(start.x, goal.x);
  double y0 = std::min(start.y, goal.y), y1 = std::max(start.y, goal.y);
  for (const auto& s : trace.samples) {
    x0 = std::min(x0, s.pose.x), x1 = std::max(x1, s.pose.x);
    y0 = std::min(y0, s.pose.y), y1 = std::max(y1, s.pose.y);
  }
  for (const auto& r : trace.routes)
    for (const auto& p : r)
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y),
      y1 = std::max(y1, p.y);
  int c0 = 0, r0 = 0, c1 = 0, r1 = 0;
  f.world_to_cell(std::max(x0 - 5.0, f.origin.x + 1e-6), std::max(y0 - 5.0, f.origin.y + 1e-6), &c0,
                  &r0);
  c1 = std::min(f.width - 1, static_cast<int>((x1 + 5.0 - f.origin.x) / f.resolution));
  r1 = std::min(f.height - 1, static_cast<int>((y1 + 5.0 - f.origin.y) / f.resolution));
  c0 = std::max(0, c0), r0 = std::max(0, r0);
  const int w = c1 - c0 + 1, h = r1 - r0 + 1;
  const int scale = std::clamp(1600 / std::max(w, h), 1, 4);
  cv::Mat img(h * scale, w * scale, CV_8UC3);
  for (int r = r0; r <= r1; ++r) {
    for (int c = c0; c <= c1; ++c) {
      const maps::CellState s = map.at(c, r);
      const cv::Vec3b colour = s == maps::CellState::Free       ? cv::Vec3b{254, 254, 254}
                               : s == maps::CellState::Occupied ? cv::Vec3b{0, 0, 0}
                                                                : cv::Vec3b{160, 160, 160};
      cv::rectangle(img, cv::Rect((c - c0) * scale, (r1 - r) * scale, scale, scale), colour,
                    cv::FILLED);
    }
  }
  const auto px = [&](double x, double y) {
    const maps::Point2 g = f.world_to_grid(x, y);
    return cv::Point(static_cast<int>((g.x - c0) * scale),
                     static_cast<int>((r1 + 1 - g.y) * scale));
  };
  for (std::size_t k = 0; k < trace.routes.size(); ++k) {
    const bool last = k + 1 == trace.routes.size();
    const cv::Scalar colour = last ? cv::Scalar(180, 60, 0) : cv::Scalar(255, 200, 150);
    const auto& r = trace.routes[k];
    for (std::size_t i = 1; i < r.size(); ++i)
      cv::line(img, px(r[i - 1].x, r[i - 1].y), px(r[i].x, r[i].y), colour, 1, cv::LINE_AA);
  }
  for (std::size_t i = 1; i < trace.samples.size(); ++i) {
    const auto& a = trace.samples[i - 1];
    const auto& b = trace.samples[i];
    const cv::Scalar colour = b.recovering ? cv::Scalar(0, 0, 255)
                              : b.avoiding ? cv::Scalar(0, 140, 255)
                                           : cv::Scalar(0, 160, 0);
    cv::line(img, px(a.pose.x, a.pose.y), px(b.pose.x, b.pose.y), colour, 2, cv::LINE_AA);
  }
  cv::circle(img, px(start.x, start.y), 6, cv::Scalar(0, 160, 0), 2);
  cv::circle(img, px(goal.x, goal.y), 6, cv::Scalar(0, 0, 200), 2);
  std::filesystem::create_directories(png.parent_path());
  cv::imwrite(png.string(), img);
}

}  // namespace safenav::arrival
