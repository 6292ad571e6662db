// A tactile recording out of a dataset (docs/dataset-format.md: a `tactile` sensor, per-frame
// readings and the commanded `action`) as matrices, for learning (paper 1 sec. 5) and replay.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "toolframe/dataset/manifest.h"

namespace toolframe::tactile {

struct Recording {
  std::string sensor;                  // the tactile sensor's name
  std::vector<std::string> frame_ids;  // the frames carrying its readings, in order
  Eigen::MatrixXd readings;            // T x n (n: the layout's value count)
  Eigen::MatrixXd actions;             // T x d, or T x 0 when not asked for
};

// The frames with readings of `sensor` (empty: the dataset's only tactile sensor). With
// `need_actions` every such frame must give an `action` of the same length as the first.
// InputError(file, pointer, reason) names the manifest and the frame: no tactile sensor, an
// ambiguous or unknown sensor, no frame with its readings, a missing or mis-sized action.
Recording ReadRecording(const dataset::Manifest& manifest, const std::string& manifest_file,
                        const std::string& sensor, bool need_actions);

}  // namespace toolframe::tactile
