// `toolframe sim contact` (issue 9, paper 4 sec. 4.1 and Table 1; docs/tactile.md): the LWR 4+
// carries the flat 16 x 16 tactile array at its flange, touches an object and keeps the contact
// at the array's centre with a given pressure, by the tactile servo (P = diag(1, 1, 1, 0, 0, 0))
// through the prioritised solver. The contact is a foam layer computed on a 1 mm grid from the
// object's shape and applied to the pad in MuJoCo as a wrench; its loads, spread by the foam and
// read through the noisy array model and its bench calibration, are the tactile images the
// controller sees.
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

// `toolframe sim edge` (paper 4 sec. 4.4): a cable of unknown shape (a sinusoid of random
// amplitude and wavelength, 4 mm thick) lies on the table; the array, pressed onto it, keeps the
// imprint at its centre, aligned with its y axis and at the pressure, by the servo with
// P = diag(1, 1, 1, 0, 0, 1), while an external guidance twist moves it along its y axis.
struct EdgeOptions {
  std::filesystem::path robots_dir;
  double target_kpa = 0.5;
  double guidance_speed = 0.01;  // m/s along the sensor's y (V_ext)
  double duration_s = 25.0;      // after the contact
  double settle_s = 3.0;         // the errors are measured after this
  std::uint64_t seed = 1;        // the cable's shape and start, the sensor's noise
  double kp_position = 3.0, kp_pressure = 0.0015, kp_angle = 3.0;
};
struct EdgeSample {
  double time_s;
  Eigen::Vector2d sensor_xy;  // the sensor's centre in the table plane (base frame)
  double lateral_error_m;     // its distance to the cable's centre line
  double angle_error_deg;     // the sensor's y axis to the cable's tangent there
  double pressure_kpa;        // smoothed
  double along_m;             // the cable's arc length at the nearest point
};
struct EdgeResult {
  double amplitude_m = 0, wavelength_m = 0;
  double contact_time_s = -1;
  double lateral_mean_m = 0, lateral_p95_m = 0, lateral_max_m = 0;
  double angle_mean_deg = 0, angle_max_deg = 0;
  double pressure_error_rel = 0, pressure_std_rel = 0;
  double travelled_m = 0;              // along the cable after settling
  int contact_lost_cycles = 0;         // after settling
  std::vector<Eigen::Vector2d> cable;  // the centre line (base frame, table plane), every 5 mm
  std::vector<EdgeSample> trace;       // every control cycle (4 ms)
};
EdgeResult RunEdge(const EdgeOptions& options);

}  // namespace toolframe::sim
