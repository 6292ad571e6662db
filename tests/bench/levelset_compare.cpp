// toolframe_levelset_compare GREY.png INITIAL.png OUT.png [--mu M] [--iterations N] [--reference]
//                            [--repeat R]
// Runs toolframe's Chan-Vese level set (paper 1's parameters, no constraints) from the initial
// contour and writes the final mask; prints "iterations <n> ms <t> converged <0|1>": t is the
// median over R calls (default 1) of the level set alone (image IO excluded). --iterations N:
// exactly N iterations (no convergence test); default: to convergence, at most 400.
// --reference: the straightforward scheme (ChanVeseReference) instead of the sparse one. The
// sparse scheme runs with full_outputs = false (the mask alone, as skimage's chan_vese returns).
// Used by scripts/compare_levelset.py against scikit-image's chan_vese.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "toolframe/levelset/chan_vese.h"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr,
                 "usage: %s GREY.png INITIAL.png OUT.png [--mu M] [--iterations N] "
                 "[--reference] [--repeat R]\n",
                 argv[0]);
    return 2;
  }
  const cv::Mat grey = cv::imread(argv[1], cv::IMREAD_GRAYSCALE);
  const cv::Mat initial = cv::imread(argv[2], cv::IMREAD_GRAYSCALE);
  if (grey.empty() || initial.empty()) {
    std::fprintf(stderr, "error: cannot read %s or %s\n", argv[1], argv[2]);
    return 2;
  }
  toolframe::levelset::ChanVeseOptions options;
  options.full_outputs = false;
  bool reference = false;
  int repeat = 1;
  try {
    for (int k = 4; k < argc; ++k) {
      const bool has_value = k + 1 < argc;
      if (std::strcmp(argv[k], "--mu") == 0 && has_value) {
        options.mu = std::stod(argv[++k]);
      } else if (std::strcmp(argv[k], "--iterations") == 0 && has_value) {
        options.max_iterations = std::stoi(argv[++k]);
        options.stable_iterations = options.max_iterations + 1;  // never tested
      } else if (std::strcmp(argv[k], "--repeat") == 0 && has_value) {
        repeat = std::max(1, std::stoi(argv[++k]));
      } else if (std::strcmp(argv[k], "--reference") == 0) {
        reference = true;
      } else {
        std::fprintf(stderr, "error: unknown argument %s\n", argv[k]);
        return 2;
      }
    }
    std::vector<double> times;
    toolframe::levelset::ChanVeseResult r;
    for (int k = 0; k < repeat; ++k) {
      const auto start = std::chrono::steady_clock::now();
      r = reference ? toolframe::levelset::ChanVeseReference(grey, initial, options)
                    : toolframe::levelset::ChanVese(grey, initial, options);
      times.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count());
    }
    std::nth_element(times.begin(), times.begin() + repeat / 2, times.end());
    cv::imwrite(argv[3], r.inside);
    std::printf("iterations %d ms %.3f converged %d\n", r.iterations,
                times[static_cast<std::size_t>(repeat / 2)], r.converged ? 1 : 0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
