// `toolframe sim contact` (issue 9, paper 4 sec. 4.1 and Table 1; docs/tactile.md): the LWR 4+
// carries the flat 16 x 16 tactile array at its flange, touches an object and keeps the contact
// at the array's centre with a given pressure, by the tactile servo (P = diag(1, 1, 1, 0, 0, 0))
// through the prioritised solver. The array's tactels are 256 small spheres in MuJoCo; their
// contact forces, spread by the foam, read through the noisy array model and its bench
// calibration, are the tactile images the controller sees.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace toolframe::sim {

// Paper 4 Table 1's objects: a rigid pen, a toy box of stiff foam, a soft ball.
enum class ContactObject { kRigidPen, kFoamBox, kSoftBall };
const char* ContactObjectName(ContactObject object);

struct ContactOptions {
  std::filesystem::path robots_dir;
  ContactObject object = ContactObject::kRigidPen;
  double target_kpa = 0.5;        // the pressure to keep (the linear range's middle)
  double servo_s = 25.0;          // simulated time after the contact is made
  double steady_s = 20.0;         // the statistics' window after the response (paper 4: 20 s)
  double approach_speed = 0.005;  // m/s along the array's normal until the first contact
  std::uint64_t seed = 1;         // the sensor's noise and the object's start offset
  double max_offset_m = 0.012;    // the contact starts this far off the centre (uniform direction)
  // Eq. (13)'s gains: position (per axis, 1/s), pressure (m/s per kPa, its integral per s).
  // The servo commands velocities, so the pressure loop already integrates: P alone has no
  // steady-state error on a fixed object; an integral (tried: 0.0002) only winds up during the
  // approach and lengthens the tail
  // (docs/tactile.md).
  double kp_position = 3.0, kd_position = 0.0;
  double kp_pressure = 0.0015, ki_pressure = 0.0, kd_pressure = 0.0;
};

struct ContactSample {
  double time_s;  // since the contact
  double pressure_kpa, smoothed_kpa;
  double cop_x_tactel, cop_y_tactel;  // from the centre
  double force_n;
  int area_tactels;
};

struct ContactResult {
  std::string object;
  double contact_time_s = -1;                  // the approach's length
  double pressure_response_s = -1;             // until the smoothed pressure stays within 5 %
  double position_response_s = -1;             // until the COP stays within 0.2 tactel (1 mm)
  double steady_error_kpa = 0;                 // mean (p - p*) over the steady window
  double steady_std_kpa = 0;                   // its standard deviation (smoothed pressure)
  double steady_cop_error_tactel[2] = {0, 0};  // mean COP x, y over the window
  double steady_cop_std_tactel[2] = {0, 0};
  double max_pressure_kpa = 0;       // after the contact
  int contact_lost_cycles = 0;       // control cycles without a contact after the first
  double window_s = 0;               // the steady window actually available
  std::vector<ContactSample> trace;  // every control cycle (4 ms)
};

// Throws InputError when the model cannot be loaded, std::invalid_argument for bad options.
ContactResult RunContact(const ContactOptions& options);

}  // namespace toolframe::sim
