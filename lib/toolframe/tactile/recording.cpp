#include "toolframe/tactile/recording.h"

#include "toolframe/core/error.h"

namespace toolframe::tactile {

Recording ReadRecording(const dataset::Manifest& m, const std::string& file,
                        const std::string& sensor, bool need_actions) {
  Recording rec;
  std::vector<std::string> tactile;
  for (const auto& [name, s] : m.sensors)
    if (s.type == dataset::SensorType::kTactile) tactile.push_back(name);
  if (tactile.empty()) throw InputError(file, "/sensors", "no tactile sensor");
  if (sensor.empty()) {
    if (tactile.size() > 1) {
      std::string names;
      for (const std::string& n : tactile) names += (names.empty() ? "" : ", ") + n;
      throw InputError(file, "/sensors",
                       "several tactile sensors (" + names + "): name one with --sensor");
    }
    rec.sensor = tactile.front();
  } else {
    const auto it = m.sensors.find(sensor);
    if (it == m.sensors.end() || it->second.type != dataset::SensorType::kTactile)
      throw InputError(file, "/sensors", "no tactile sensor named \"" + sensor + "\"");
    rec.sensor = sensor;
  }
  const std::size_t n = m.sensors.at(rec.sensor).layout.ValueCount();
  std::vector<const dataset::Frame*> frames;
  for (const dataset::Frame& f : m.frames)
    if (f.tactile.count(rec.sensor) > 0) frames.push_back(&f);
  if (frames.empty())
    throw InputError(file, "/frames", "no frame has readings of \"" + rec.sensor + "\"");
  const std::size_t d = need_actions ? frames.front()->action.size() : 0;
  rec.readings.resize(static_cast<Eigen::Index>(frames.size()), static_cast<Eigen::Index>(n));
  rec.actions.resize(static_cast<Eigen::Index>(frames.size()), static_cast<Eigen::Index>(d));
  for (std::size_t t = 0; t < frames.size(); ++t) {
    const dataset::Frame& f = *frames[t];
    const std::string pointer = "/frames/" + std::to_string(f.index);
    const std::vector<double>& r = f.tactile.at(rec.sensor);
    // The manifest reader checked the count; a Manifest built in code may not have.
    if (r.size() != n)
      throw InputError(file, pointer + "/tactile/" + rec.sensor,
                       std::to_string(r.size()) + " values, the layout has " + std::to_string(n));
    for (std::size_t i = 0; i < n; ++i)
      rec.readings(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(i)) = r[i];
    if (need_actions) {
      if (f.action.empty())
        throw InputError(file, pointer + "/action",
                         "missing: every frame with tactile readings needs the commanded action");
      if (f.action.size() != d)
        throw InputError(file, pointer + "/action",
                         std::to_string(f.action.size()) + " numbers, frame " +
                             std::to_string(frames.front()->index) + " has " + std::to_string(d));
      for (std::size_t k = 0; k < d; ++k)
        rec.actions(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(k)) = f.action[k];
    }
    rec.frame_ids.push_back(f.id);
  }
  return rec;
}

}  // namespace toolframe::tactile
