// The AVX-512 kernels: laser_trace.cpp's rule and arithmetic in 32 vector lanes. A scan is bound
// by the latency of its field reads: four sets of eight lanes each issue one gather per step, and
// a lane whose ray ends takes the next queued ray at once (expand-load), so the lanes stay busy
// until the queue runs dry. Only this file is compiled for AVX-512 (function attributes, chosen
// at run time); it is compiled with -ffp-contract=off so that no multiply-add is fused and the
// results equal the scalar kernel's bit for bit.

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

bool avx512_available() {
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
  __m512d t, t1, ux, uy, inv_ux, inv_uy;  // [cells]; as in RayQueue
  __m256i col, row;                       // the cell the lane is in
  __m256i out;                            // where its result goes
  __mmask8 active;
};

/// Lane sets in flight. The sets are independent, so their gathers (from random poses, often
/// cache misses) overlap; 4 sets measured fastest (2, 6, 8 and 12 were tried, docs/benchmarks.md).
constexpr int kSets = 4;

class Tracer {
 public:
  SAFENAV_AVX512 Tracer(const TraceField& field, const RayQueue& batch, double* hit)
      : field_(field),
        batch_(batch),
        hit_(hit),
        ox_(_mm512_set1_pd(batch.ox)),
        oy_(_mm512_set1_pd(batch.oy)),
        col_max_(_mm256_set1_epi32(field.layout.width - 1)),
        row_max_(_mm256_set1_epi32(field.layout.height - 1)),
        col_max_d_(_mm512_set1_pd(field.layout.width - 1)),
        row_max_d_(_mm512_set1_pd(field.layout.height - 1)),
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
    l.t = _mm512_mask_expandloadu_pd(l.t, idle, batch_.t0.data() + k);
    l.t1 = _mm512_mask_expandloadu_pd(l.t1, idle, batch_.t1.data() + k);
    l.ux = _mm512_mask_expandloadu_pd(l.ux, idle, batch_.ux.data() + k);
    l.uy = _mm512_mask_expandloadu_pd(l.uy, idle, batch_.uy.data() + k);
    l.inv_ux = _mm512_mask_expandloadu_pd(l.inv_ux, idle, batch_.inv_ux.data() + k);
    l.inv_uy = _mm512_mask_expandloadu_pd(l.inv_uy, idle, batch_.inv_uy.data() + k);
    l.out = _mm256_mask_expandloadu_epi32(l.out, idle, batch_.out.data() + k);
    l.col = _mm256_mask_mov_epi32(l.col, idle, cell_of(ox_, l.t, l.ux, col_max_d_));
    l.row = _mm256_mask_mov_epi32(l.row, idle, cell_of(oy_, l.t, l.uy, row_max_d_));
    l.active = static_cast<__mmask8>(l.active | idle);
    next_ += __builtin_popcount(idle);
  }

  /// cell_of of laser_trace.cpp: o + t u clamped to [0, max], then truncated.
  SAFENAV_AVX512 static __m256i cell_of(__m512d o, __m512d t, __m512d u, __m512d max) {
    const __m512d p = _mm512_add_pd(o, _mm512_mul_pd(t, u));
    return _mm512_cvttpd_epi32(_mm512_min_pd(_mm512_max_pd(p, _mm512_setzero_pd()), max));
  }

  /// Distance along the ray to the next cell boundary on one axis, +infinity if u = 0.
  SAFENAV_AVX512 static __m512d next_boundary(__m256i cell, __mmask8 positive, __mmask8 zero,
                                              __m512d o, __m512d inv_u) {
    const __m256i edge = _mm256_mask_add_epi32(cell, positive, cell, _mm256_set1_epi32(1));
    const __m512d t = _mm512_mul_pd(_mm512_sub_pd(_mm512_cvtepi32_pd(edge), o), inv_u);
    return _mm512_mask_mov_pd(t, zero, _mm512_set1_pd(std::numeric_limits<double>::infinity()));
  }

  /// FieldLayout::word of 8 cells.
  SAFENAV_AVX512 static __m256i word_index(__m256i col, __m256i row, __m256i pages_per_row) {
    const __m256i three = _mm256_set1_epi32(3), seven = _mm256_set1_epi32(7);
    const __m256i page = _mm256_add_epi32(
        _mm256_mullo_epi32(_mm256_srli_epi32(row, 7), pages_per_row), _mm256_srli_epi32(col, 7));
    const __m256i line =
        _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(_mm256_srli_epi32(row, 4), seven), 7),
                        _mm256_slli_epi32(_mm256_and_si256(_mm256_srli_epi32(col, 4), seven), 4));
    const __m256i block =
        _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(_mm256_srli_epi32(row, 2), three), 2),
                        _mm256_and_si256(_mm256_srli_epi32(col, 2), three));
    return _mm256_or_si256(_mm256_slli_epi32(page, 10), _mm256_or_si256(line, block));
  }

  /// step_distance of laser_trace.hpp for 8 cells of their blocks' words.
  SAFENAV_AVX512 static __m256i step_distance(__m256i word, __m256i col, __m256i row) {
    const __m256i one = _mm256_set1_epi32(1), three = _mm256_set1_epi32(3);
    const __m256i bit = _mm256_add_epi32(_mm256_slli_epi32(_mm256_and_si256(row, three), 2),
                                         _mm256_and_si256(col, three));
    const __mmask8 blocking = _mm256_test_epi32_mask(_mm256_srlv_epi32(word, bit), one);
    const __m256i sub = _mm256_add_epi32(_mm256_and_si256(row, _mm256_set1_epi32(2)),
                                         _mm256_and_si256(_mm256_srli_epi32(col, 1), one));
    const __m256i cls = _mm256_and_si256(
        _mm256_srlv_epi32(word, _mm256_add_epi32(_mm256_set1_epi32(16), _mm256_slli_epi32(sub, 1))),
        three);
    const __m256i floor =
        _mm256_permutevar8x32_epi32(_mm256_setr_epi32(kClassFloor[0], kClassFloor[1],
                                                      kClassFloor[2], kClassFloor[3], 0, 0, 0, 0),
                                    cls);
    const __m256i d = _mm256_max_epi32(floor, _mm256_srli_epi32(word, 24));
    return _mm256_mask_mov_epi32(d, blocking, _mm256_setzero_si256());
  }

  /// One iteration of every active lane; returns true if a lane finished.
  SAFENAV_AVX512 bool step(Lanes& l) {
    const __m256i word =
        _mm256_mmask_i32gather_epi32(_mm256_setzero_si256(), l.active,
                                     word_index(l.col, l.row, pages_per_row_), field_.words, 4);
    const __m256i d = step_distance(word, l.col, l.row);
    const __mmask8 hit =
        _mm256_mask_cmp_epi32_mask(l.active, d, _mm256_setzero_si256(), _MM_CMPINT_EQ);
    const __mmask8 sphere =
        _mm256_mask_cmp_epi32_mask(l.active, d, _mm256_set1_epi32(kSphereFrom), _MM_CMPINT_NLT);
    const auto walk = static_cast<__mmask8>(l.active & ~hit & ~sphere);
    const __m512d inf = _mm512_set1_pd(std::numeric_limits<double>::infinity());
    const __m512d result = _mm512_mask_mov_pd(inf, hit, l.t);

    // Sphere step: no blocking cell is nearer than d - sqrt(2) (laser_trace.cpp).
    const __m512d ts = _mm512_add_pd(
        l.t, _mm512_sub_pd(_mm512_cvtepi32_pd(d), _mm512_set1_pd(std::numbers::sqrt2)));
    const __m256i cs = cell_of(ox_, ts, l.ux, col_max_d_);
    const __m256i rs = cell_of(oy_, ts, l.uy, row_max_d_);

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
  const RayQueue& batch_;
  double* hit_;
  const __m512d ox_, oy_;
  const __m256i col_max_, row_max_;
  const __m512d col_max_d_, row_max_d_;
  const __m256i pages_per_row_;
  int next_{0};  ///< first ray of the batch not yet given to a lane
};

}  // namespace

