// Downscaling float images, our own separable code: a 2×2 box halving step
// and a lanczos3 resample. OpenImageIO's 2-D ImageBuf resize took ~45 % of a
// FlightHelmet bake (docs/benchmarks.md, Toon materials); separable passes over plain
// arrays do the same filtering in a fraction of the time, with the same
// result on every machine (no threads, fixed operation order).
#pragma once

#include <vector>

namespace toonbake {

// w×h×channels → ceil(w/2)×ceil(h/2): each output pixel averages the 2×2
// (at odd edges 2×1, 1×2 or 1×1) source pixels it covers.
std::vector<float> halveBox(const std::vector<float>& src, int width, int height, int channels);

// w×h×channels → nw×nh with the lanczos3 kernel, widened by the reduction
// factor when downscaling (so it low-passes), weights normalised per output
// pixel, edges clamped.
std::vector<float> resampleLanczos3(const std::vector<float>& src, int width, int height, int channels, int newWidth,
                                    int newHeight);

}  // namespace toonbake
