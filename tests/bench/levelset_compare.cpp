// toolframe_levelset_compare GREY.png INITIAL.png OUT.png [MU]: runs toolframe's Chan-Vese level
// set (paper 1's parameters, no constraints) from the initial contour and writes the final mask;
// prints "iterations <n> ms <t>" (the level set alone, image IO excluded). Used by
// scripts/compare_levelset.py against scikit-image's chan_vese.
#include <chrono>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "toolframe/levelset/chan_vese.h"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s GREY.png INITIAL.png OUT.png [MU]\n", argv[0]);
    return 2;
  }
  const cv::Mat grey = cv::imread(argv[1], cv::IMREAD_GRAYSCALE);
  const cv::Mat initial = cv::imread(argv[2], cv::IMREAD_GRAYSCALE);
  if (grey.empty() || initial.empty()) {
    std::fprintf(stderr, "error: cannot read %s or %s\n", argv[1], argv[2]);
    return 2;
  }
  toolframe::levelset::ChanVeseOptions options;
  if (argc > 4) options.mu = std::stod(argv[4]);
  try {
    const auto start = std::chrono::steady_clock::now();
    const toolframe::levelset::ChanVeseResult r =
        toolframe::levelset::ChanVese(grey, initial, options);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    cv::imwrite(argv[3], r.inside);
    std::printf("iterations %d ms %.3f\n", r.iterations, ms);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
