// Camera builders shared by the camera tests.
#pragma once

#include <utility>
#include <vector>

#include "toolframe/camera/pinhole.h"

namespace toolframe::camera::testing {

// A 640x480 pinhole camera (the size every camera test uses).
inline PinholeCamera Camera(double fx, double fy, double cx, double cy,
                            std::vector<double> d = {}) {
  PinholeCamera camera;
  camera.width_px = 640;
  camera.height_px = 480;
  camera.fx_px = fx;
  camera.fy_px = fy;
  camera.cx_px = cx;
  camera.cy_px = cy;
  camera.distortion = std::move(d);
  return camera;
}

}  // namespace toolframe::camera::testing
