#pragma once
// Exact Euclidean distance transform to a set of cells (Felzenszwalb & Huttenlocher 2012: two
// passes of the 1-D lower envelope of parabolas). Written here rather than taken from maps/
// because the likelihood field measures the distance to obstacle *surfaces* (blocking cells
// beside a free cell) without maps' ring of blocking cells beyond the edge.

#include <cstdint>
#include <span>
#include <vector>

namespace safenav::localization {

/// For every cell of a width x height grid (row-major), the squared distance [cells^2] from its
/// centre to the nearest centre of a cell with seeds[i] != 0; `kNoSeed` where there is none.
std::vector<float> squared_distance_to_seeds(std::span<const std::uint8_t> seeds, int width,
                                             int height);

/// Returned for every cell when the grid holds no seed at all.
inline constexpr float kNoSeed = 1.0e30f;

}  // namespace safenav::localization
