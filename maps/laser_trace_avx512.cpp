// The AVX-512 ray tracing kernel. It runs the scalar tracer's rule in 16 lanes: every iteration
// each lane reads the distance d of its cell (one gather) and either stops (d = 0: it entered a
// blocking cell), sphere-steps d - sqrt(2) cells (d >= 4), or walks into the next cell along the
// ray (d = 1..3). A scan is bound by the latency of the field reads: lanes issue 16 independent
// reads at a time, and a lane whose ray ends takes the next ray at once (expand-load), so they
// all stay busy until the batch runs dry. Only this file is compiled for AVX-512; the rest of the
// library runs on any x86-64.

#include <cmath>
#include <limits>
#include <numbers>

#include "maps/laser_trace.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define SAFENAV_HAVE_AVX512_TRACER 1
#include <immintrin.h>
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12's AVX-512 conversion intrinsics start from _mm*_undefined_*() and trip a false
// -Wmaybe-uninitialized (GCC bug 105593, fixed in GCC 13).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif
#endif

namespace safenav::maps::detail {

#ifdef SAFENAV_HAVE_AVX512_TRACER

bool avx512_tracer_available() {
  static const bool available = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl");
  }();
  return available;
}

#define SAFENAV_AVX512 __attribute__((target("avx2,fma,avx512f,avx512vl")))

namespace {

/// Eight rays in flight: their state, one lane each.
struct Lanes {
  __m512d t, t1, ux, uy, inv_ux, inv_uy;  // [cells]; as in RayBatch
  __m256i col, row;                       // the cell the lane is in
  __m256i out;                            // where its result goes
  __mmask8 active;
};

/// Lane sets in flight. The sets are independent, so their gathers (most of the time, cache
/// misses) overlap; 4 x 8 lanes measured fastest from random poses (docs/benchmarks.md).
constexpr int kSets = 4;

class Tracer {
 public:
  SAFENAV_AVX512 Tracer(const TraceField& field, const RayBatch& batch, double* hit)
      : field_(field),
        batch_(batch),
        hit_(hit),
        ox_(_mm512_set1_pd(batch.ox)),
        oy_(_mm512_set1_pd(batch.oy)),
        col_max_(_mm256_set1_epi32(field.layout.width - 1)),
        row_max_(_mm256_set1_epi32(field.layout.height - 1)),
        pages_per_row_(_mm256_set1_epi32(field.layout.pages_per_row)) {}

  SAFENAV_AVX512 void run() {
    Lanes lanes[kSets];
    for (Lanes& l : lanes) {
      l = empty();
      refill(l);
    }
    for (;;) {
      unsigned active = 0;
      for (Lanes& l : lanes) {
        if (step(l) && next_ < batch_.count) refill(l);
        active |= l.active;
      }
      if (active == 0) break;
    }
  }

 private:
  SAFENAV_AVX512 static Lanes empty() {
    const __m512d z = _mm512_setzero_pd();
    const __m256i zi = _mm256_setzero_si256();
    return Lanes{z, z, z, z, z, z, zi, zi, zi, 0};
  }

  /// Gives the idle lanes of `l` the next rays of the batch, starting in the cell of t0.
  SAFENAV_AVX512 void refill(Lanes& l) {
    auto idle = static_cast<__mmask8>(~l.active);
    const int left = batch_.count - next_;
    if (left <= 0 || idle == 0) return;
    while (__builtin_popcount(idle) > left) idle &= static_cast<__mmask8>(idle - 1);  // drop lowest
    const int k = next_;
    l.t = _mm512_mask_expandloadu_pd(l.t, idle, batch_.t0 + k);
    l.t1 = _mm512_mask_expandloadu_pd(l.t1, idle, batch_.t1 + k);
    l.ux = _mm512_mask_expandloadu_pd(l.ux, idle, batch_.ux + k);
    l.uy = _mm512_mask_expandloadu_pd(l.uy, idle, batch_.uy + k);
    l.inv_ux = _mm512_mask_expandloadu_pd(l.inv_ux, idle, batch_.inv_ux + k);
    l.inv_uy = _mm512_mask_expandloadu_pd(l.inv_uy, idle, batch_.inv_uy + k);
    l.out = _mm256_mask_expandloadu_epi32(l.out, idle, batch_.out + k);
    l.col = _mm256_mask_mov_epi32(l.col, idle, cell_of(ox_, l.t, l.ux, col_max_));
    l.row = _mm256_mask_mov_epi32(l.row, idle, cell_of(oy_, l.t, l.uy, row_max_));
    l.active = static_cast<__mmask8>(l.active | idle);
    next_ += __builtin_popcount(idle);
  }

  /// Cell index along one axis of the point o + t u, clamped to [0, max] (the clipped rays start
  /// on the map's edge up to rounding; truncation is floor there).
  SAFENAV_AVX512 static __m256i cell_of(__m512d o, __m512d t, __m512d u, __m256i max) {
    const __m256i c = _mm512_cvttpd_epi32(_mm512_add_pd(o, _mm512_mul_pd(t, u)));
    return _mm256_min_epi32(_mm256_max_epi32(c, _mm256_setzero_si256()), max);
  }

  /// Distance along the ray to the next cell boundary on one axis, +infinity if u = 0.
  SAFENAV_AVX512 static __m512d next_boundary(__m256i cell, __mmask8 positive, __mmask8 zero,
                                              __m512d o, __m512d inv_u) {
    const __m256i edge = _mm256_mask_add_epi32(cell, positive, cell, _mm256_set1_epi32(1));
    const __m512d t = _mm512_mul_pd(_mm512_sub_pd(_mm512_cvtepi32_pd(edge), o), inv_u);
    return _mm512_mask_mov_pd(t, zero, _mm512_set1_pd(std::numeric_limits<double>::infinity()));
  }