SAFENAV_AVX512 void queue_rays_avx512(const FieldLayout& layout, const BeamFan& fan, double* cos_a,
                                      double* sin_a, double* hit, RayQueue& q) {
  q.ox = fan.ox;
  q.oy = fan.oy;
  const __m512d cos_yaw = _mm512_set1_pd(fan.cos_yaw), sin_yaw = _mm512_set1_pd(fan.sin_yaw);
  const __m512d grid_cos = _mm512_set1_pd(fan.grid_cos), grid_sin = _mm512_set1_pd(fan.grid_sin);
  const __m512d ox = _mm512_set1_pd(fan.ox), oy = _mm512_set1_pd(fan.oy);
  const __m512d width = _mm512_set1_pd(layout.width), height = _mm512_set1_pd(layout.height);
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
  const __m512d inf = _mm512_set1_pd(std::numeric_limits<double>::infinity());
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  // Out of reach, no ray is queued (the directions are still wanted, for people).
  const auto reach =
      static_cast<__mmask8>(field_in_reach(layout, fan.ox, fan.oy, fan.t_max) ? 0xff : 0);
  int queued = 0;
  for (int i = 0; i < fan.count; i += 8) {
    const int left = fan.count - i;
    const auto valid = static_cast<__mmask8>(left >= 8 ? 0xff : (1u << left) - 1u);
    const __m512d bc = _mm512_maskz_loadu_pd(valid, fan.beam_cos + i);
    const __m512d bs = _mm512_maskz_loadu_pd(valid, fan.beam_sin + i);
    const __m512d ca = _mm512_sub_pd(_mm512_mul_pd(cos_yaw, bc), _mm512_mul_pd(sin_yaw, bs));
    const __m512d sa = _mm512_add_pd(_mm512_mul_pd(sin_yaw, bc), _mm512_mul_pd(cos_yaw, bs));
    _mm512_mask_storeu_pd(cos_a + i, valid, ca);
    _mm512_mask_storeu_pd(sin_a + i, valid, sa);
    _mm512_mask_storeu_pd(hit + i, valid, inf);
    const __m512d ux = _mm512_add_pd(_mm512_mul_pd(grid_cos, ca), _mm512_mul_pd(grid_sin, sa));
    const __m512d uy = _mm512_sub_pd(_mm512_mul_pd(grid_cos, sa), _mm512_mul_pd(grid_sin, ca));
    // clip_ray of laser_trace.cpp, both axes at once.
    __m512d t0 = zero, t1 = _mm512_set1_pd(fan.t_max);
    __mmask8 inside = valid;
    __m512d inv[2];
    const __m512d o[2] = {ox, oy}, u[2] = {ux, uy}, hi[2] = {width, height};
    for (int a = 0; a < 2; ++a) {
      const __mmask8 moving = _mm512_cmp_pd_mask(u[a], zero, _CMP_NEQ_UQ);
      inv[a] = _mm512_maskz_div_pd(moving, one, u[a]);
      const __m512d lo_t = _mm512_mul_pd(_mm512_sub_pd(zero, o[a]), inv[a]);
      const __m512d hi_t = _mm512_mul_pd(_mm512_sub_pd(hi[a], o[a]), inv[a]);
      t0 = _mm512_mask_max_pd(t0, moving, t0, _mm512_min_pd(lo_t, hi_t));
      t1 = _mm512_mask_min_pd(t1, moving, t1, _mm512_max_pd(lo_t, hi_t));
      // A ray parallel to this axis meets the field only if its origin is within it.
      const __mmask8 within =
          _mm512_cmp_pd_mask(o[a], zero, _CMP_GE_OQ) & _mm512_cmp_pd_mask(o[a], hi[a], _CMP_LT_OQ);
      inside = static_cast<__mmask8>(inside & (moving | within));
    }
    const auto take =
        static_cast<__mmask8>(reach & inside & _mm512_cmp_pd_mask(t0, t1, _CMP_LE_OQ));
    _mm512_mask_compressstoreu_pd(q.t0.data() + queued, take, t0);
    _mm512_mask_compressstoreu_pd(q.t1.data() + queued, take, t1);
    _mm512_mask_compressstoreu_pd(q.ux.data() + queued, take, ux);
    _mm512_mask_compressstoreu_pd(q.uy.data() + queued, take, uy);
    _mm512_mask_compressstoreu_pd(q.inv_ux.data() + queued, take, inv[0]);
    _mm512_mask_compressstoreu_pd(q.inv_uy.data() + queued, take, inv[1]);
    _mm256_mask_compressstoreu_epi32(q.out.data() + queued, take,
                                     _mm256_add_epi32(_mm256_set1_epi32(i), lane));
    queued += __builtin_popcount(take);
  }
  q.count = queued;
}

SAFENAV_AVX512 void trace_avx512(const TraceField& field, const RayQueue& batch, double* hit) {
  Tracer(field, batch, hit).run();
}

#else  // not x86-64 with GCC or Clang

bool avx512_available() { return false; }

void trace_avx512(const TraceField&, const RayQueue&, double*) {}

#endif

}  // namespace safenav::maps::detail
