// Our texture downscaling: exact box averages, lanczos3 that keeps flat
// colour flat, keeps the mean of a smooth ramp, and low-passes a checkerboard.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "material/image_resample.h"

namespace toonbake {
namespace {

TEST(ImageResample, HalveBoxAveragesTheCoveredPixelsAlsoAtOddEdges) {
  // 3x3, one channel: values 0..8.
  std::vector<float> src(9);
  std::iota(src.begin(), src.end(), 0.0f);
  const std::vector<float> out = halveBox(src, 3, 3, 1);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_FLOAT_EQ(out[0], (0 + 1 + 3 + 4) / 4.0f);
  EXPECT_FLOAT_EQ(out[1], (2 + 5) / 2.0f);
  EXPECT_FLOAT_EQ(out[2], (6 + 7) / 2.0f);
  EXPECT_FLOAT_EQ(out[3], 8.0f);
}

TEST(ImageResample, Lanczos3KeepsFlatColourExactly) {
  std::vector<float> src(37 * 23 * 3);
  for (size_t i = 0; i < src.size(); ++i) src[i] = i % 3 == 0 ? 0.25f : i % 3 == 1 ? 0.5f : 1.0f;
  const std::vector<float> out = resampleLanczos3(src, 37, 23, 3, 10, 7);
  ASSERT_EQ(out.size(), 10u * 7u * 3u);
  for (size_t i = 0; i < out.size(); ++i) EXPECT_NEAR(out[i], src[i % 3], 1e-6f) << i;
}

TEST(ImageResample, Lanczos3KeepsTheMeanOfARampAndLowPassesACheckerboard) {
  const int w = 64, h = 64;
  std::vector<float> ramp(size_t(w) * h), checker(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      ramp[size_t(y) * w + size_t(x)] = float(x) / float(w - 1);
      checker[size_t(y) * w + size_t(x)] = float((x + y) % 2);
    }
  const std::vector<float> r = resampleLanczos3(ramp, w, h, 1, 16, 16);
  const double mean = std::accumulate(r.begin(), r.end(), 0.0) / double(r.size());
  EXPECT_NEAR(mean, 0.5, 1e-3);
  // Monotone left to right in every row, like the source.
  for (int y = 0; y < 16; ++y)
    for (int x = 1; x < 16; ++x) EXPECT_GT(r[size_t(y) * 16 + size_t(x)], r[size_t(y) * 16 + size_t(x) - 1]);
  // A 1-pixel checkerboard is above the new Nyquist limit: it must average out to grey.
  const std::vector<float> c = resampleLanczos3(checker, w, h, 1, 16, 16);
  for (int y = 2; y < 14; ++y)
    for (int x = 2; x < 14; ++x) EXPECT_NEAR(c[size_t(y) * 16 + size_t(x)], 0.5f, 0.01f);
}

}  // namespace
}  // namespace toonbake