  /// FieldLayout::offset of 8 cells.
  SAFENAV_AVX512 static __m256i offset(__m256i col, __m256i row, __m256i pages_per_row) {
    const __m256i seven = _mm256_set1_epi32(7);
    const __m256i page = _mm256_add_epi32(
        _mm256_mullo_epi32(_mm256_srli_epi32(row, 6), pages_per_row), _mm256_srli_epi32(col, 6));
    const __m256i line =
        _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(_mm256_srli_epi32(row, 3), seven), 9),
                        _mm256_slli_epi32(_mm256_and_si256(_mm256_srli_epi32(col, 3), seven), 6));
    const __m256i cell = _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(row, seven), 3),
                                         _mm256_and_si256(col, seven));
    return _mm256_or_si256(_mm256_slli_epi32(page, 12), _mm256_or_si256(line, cell));
  }

  /// One iteration of every active lane; returns true if a lane finished.
  SAFENAV_AVX512 bool step(Lanes& l) {
    const __m256i index = offset(l.col, l.row, pages_per_row_);
    const __m256i word =
        _mm256_mmask_i32gather_epi32(_mm256_setzero_si256(), l.active, index, field_.distance, 1);
    const __m256i d = _mm256_and_si256(word, _mm256_set1_epi32(0xff));
    const __mmask8 hit =
        _mm256_mask_cmp_epi32_mask(l.active, d, _mm256_setzero_si256(), _MM_CMPINT_EQ);
    const __mmask8 sphere =
        _mm256_mask_cmp_epi32_mask(l.active, d, _mm256_set1_epi32(3), _MM_CMPINT_NLT);
    const auto walk = static_cast<__mmask8>(l.active & ~hit & ~sphere);
    const __m512d inf = _mm512_set1_pd(std::numeric_limits<double>::infinity());
    const __m512d result = _mm512_mask_mov_pd(inf, hit, l.t);

    // Sphere step: no blocking cell is nearer than d - sqrt(2) (laser_simulator.cpp, advance).
    const __m512d ts = _mm512_add_pd(
        l.t, _mm512_sub_pd(_mm512_cvtepi32_pd(d), _mm512_set1_pd(std::numbers::sqrt2)));
    const __m256i cs = cell_of(ox_, ts, l.ux, col_max_);
    const __m256i rs = cell_of(oy_, ts, l.uy, row_max_);

    // Walk: into the neighbour whose shared boundary the ray crosses first.
    const __m512d zero = _mm512_setzero_pd();
    const __mmask8 x_pos = _mm512_cmp_pd_mask(l.ux, zero, _CMP_GT_OQ);
    const __mmask8 y_pos = _mm512_cmp_pd_mask(l.uy, zero, _CMP_GT_OQ);
    const __m512d nx =
        next_boundary(l.col, x_pos, _mm512_cmp_pd_mask(l.ux, zero, _CMP_EQ_OQ), ox_, l.inv_ux);
    const __m512d ny =
        next_boundary(l.row, y_pos, _mm512_cmp_pd_mask(l.uy, zero, _CMP_EQ_OQ), oy_, l.inv_uy);
    const __mmask8 x_first = _mm512_cmp_pd_mask(nx, ny, _CMP_LT_OQ);
    const __m512d tw = _mm512_mask_mov_pd(ny, x_first, nx);
    const __m256i one = _mm256_set1_epi32(1);
    const __m256i minus_one = _mm256_set1_epi32(-1);
    const __m256i sx = _mm256_mask_mov_epi32(minus_one, x_pos, one);
    const __m256i sy = _mm256_mask_mov_epi32(minus_one, y_pos, one);
    const __m256i cw = _mm256_mask_add_epi32(l.col, x_first, l.col, sx);
    const __m256i rw = _mm256_mask_add_epi32(l.row, static_cast<__mmask8>(~x_first), l.row, sy);
    // Unsigned compares catch -1 as well as width / height.
    const auto outside = static_cast<__mmask8>(_mm256_cmpgt_epu32_mask(cw, col_max_) |
                                               _mm256_cmpgt_epu32_mask(rw, row_max_));

    l.t = _mm512_mask_mov_pd(_mm512_mask_mov_pd(l.t, sphere, ts), walk, tw);
    l.col = _mm256_mask_mov_epi32(_mm256_mask_mov_epi32(l.col, sphere, cs), walk, cw);
    l.row = _mm256_mask_mov_epi32(_mm256_mask_mov_epi32(l.row, sphere, rs), walk, rw);
    const __mmask8 beyond =
        _mm512_mask_cmp_pd_mask(static_cast<__mmask8>(sphere | walk), l.t, l.t1, _CMP_GT_OQ);
    const auto done = static_cast<__mmask8>(hit | beyond | (walk & outside));
    if (done == 0) return false;
    _mm512_mask_i32scatter_pd(hit_, done, l.out, result, 8);
    l.active = static_cast<__mmask8>(l.active & ~done);
    return true;
  }

  const TraceField& field_;
  const RayBatch& batch_;
  double* hit_;
  const __m512d ox_, oy_;
  const __m256i col_max_, row_max_, pages_per_row_;
  int next_{0};  ///< first ray of the batch not yet given to a lane
};

}  // namespace

SAFENAV_AVX512 void trace_avx512(const TraceField& field, const RayBatch& batch, double* hit) {
  Tracer(field, batch, hit).run();
}

#else  // not x86-64 with GCC or Clang

bool avx512_tracer_available() { return false; }

void trace_avx512(const TraceField&, const RayBatch&, double*) {}

#endif

}  // namespace safenav::maps::detail
