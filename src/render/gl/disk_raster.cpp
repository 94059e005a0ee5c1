#include "render/gl/disk_raster.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>
#include <vector>

namespace gpf::render {

namespace {

// x * y / 255 rounded to nearest, for x, y in [0, 255] (exact: the usual 8-bit trick).
inline unsigned mul255(unsigned x, unsigned y) {
  const unsigned t = x * y + 128;
  return (t + (t >> 8)) >> 8;
}

// Rows of a strip: short enough that the strip's pixels stay in cache while its disks are drawn.
// Drawn in plain disk order over the whole image, every disk's rows would be a cache (and TLB)
// miss: 1e5 disks of 1.7 px are then bound by memory and twice as slow as in strips.
constexpr int kStripRows = 16;

// Which rows a disk touches: pixels whose centre lies within r + 0.5 of its centre (coverage >
// 0), and a bit more; the coverage test decides.
inline int first_row(const RasterDisk& d, const PixelBlock& b) {
  return static_cast<int>(std::floor(d.cy - (d.r + 0.5f))) - b.y;
}
inline int last_row(const RasterDisk& d, const PixelBlock& b) {
  return static_cast<int>(std::floor(d.cy + (d.r + 0.5f))) - b.y;
}

// Reads rows [row0, row1) of block in sequence, which the hardware prefetcher streams in; the
// disks then touch them at random, and every first touch of a cache line from memory would
// stall (a fifth of the time in a 1e5-disk frame).
inline void warm(const PixelBlock& b, int row0, int row1) {
  const std::size_t stride = static_cast<std::size_t>(b.width) * 4;
  const std::uint8_t* p = b.rgba + row0 * stride;
  const std::uint8_t* end = b.rgba + row1 * stride;
  unsigned sum = 0;
  for (; p < end; p += 64) sum += *p;
  asm volatile("" : : "r"(sum));  // keeps the loads
}

// Disk d on rows [row0, row1) of block.
inline void raster_disk(const RasterDisk& d, const PixelBlock& b, int row0, int row1, bool simd) {
  const std::size_t stride = static_cast<std::size_t>(b.width) * 4;
  const float reach = d.r + 0.5f;
  const int j0 = std::max(row0, first_row(d, b));
  const int j1 = std::min(row1 - 1, last_row(d, b));
  if (j0 > j1) return;
  const float alpha = d.colour.a / 255.0f;  // the vertex attribute, normalised
  const unsigned cr = d.colour.r, cg = d.colour.g, cb = d.colour.b;
  for (int j = j0; j <= j1; ++j) {
    // gl_FragCoord of a pixel is its centre; the difference is rounded once, as in the shader.
    const float dy = (static_cast<float>(b.y + j) + 0.5f) - d.cy;
    const float dy2 = dy * dy;
    // Only the pixels of this row whose centre is within reach: half the pixels of the disk's
    // bounding square for small disks. A pixel missed through round-off would have coverage
    // below 1/510, alpha 0, and blending it would change nothing.
    const float h2 = reach * reach - dy2;
    if (!(h2 > 0.0f)) continue;
    const float half = std::sqrt(h2);
    const int i0 = std::max(0, static_cast<int>(std::floor(d.cx - half - 0.5f)) - b.x);
    const int i1 = std::min(b.width - 1, static_cast<int>(std::floor(d.cx + half - 0.5f)) - b.x);
    std::uint8_t* p = b.rgba + j * stride + static_cast<std::size_t>(i0) * 4;
    int i = i0;
#if defined(__SSE2__)
    // Four pixels at a time with the same float operations lane by lane (sqrtps rounds as
    // sqrtss does), so the pixels are those of the scalar loop below. Lanes past the span get
    // alpha 0, which leaves a pixel as it is; a group never reaches past the row, whose next
    // pixel could belong to another thread's strip.
    for (; simd && i <= i1 && i + 3 < b.width; i += 4, p += 16) {
      const __m128 fx = _mm_add_ps(
          _mm_cvtepi32_ps(_mm_add_epi32(_mm_set1_epi32(b.x + i), _mm_setr_epi32(0, 1, 2, 3))),
          _mm_set1_ps(0.5f));
      const __m128 dx = _mm_sub_ps(fx, _mm_set1_ps(d.cx));
      const __m128 dist = _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_set1_ps(dy2)));
      const __m128 coverage = _mm_min_ps(_mm_sub_ps(_mm_set1_ps(reach), dist), _mm_set1_ps(1));
      const __m128 af =
          _mm_add_ps(_mm_mul_ps(_mm_mul_ps(_mm_set1_ps(alpha), coverage), _mm_set1_ps(255)),
                     _mm_set1_ps(0.5f));
      const __m128i inside =
          _mm_and_si128(_mm_castps_si128(_mm_cmpgt_ps(coverage, _mm_setzero_ps())),
                        _mm_cmplt_epi32(_mm_setr_epi32(0, 1, 2, 3), _mm_set1_epi32(i1 - i + 1)));
      const __m128i a32 = _mm_and_si128(_mm_cvttps_epi32(af), inside);
      if (_mm_movemask_epi8(_mm_cmpeq_epi32(a32, _mm_setzero_si128())) == 0xffff) continue;
      // Each pixel's alpha on its four channels, as 16-bit lanes: pixels 0-1 and 2-3.
      const __m128i a16 = _mm_packs_epi32(a32, a32);
      const __m128i a_pairs = _mm_unpacklo_epi16(a16, a16);
      const __m128i a01 = _mm_unpacklo_epi32(a_pairs, a_pairs);
      const __m128i a23 = _mm_unpackhi_epi32(a_pairs, a_pairs);
      const __m128i px = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
      const __m128i zero = _mm_setzero_si128();
      // The alpha channel blends like a colour channel of 255: mul255(255, a) = a.
      const __m128i c = _mm_setr_epi16(cr, cg, cb, 255, cr, cg, cb, 255);
      const __m128i k255 = _mm_set1_epi16(255), k128 = _mm_set1_epi16(128);
      const auto mul = [&](__m128i x, __m128i y) {
        const __m128i t = _mm_add_epi16(_mm_mullo_epi16(x, y), k128);
        return _mm_srli_epi16(_mm_add_epi16(t, _mm_srli_epi16(t, 8)), 8);
      };
      const __m128i lo =
          _mm_add_epi16(mul(c, a01), mul(_mm_unpacklo_epi8(px, zero), _mm_sub_epi16(k255, a01)));
      const __m128i hi =
          _mm_add_epi16(mul(c, a23), mul(_mm_unpackhi_epi8(px, zero), _mm_sub_epi16(k255, a23)));
      // The sums never exceed 255 (each rounding is below half a level and never exactly
      // half), so saturating packs as the scalar casts do.
      _mm_storeu_si128(reinterpret_cast<__m128i*>(p), _mm_packus_epi16(lo, hi));
    }
#endif
    for (; i <= i1; ++i, p += 4) {
      const float dx = (static_cast<float>(b.x + i) + 0.5f) - d.cx;
      const float dist = std::sqrt(dx * dx + dy2);
      const float coverage = std::min(reach - dist, 1.0f);
      if (!(coverage > 0.0f)) continue;  // the shader discards these
      // The fragment's alpha as the blender sees it: float to unorm8, rounded.
      const unsigned a = static_cast<unsigned>(alpha * coverage * 255.0f + 0.5f);
      if (a == 255) {
        p[0] = static_cast<std::uint8_t>(cr);
        p[1] = static_cast<std::uint8_t>(cg);
        p[2] = static_cast<std::uint8_t>(cb);
        p[3] = 255;
        continue;
      }
      const unsigned na = 255 - a;
      p[0] = static_cast<std::uint8_t>(mul255(cr, a) + mul255(p[0], na));
      p[1] = static_cast<std::uint8_t>(mul255(cg, a) + mul255(p[1], na));
      p[2] = static_cast<std::uint8_t>(mul255(cb, a) + mul255(p[2], na));
      p[3] = static_cast<std::uint8_t>(a + mul255(p[3], na));
    }
  }
}

}  // namespace

