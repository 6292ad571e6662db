// Rays against the robot hand's body (the manifest's robot.hand_shapes, a toolframe extension):
// used by the motion-tip detector (candidates on the hand are dropped) and the stereo-tip detector
// (a bit whose visible part ends at the hand is partly hidden by it). Eigen only.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "toolframe/core/rigid3.h"
#include "toolframe/dataset/manifest.h"

namespace toolframe::dataset {

// The distance from the camera's centre along the ray `ray_in_camera` (any length) at which it
// first enters one of `shapes` (in the hand frame), each grown by `margin_m`; +infinity when it
// meets none in front of the camera. Boxes: the exact slab entry. Capsules: the entry into the
// sphere around the segment's point nearest the ray, a lower bound on the capsule's entry that
// is exact where the ray passes an end cap or crosses the segment at right angles.
double RayToHandShapes(const Rigid3& camera_from_hand, const Eigen::Vector3d& ray_in_camera,
                       const std::vector<HandShape>& shapes, double margin_m);

}  // namespace toolframe::dataset
