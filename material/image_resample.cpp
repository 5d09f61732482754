#include "material/image_resample.h"

#include <algorithm>
#include <cmath>

namespace toonbake {

std::vector<float> halveBox(const std::vector<float>& src, int w, int h, int nc) {
  const int nw = (w + 1) / 2, nh = (h + 1) / 2;
  std::vector<float> out(size_t(nw) * size_t(nh) * size_t(nc));
  for (int y = 0; y < nh; ++y) {
    const int y0 = 2 * y, y1 = std::min(2 * y + 1, h - 1);
    for (int x = 0; x < nw; ++x) {
      const int x0 = 2 * x, x1 = std::min(2 * x + 1, w - 1);
      const float weight = 1.0f / float((y1 - y0 + 1) * (x1 - x0 + 1));
      for (int c = 0; c < nc; ++c) {
        float sum = 0;
        for (int sy = y0; sy <= y1; ++sy)
          for (int sx = x0; sx <= x1; ++sx) sum += src[(size_t(sy) * size_t(w) + size_t(sx)) * size_t(nc) + size_t(c)];
        out[(size_t(y) * size_t(nw) + size_t(x)) * size_t(nc) + size_t(c)] = sum * weight;
      }
    }
  }
  return out;
}

namespace {

double lanczos3(double x) {
  x = std::fabs(x);
  if (x < 1e-12) return 1.0;
  if (x >= 3.0) return 0.0;
  const double px = M_PI * x;
  return 3.0 * std::sin(px) * std::sin(px / 3.0) / (px * px);
}

// For every output coordinate: the first source index and normalised weights.
struct Taps {
  std::vector<int> first;
  std::vector<int> count;
  std::vector<float> weights;  // count[i] weights per output, concatenated
  std::vector<size_t> offset;
};

Taps makeTaps(int size, int newSize) {
  Taps t;
  const double scale = double(size) / double(newSize);
  const double stretch = std::max(1.0, scale);  // widen the kernel when reducing
  const double support = 3.0 * stretch;
  for (int i = 0; i < newSize; ++i) {
    const double center = (double(i) + 0.5) * scale - 0.5;
    const int lo = int(std::ceil(center - support)), hi = int(std::floor(center + support));
    std::vector<double> w;
    double sum = 0;
    for (int s = lo; s <= hi; ++s) {
      const double v = lanczos3((double(s) - center) / stretch);
      w.push_back(v);
      sum += v;
    }
    t.first.push_back(lo);
    t.count.push_back(int(w.size()));
    t.offset.push_back(t.weights.size());
    for (double v : w) t.weights.push_back(float(v / sum));
  }
  return t;
}

}  // namespace

std::vector<float> resampleLanczos3(const std::vector<float>& src, int w, int h, int nc, int nw, int nh) {
  const Taps tx = makeTaps(w, nw), ty = makeTaps(h, nh);
  const size_t c = size_t(nc);
  // Horizontal: w×h → nw×h.
  std::vector<float> mid(size_t(nw) * size_t(h) * c);
  std::vector<double> acc(c);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < nw; ++x) {
      std::fill(acc.begin(), acc.end(), 0.0);
      const float* wt = &tx.weights[tx.offset[size_t(x)]];
      for (int k = 0; k < tx.count[size_t(x)]; ++k) {
        const int sx = std::clamp(tx.first[size_t(x)] + k, 0, w - 1);
        const float* px = &src[(size_t(y) * size_t(w) + size_t(sx)) * c];
        for (size_t ch = 0; ch < c; ++ch) acc[ch] += double(wt[k]) * double(px[ch]);
      }
      float* o = &mid[(size_t(y) * size_t(nw) + size_t(x)) * c];
      for (size_t ch = 0; ch < c; ++ch) o[ch] = float(acc[ch]);
    }
  // Vertical: nw×h → nw×nh.
  std::vector<float> out(size_t(nw) * size_t(nh) * c);
  for (int y = 0; y < nh; ++y) {
    const float* wt = &ty.weights[ty.offset[size_t(y)]];
    for (int x = 0; x < nw; ++x) {
      std::fill(acc.begin(), acc.end(), 0.0);
      for (int k = 0; k < ty.count[size_t(y)]; ++k) {
        const int sy = std::clamp(ty.first[size_t(y)] + k, 0, h - 1);
        const float* px = &mid[(size_t(sy) * size_t(nw) + size_t(x)) * c];
        for (size_t ch = 0; ch < c; ++ch) acc[ch] += double(wt[k]) * double(px[ch]);
      }
      float* o = &out[(size_t(y) * size_t(nw) + size_t(x)) * c];
      for (size_t ch = 0; ch < c; ++ch) o[ch] = float(acc[ch]);
    }
  }
  return out;
}

}  // namespace toonbake