void raster_disks(std::span<const RasterDisk> disks, const PixelBlock& block, int threads,
                  RasterScratch& scratch, bool simd) {
  if (block.width <= 0 || block.height <= 0) return;
  // Bin (copies of) the disks by strip, keeping their order within each strip (a counting
  // sort), so that each pixel still sees its disks in draw order; copies, not indices, so that a
  // strip reads its disks in sequence (fetching them at random costs a third of the time).
  const int strips = (block.height + kStripRows - 1) / kStripRows;
  std::vector<std::uint32_t>& start = scratch.start;
  start.assign(static_cast<std::size_t>(strips) + 1, 0);
  const auto strip_range = [&](const RasterDisk& d, int& s0, int& s1) {
    s0 = std::max(0, first_row(d, block)) / kStripRows;
    s1 = std::min(block.height - 1, last_row(d, block)) / kStripRows;
  };
  for (const RasterDisk& d : disks) {
    int s0, s1;
    if (last_row(d, block) < 0 || first_row(d, block) >= block.height) continue;
    strip_range(d, s0, s1);
    for (int s = s0; s <= s1; ++s) ++start[s + 1];
  }
  for (int s = 0; s < strips; ++s) start[s + 1] += start[s];
  std::vector<std::uint32_t>& fill = scratch.fill;
  fill.assign(start.begin(), start.end() - 1);
  std::vector<RasterDisk>& binned = scratch.binned;
  binned.resize(start.back());
  for (std::size_t k = 0; k < disks.size(); ++k) {
    int s0, s1;
    if (last_row(disks[k], block) < 0 || first_row(disks[k], block) >= block.height) continue;
    strip_range(disks[k], s0, s1);
    for (int s = s0; s <= s1; ++s) binned[fill[s]++] = disks[k];
  }
  // Strips are disjoint, so threads can take them in any order: the pixels do not depend on
  // the number of threads or on scheduling.
  std::atomic<int> next{0};
  const auto work = [&] {
    for (int s; (s = next.fetch_add(1)) < strips;) {
      const int row0 = s * kStripRows, row1 = std::min(block.height, row0 + kStripRows);
      warm(block, row0, row1);
      for (std::uint32_t k = start[s]; k < start[s + 1]; ++k)
        raster_disk(binned[k], block, row0, row1, simd);
    }
  };
  if (threads < 2) {
    work();
    return;
  }
  std::thread other(work);
  work();
  other.join();
}

void raster_disks(std::span<const RasterDisk> disks, const PixelBlock& block, int threads) {
  RasterScratch scratch;
  raster_disks(disks, block, threads, scratch);
}

}  // namespace gpf::render
