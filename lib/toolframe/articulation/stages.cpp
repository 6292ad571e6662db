#include "toolframe/articulation/stages.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/features/normal_3d.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <numeric>
#include <tuple>

#include "toolframe/core/error.h"
#include "toolframe/core/numbers.h"

namespace toolframe::articulation {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

bool Finite(const Eigen::Vector3f& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
}

double DistanceToSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

}  // namespace

bool HandBox::Contains(const Eigen::Vector3d& p, double padding_m) const {
  return (p.array() >= min_m.array() - padding_m).all() &&
         (p.array() <= max_m.array() + padding_m).all();
}

std::vector<std::uint8_t> ToolMask(const dataset::OrganizedCloud& cloud,
                                   const Rigid3& camera_from_hand,
                                   const std::optional<Eigen::Vector3d>& contact_in_camera,
                                   const std::optional<Eigen::Vector3d>& effector_in_camera,
                                   const CropOptions& options) {
  const std::size_t n = cloud.points_in_camera.size();
  std::vector<std::uint8_t> mask(n, 0);
  const Rigid3 hand_from_camera = camera_from_hand.Inverse();
  const Eigen::Matrix3f r = hand_from_camera.RotationMatrix().cast<float>();
  const Eigen::Vector3f t = hand_from_camera.translation.cast<float>();
  // The mesh samples' k-d tree (built once per call; a few thousand points).
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  HandBox mesh_box{Eigen::Vector3d::Constant(1e9), Eigen::Vector3d::Constant(-1e9)};
  if (!options.self_mesh_samples.empty()) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr samples(new pcl::PointCloud<pcl::PointXYZ>);
    for (const Eigen::Vector3f& s : options.self_mesh_samples) {
      samples->push_back(pcl::PointXYZ(s.x(), s.y(), s.z()));
      mesh_box.min_m = mesh_box.min_m.cwiseMin(s.cast<double>());
      mesh_box.max_m = mesh_box.max_m.cwiseMax(s.cast<double>());
    }
    tree.setInputCloud(samples);
  }
  const bool finger = options.finger_radius_m > 0 && contact_in_camera.has_value();
  const Eigen::Vector3d finger_a = finger ? *contact_in_camera : Eigen::Vector3d::Zero();
  const Eigen::Vector3d finger_b = finger && effector_in_camera ? *effector_in_camera : finger_a;
  std::vector<int> index(1);
  std::vector<float> distance2(1);
  const float padding2 = static_cast<float>(options.self_padding_m * options.self_padding_m);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& pc = cloud.points_in_camera[i];
    if (!Finite(pc)) continue;
    const Eigen::Vector3d ph = (r * pc + t).cast<double>();
    if (!options.roi.Contains(ph)) {
      mask[i] = 3;  // outside the region, for the leak test below
      continue;
    }
    bool robot = false;
    for (const HandBox& b : options.self_boxes)
      robot = robot || b.Contains(ph, options.self_padding_m);
    if (!robot && !options.self_mesh_samples.empty() &&
        mesh_box.Contains(ph, options.self_padding_m)) {
      const pcl::PointXYZ q(static_cast<float>(ph.x()), static_cast<float>(ph.y()),
                            static_cast<float>(ph.z()));
      robot = tree.nearestKSearch(q, 1, index, distance2) > 0 && distance2[0] <= padding2;
    }
    if (!robot && finger)
      robot = DistanceToSegment(pc.cast<double>(), finger_a, finger_b) < options.finger_radius_m;
    mask[i] = robot ? 2 : 1;  // 2: the robot's, for the attachment test below
  }
  // Connected components on the grid; drop the small ones. When the self-filter removed anything,
  // the tool is what is attached to the robot: keep the components that touch a robot pixel
  // (4-neighbours within attach_m in depth), then those within join_m (3D) of a kept one.
  if (options.min_component_points > 1 && cloud.organized()) {
    const int w = cloud.width, h = cloud.height;
    std::vector<int> label(n, -1);
    std::vector<std::vector<int>> components;
    std::vector<bool> touches;
    std::vector<int> leaks;  // pixels continuing (in depth) into points outside the region
    std::deque<int> queue;
    for (int start = 0; start < static_cast<int>(n); ++start) {
      if (mask[static_cast<std::size_t>(start)] != 1 || label[static_cast<std::size_t>(start)] >= 0)
        continue;
      const int id = static_cast<int>(components.size());
      components.emplace_back();
      touches.push_back(false);
      leaks.push_back(0);
      std::vector<int>& members = components.back();
      queue.push_back(start);
      label[static_cast<std::size_t>(start)] = id;
      while (!queue.empty()) {
        const int i = queue.front();
        queue.pop_front();
        members.push_back(i);
        const int x = i % w, y = i / w;
        const float z = cloud.points_in_camera[static_cast<std::size_t>(i)].z();
        const int nx[4] = {x + 1, x - 1, x, x}, ny[4] = {y, y, y + 1, y - 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || ny[k] < 0 || nx[k] >= w || ny[k] >= h) continue;
          const auto uj = static_cast<std::size_t>(ny[k] * w + nx[k]);
          const float dz = std::abs(cloud.points_in_camera[uj].z() - z);
          if (mask[uj] == 2) {
            touches.back() = touches.back() || dz < options.attach_m;
            continue;
          }
          if (mask[uj] == 3) {
            leaks.back() += dz < options.max_depth_jump_m ? 1 : 0;
            continue;
          }
          if (mask[uj] != 1 || label[uj] >= 0 || dz > options.max_depth_jump_m) continue;
          label[uj] = id;
          queue.push_back(static_cast<int>(uj));
        }
      }
    }
    std::vector<bool> keep(components.size(), false);
    bool any_touch = false;
    // A surface that continues beyond the region is background (a held tool lies inside it).
    std::vector<bool> eligible(components.size());
    for (std::size_t c = 0; c < components.size(); ++c) {
      eligible[c] =
          static_cast<int>(components[c].size()) >= options.min_component_points &&
          leaks[c] <= options.max_leak_fraction * static_cast<double>(components[c].size());
    }
    for (std::size_t c = 0; c < components.size(); ++c) {
      keep[c] = eligible[c] && touches[c];
      any_touch = any_touch || keep[c];
    }
    if (!any_touch) {
      for (std::size_t c = 0; c < components.size(); ++c) keep[c] = eligible[c];
    } else {
      const float attach2 = static_cast<float>(options.join_m * options.join_m);
      for (bool grew = true; grew;) {
        grew = false;
        for (std::size_t c = 0; c < components.size(); ++c) {
          if (keep[c] || !eligible[c]) continue;
          bool near = false;
          for (std::size_t a = 0; a < components.size() && !near; ++a) {
            if (!keep[a]) continue;
            for (std::size_t i = 0; i < components[c].size() && !near; i += 3) {
              const Eigen::Vector3f& p =
                  cloud.points_in_camera[static_cast<std::size_t>(components[c][i])];
              for (std::size_t j = 0; j < components[a].size(); j += 3) {
                if ((cloud.points_in_camera[static_cast<std::size_t>(components[a][j])] - p)
                        .squaredNorm() < attach2) {
                  near = true;
                  break;
                }
              }
            }
          }
          if (near) keep[c] = grew = true;
        }
      }
    }
    for (std::size_t c = 0; c < components.size(); ++c) {
      if (!keep[c]) {
        for (int i : components[c]) mask[static_cast<std::size_t>(i)] = 0;
      }
    }
  }
  for (std::uint8_t& m : mask) m = m == 1 ? 1 : 0;
  return mask;
}

std::vector<Eigen::Vector3f> SampleMeshSurface(const std::string& mesh_file, double spacing_m,
                                               double scale) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(mesh_file, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  if (scene == nullptr || scene->mNumMeshes == 0) {
    throw InputError(mesh_file, "",
                     std::string("cannot read the mesh: ") + importer.GetErrorString());
  }
  if (!(spacing_m > 0) || !(scale > 0))
    throw InputError(mesh_file, "", "spacing and scale must be > 0");
  std::vector<Eigen::Vector3f> out;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      Eigen::Vector3d v[3];
      for (int k = 0; k < 3; ++k) {
        const aiVector3D& a = mesh->mVertices[face.mIndices[k]];
        v[k] = scale * Eigen::Vector3d(a.x, a.y, a.z);
      }
      // A barycentric grid fine enough that neighbours are about `spacing_m` apart.
      const double longest =
          std::max({(v[1] - v[0]).norm(), (v[2] - v[1]).norm(), (v[0] - v[2]).norm()});
      const int steps = std::clamp(static_cast<int>(std::ceil(longest / spacing_m)), 1, 2000);
      for (int i = 0; i <= steps; ++i) {
        for (int j = 0; i + j <= steps; ++j) {
          const double a = static_cast<double>(i) / steps, b = static_cast<double>(j) / steps;
          out.push_back((v[0] + a * (v[1] - v[0]) + b * (v[2] - v[0])).cast<float>());
        }
      }
    }
  }
  if (out.empty()) throw InputError(mesh_file, "", "the mesh has no triangles");
  return out;
}

std::string NormalMethodName(NormalMethod method) {
  switch (method) {
    case NormalMethod::kIntegralAverage3dGradient:
      return "integral-3d-gradient";
    case NormalMethod::kIntegralCovariance:
      return "integral-covariance";
    case NormalMethod::kIntegralAverageDepthChange:
      return "integral-depth-change";
    case NormalMethod::kKdTree:
      return "kdtree";
  }
  return "?";
}

std::optional<NormalMethod> ParseNormalMethod(const std::string& name) {
  for (NormalMethod m :
       {NormalMethod::kIntegralAverage3dGradient, NormalMethod::kIntegralCovariance,
        NormalMethod::kIntegralAverageDepthChange, NormalMethod::kKdTree}) {
    if (NormalMethodName(m) == name) return m;
  }
  return std::nullopt;
}

std::vector<Eigen::Vector3f> EstimateNormals(const dataset::OrganizedCloud& cloud,
                                             const std::vector<std::uint8_t>& mask,
                                             const NormalOptions& options) {
  const std::size_t n = cloud.points_in_camera.size();
  const Eigen::Vector3f nan = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  std::vector<Eigen::Vector3f> out(n, nan);
  auto orient = [](const Eigen::Vector3f& p, Eigen::Vector3f normal) {
    if (normal.dot(p) > 0) normal = -normal;
    return normal;
  };
  if (options.method == NormalMethod::kKdTree) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr points(new pcl::PointCloud<pcl::PointXYZ>);
    std::vector<std::size_t> where;
    for (std::size_t i = 0; i < n; ++i) {
      if (!mask[i] || !Finite(cloud.points_in_camera[i])) continue;
      const Eigen::Vector3f& p = cloud.points_in_camera[i];
      points->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
      where.push_back(i);
    }
    if (points->size() < 3) return out;
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    ne.setSearchMethod(tree);
    ne.setRadiusSearch(options.kdtree_radius_m);
    ne.setInputCloud(points);
    pcl::PointCloud<pcl::Normal> normals;
    ne.compute(normals);
    for (std::size_t k = 0; k < where.size(); ++k) {
      const pcl::Normal& q = normals[k];
      const Eigen::Vector3f v(q.normal_x, q.normal_y, q.normal_z);
      if (Finite(v) && v.norm() > 0.5f)
        out[where[k]] = orient(cloud.points_in_camera[where[k]], v.normalized());
    }
    return out;
  }
  if (!cloud.organized()) return out;
  // The mask's bounding rectangle, grown by the smoothing window.
  int x0 = 0, y0 = 0, x1 = cloud.width - 1, y1 = cloud.height - 1;
  if (options.crop_to_mask) {
    x0 = cloud.width, y0 = cloud.height, x1 = -1, y1 = -1;
    for (int y = 0; y < cloud.height; ++y) {
      for (int x = 0; x < cloud.width; ++x) {
        if (!mask[static_cast<std::size_t>(y * cloud.width + x)]) continue;
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    }
    if (x1 < 0) return out;
    const int margin = static_cast<int>(std::ceil(options.smoothing_px)) + 2;
    x0 = std::max(0, x0 - margin), y0 = std::max(0, y0 - margin);
    x1 = std::min(cloud.width - 1, x1 + margin), y1 = std::min(cloud.height - 1, y1 + margin);
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr sub(new pcl::PointCloud<pcl::PointXYZ>);
  sub->width = static_cast<std::uint32_t>(x1 - x0 + 1);
  sub->height = static_cast<std::uint32_t>(y1 - y0 + 1);
  sub->is_dense = false;
  sub->points.resize(static_cast<std::size_t>(sub->width) * sub->height);
  const float qnan = std::numeric_limits<float>::quiet_NaN();
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const std::size_t i = static_cast<std::size_t>(y * cloud.width + x);
      const Eigen::Vector3f& p = cloud.points_in_camera[i];
      pcl::PointXYZ& q =
          sub->points[static_cast<std::size_t>((y - y0) * static_cast<int>(sub->width) + (x - x0))];
      // Only the tool's points: the robot's and the background's do not blend into its normals.
      if (mask[i] && Finite(p)) {
        q = pcl::PointXYZ(p.x(), p.y(), p.z());
      } else {
        q = pcl::PointXYZ(qnan, qnan, qnan);
      }
    }
  }
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  switch (options.method) {
    case NormalMethod::kIntegralAverage3dGradient:
      ne.setNormalEstimationMethod(ne.AVERAGE_3D_GRADIENT);
      break;
    case NormalMethod::kIntegralCovariance:
      ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
      break;
    case NormalMethod::kIntegralAverageDepthChange:
      ne.setNormalEstimationMethod(ne.AVERAGE_DEPTH_CHANGE);
      break;
    case NormalMethod::kKdTree:
      break;
  }
  ne.setMaxDepthChangeFactor(static_cast<float>(options.max_depth_change_factor));
  ne.setNormalSmoothingSize(static_cast<float>(options.smoothing_px));
  ne.setInputCloud(sub);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const std::size_t i = static_cast<std::size_t>(y * cloud.width + x);
      if (!mask[i]) continue;
      const pcl::Normal& q =
          normals
              .points[static_cast<std::size_t>((y - y0) * static_cast<int>(sub->width) + (x - x0))];
      const Eigen::Vector3f v(q.normal_x, q.normal_y, q.normal_z);
      if (Finite(v) && v.norm() > 0.5f) out[i] = orient(cloud.points_in_camera[i], v.normalized());
    }
  }
  return out;
}

int NormalHistogram::BinOf(const Eigen::Vector3f& n) const {
  if (!Finite(n)) return -1;
  auto bin = [&](float c) {
    return std::clamp(static_cast<int>(std::floor((c + 1.0f) * 0.5f * static_cast<float>(bins))), 0,
                      bins - 1);
  };
  return bin(n.y()) * bins + bin(n.x());
}

NormalHistogram BuildNormalHistogram(const std::vector<Eigen::Vector3f>& normals,
                                     const std::vector<std::uint8_t>& mask, int bins) {
  NormalHistogram h;
  h.bins = std::max(1, bins);
  h.counts.assign(static_cast<std::size_t>(h.bins * h.bins), 0);
  for (std::size_t i = 0; i < normals.size(); ++i) {
    if (!mask[i]) continue;
    const int b = h.BinOf(normals[i]);
    if (b < 0) continue;
    ++h.counts[static_cast<std::size_t>(b)];
    ++h.total;
  }
  return h;
}

std::vector<Part> SegmentParts(const std::vector<Eigen::Vector3f>& normals,
                               const std::vector<std::uint8_t>& mask,
                               const NormalHistogram& histogram, const ClusterOptions& options) {
  const int nb = histogram.bins, bins = nb * nb;
  const int floor_count =
      std::max(1, static_cast<int>(std::ceil(options.min_bin_fraction * histogram.total)));
  // Watershed over the bins: in descending count, each bin joins its highest labelled neighbour; a
  // bin with none starts a blob (a local maximum).
  std::vector<int> order(static_cast<std::size_t>(bins));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return histogram.counts[static_cast<std::size_t>(a)] >
           histogram.counts[static_cast<std::size_t>(b)];
  });
  std::vector<int> blob(static_cast<std::size_t>(bins), -1);
  std::vector<int> peak;  // per blob, its peak's count
  std::vector<int> mass;
  for (int b : order) {
    const int c = histogram.counts[static_cast<std::size_t>(b)];
    if (c < floor_count) break;
    int best = -1, best_count = -1;
    const int bx = b % nb, by = b / nb;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = bx + dx, y = by + dy;
        if ((dx == 0 && dy == 0) || x < 0 || y < 0 || x >= nb || y >= nb) continue;
        const int j = y * nb + x;
        if (blob[static_cast<std::size_t>(j)] >= 0 &&
            histogram.counts[static_cast<std::size_t>(j)] > best_count) {
          best = blob[static_cast<std::size_t>(j)];
          best_count = histogram.counts[static_cast<std::size_t>(j)];
        }
      }
    }
    if (best < 0) {
      best = static_cast<int>(peak.size());
      peak.push_back(c);
      mass.push_back(0);
    }
    blob[static_cast<std::size_t>(b)] = best;
    mass[static_cast<std::size_t>(best)] += c;
  }
  // Merge blobs without a valley between them: the saddle (the highest min(count) over adjacent
  // bin pairs across the two) at least half the lower peak.
  const int nblobs = static_cast<int>(peak.size());
  std::vector<int> parent(static_cast<std::size_t>(nblobs));
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> root = [&](int a) {
    return parent[static_cast<std::size_t>(a)] == a
               ? a
               : parent[static_cast<std::size_t>(a)] = root(parent[static_cast<std::size_t>(a)]);
  };
  std::vector<int> saddle(static_cast<std::size_t>(nblobs * nblobs), 0);
  for (int b = 0; b < bins; ++b) {
    const int lb = blob[static_cast<std::size_t>(b)];
    if (lb < 0) continue;
    const int bx = b % nb, by = b / nb;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = bx + dx, y = by + dy;
        if (x < 0 || y < 0 || x >= nb || y >= nb) continue;
        const int lj = blob[static_cast<std::size_t>(y * nb + x)];
        if (lj < 0 || lj == lb) continue;
        const int m = std::min(histogram.counts[static_cast<std::size_t>(b)],
                               histogram.counts[static_cast<std::size_t>(y * nb + x)]);
        int& s = saddle[static_cast<std::size_t>(lb * nblobs + lj)];
        s = std::max(s, m);
      }
    }
  }
  // Persistence order: the highest saddles first; a merged blob's peak is its higher one, so a
  // small blob between two large ones joins one of them without bridging the two.
  std::vector<std::tuple<int, int, int>> pairs;  // (saddle, a, b)
  for (int a = 0; a < nblobs; ++a) {
    for (int b = a + 1; b < nblobs; ++b) {
      const int s = std::max(saddle[static_cast<std::size_t>(a * nblobs + b)],
                             saddle[static_cast<std::size_t>(b * nblobs + a)]);
      if (s > 0) pairs.emplace_back(s, a, b);
    }
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const auto& x, const auto& y) { return std::get<0>(x) > std::get<0>(y); });
  std::vector<int> root_peak = peak;
  for (const auto& [s, a, b] : pairs) {
    const int ra = root(a), rb = root(b);
    if (ra == rb) continue;
    const int pa = root_peak[static_cast<std::size_t>(ra)],
              pb = root_peak[static_cast<std::size_t>(rb)];
    if (2 * s >= std::min(pa, pb)) {
      const int keep = pa >= pb ? ra : rb, gone = pa >= pb ? rb : ra;
      parent[static_cast<std::size_t>(gone)] = keep;
      root_peak[static_cast<std::size_t>(keep)] = std::max(pa, pb);
    }
  }
  // The merged blobs' masses; keep the two largest with enough points.
  std::vector<int> merged_mass(static_cast<std::size_t>(nblobs), 0);
  for (int a = 0; a < nblobs; ++a)
    merged_mass[static_cast<std::size_t>(root(a))] += mass[static_cast<std::size_t>(a)];
  std::vector<int> roots;
  for (int a = 0; a < nblobs; ++a) {
    if (root(a) == a && merged_mass[static_cast<std::size_t>(a)] >= options.min_points)
      roots.push_back(a);
  }
  std::sort(roots.begin(), roots.end(), [&](int a, int b) {
    return merged_mass[static_cast<std::size_t>(a)] > merged_mass[static_cast<std::size_t>(b)];
  });
  if (static_cast<int>(roots.size()) > options.max_parts)
    roots.resize(static_cast<std::size_t>(options.max_parts));
  std::vector<Part> parts(roots.size());
  if (parts.empty()) return parts;
  std::vector<int> part_of_bin(static_cast<std::size_t>(bins), -1);
  for (int b = 0; b < bins; ++b) {
    const int lb = blob[static_cast<std::size_t>(b)];
    if (lb < 0) continue;
    for (std::size_t p = 0; p < roots.size(); ++p) {
      if (root(lb) == roots[p]) {
        part_of_bin[static_cast<std::size_t>(b)] = static_cast<int>(p);
        parts[p].bins.push_back(b);
      }
    }
  }
  // Back-project, then refine: every point to the nearer mean normal.
  std::vector<int> assign(normals.size(), -1);
  for (std::size_t i = 0; i < normals.size(); ++i) {
    if (!mask[i]) continue;
    const int b = histogram.BinOf(normals[i]);
    if (b >= 0) assign[i] = part_of_bin[static_cast<std::size_t>(b)];
  }
  const double cos_max = std::cos(options.max_point_deg * kDeg);
  std::vector<Eigen::Vector3d> means(parts.size());
  auto update_means = [&]() {
    std::vector<Eigen::Vector3d> sum(parts.size(), Eigen::Vector3d::Zero());
    for (std::size_t i = 0; i < normals.size(); ++i) {
      if (assign[i] >= 0) sum[static_cast<std::size_t>(assign[i])] += normals[i].cast<double>();
    }
    for (std::size_t p = 0; p < parts.size(); ++p)
      means[p] = sum[p].norm() > 0 ? sum[p].normalized() : Eigen::Vector3d::UnitZ();
  };
  update_means();
  // Parts whose mean normals are closer than merge_deg become one (the later into the earlier);
  // the points' assignments follow. True when any merged.
  const double cos_merge = std::cos(options.merge_deg * kDeg);
  auto merge_close = [&]() {
    bool any = false;
    for (std::size_t a = 0; a < parts.size(); ++a) {
      for (std::size_t b = a + 1; b < parts.size();) {
        if (means[a].dot(means[b]) <= cos_merge) {
          ++b;
          continue;
        }
        parts[a].bins.insert(parts[a].bins.end(), parts[b].bins.begin(), parts[b].bins.end());
        for (int& x : assign) {
          if (x == static_cast<int>(b))
            x = static_cast<int>(a);
          else if (x > static_cast<int>(b))
            --x;
        }
        parts.erase(parts.begin() + static_cast<std::ptrdiff_t>(b));
        means.erase(means.begin() + static_cast<std::ptrdiff_t>(b));
        any = true;
      }
    }
    return any;
  };
  for (int it = 0; it < options.refine_iterations; ++it) {
    merge_close();
    for (std::size_t i = 0; i < normals.size(); ++i) {
      assign[i] = -1;
      if (!mask[i] || !Finite(normals[i])) continue;
      const Eigen::Vector3d v = normals[i].cast<double>();
      int best = -1;
      double best_dot = cos_max;
      for (std::size_t p = 0; p < parts.size(); ++p) {
        const double d = v.dot(means[p]);
        if (d >= best_dot) best = static_cast<int>(p), best_dot = d;
      }
      assign[i] = best;
    }
    update_means();
  }
  if (merge_close()) update_means();
  for (std::size_t i = 0; i < normals.size(); ++i) {
    if (assign[i] >= 0)
      parts[static_cast<std::size_t>(assign[i])].points.push_back(static_cast<int>(i));
  }
  for (std::size_t p = 0; p < parts.size(); ++p) parts[p].mean_normal = means[p];
  std::vector<Part> kept;
  for (Part& p : parts) {
    if (static_cast<int>(p.points.size()) >= options.min_points) kept.push_back(std::move(p));
  }
  std::sort(kept.begin(), kept.end(),
            [](const Part& a, const Part& b) { return a.points.size() > b.points.size(); });
  return kept;
}

std::optional<Plane> FitPlane(const dataset::OrganizedCloud& cloud, const std::vector<int>& points,
                              int iterations) {
  std::vector<Eigen::Vector3f> p;
  p.reserve(points.size());
  for (int i : points) p.push_back(cloud.points_in_camera[static_cast<std::size_t>(i)]);
  return FitPlane(p, iterations);
}

std::optional<Plane> FitPlane(const std::vector<Eigen::Vector3f>& points, int iterations) {
  if (points.size() < 3) return std::nullopt;
  std::vector<double> weight(points.size(), 1.0);
  Plane plane;
  for (int it = 0; it <= iterations; ++it) {
    double wsum = 0;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < points.size(); ++k) {
      wsum += weight[k];
      mean += weight[k] * points[k].cast<double>();
    }
    if (wsum <= 0) return std::nullopt;
    mean /= wsum;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < points.size(); ++k) {
      const Eigen::Vector3d d = points[k].cast<double>() - mean;
      cov += weight[k] * d * d.transpose();
    }
    cov /= wsum;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    const Eigen::Vector3d ev = es.eigenvalues();
    if (!(ev(1) > 1e-12)) return std::nullopt;  // collinear
    Eigen::Vector3d normal = es.eigenvectors().col(0);
    if (normal.dot(mean) > 0) normal = -normal;  // toward the camera
    plane.normal = normal;
    plane.centroid = mean;
    plane.offset_m = normal.dot(mean);
    // Residuals, the robust scale, the weights.
    std::vector<double> res(points.size());
    for (std::size_t k = 0; k < points.size(); ++k) {
      res[k] = std::abs(normal.dot(points[k].cast<double>()) - plane.offset_m);
    }
    std::vector<double> sorted = res;
    std::nth_element(sorted.begin(),
                     sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double mad = sorted[sorted.size() / 2];
    const double c = std::max(3.0 * 1.4826 * mad, 0.001);
    double ss = 0;
    int inliers = 0;
    for (std::size_t k = 0; k < points.size(); ++k) {
      const double u = res[k] / c;
      weight[k] = u < 1 ? (1 - u * u) * (1 - u * u) : 0.0;
      if (u < 1) ss += res[k] * res[k], ++inliers;
    }
    plane.inliers = inliers;
    plane.rms_m = inliers > 0 ? std::sqrt(ss / inliers) : 0.0;
    const double extent2 = 0.5 * (ev(1) + ev(2));
    plane.normal_sigma_rad =
        std::max(plane.rms_m, 1e-4) / std::sqrt(std::max(1, inliers) * extent2);
  }
  if (plane.inliers < 3) return std::nullopt;
  return plane;
}

Plane TransformPlane(const Rigid3& b_from_a, const Plane& plane_in_a) {
  Plane p = plane_in_a;
  p.normal = b_from_a.rotation * plane_in_a.normal;
  p.centroid = b_from_a * plane_in_a.centroid;
  p.offset_m = p.normal.dot(p.centroid);
  return p;
}

namespace {

// The smallest arc (mod pi) containing all the normals' directions projected on the plane
// perpendicular to k.
double SpreadDeg(const std::vector<const Plane*>& planes, const std::vector<double>& weight,
                 const Eigen::Vector3d& k) {
  Eigen::Vector3d u = k.unitOrthogonal(), v = k.cross(u);
  std::vector<double> angles;
  for (std::size_t i = 0; i < planes.size(); ++i) {
    if (weight[i] <= 0) continue;
    double a = std::atan2(planes[i]->normal.dot(v), planes[i]->normal.dot(u));
    a = std::fmod(a + 2 * kPi, kPi);
    angles.push_back(a);
  }
  if (angles.size() < 2) return 0.0;
  std::sort(angles.begin(), angles.end());
  double gap = angles.front() + kPi - angles.back();
  for (std::size_t i = 1; i < angles.size(); ++i) gap = std::max(gap, angles[i] - angles[i - 1]);
  return (kPi - gap) / kDeg;
}

}  // namespace

HingeAxis HingeFromPlanes(const std::vector<Plane>& flap_planes,
                          const std::vector<Plane>& direction_planes, const Eigen::Vector3d& near,
                          const AxisOptions& options) {
  HingeAxis axis;
  std::vector<const Plane*> all;
  for (const Plane& p : flap_planes) all.push_back(&p);
  for (const Plane& p : direction_planes) all.push_back(&p);
  const std::size_t nflap = flap_planes.size();
  if (nflap < 2) return axis;
  auto sigma_n = [](const Plane& p) { return std::max(p.normal_sigma_rad, 0.2 * kDeg); };
  std::vector<double> robust(all.size(), 1.0);
  Eigen::Vector3d k = Eigen::Vector3d::UnitY();
  // A consensus start (planes wrongly segmented early in a sweep must not seed the fit): the
  // cross product of plane pairs at least min_spread apart that most planes' normals are
  // perpendicular to (within max(3 sigma, 1 degree)); at most ~2000 pairs, evenly strided.
  {
    const std::size_t n = all.size();
    const std::size_t total = n * (n - 1) / 2;
    const std::size_t stride = std::max<std::size_t>(1, total / 2000);
    const double min_sin = std::sin(options.min_spread_deg * 3.14159265358979323846 / 180.0);
    double best_score = -1;
    std::size_t pair = 0;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j, ++pair) {
        if (pair % stride != 0) continue;
        const Eigen::Vector3d c = all[i]->normal.cross(all[j]->normal);
        if (c.norm() < min_sin) continue;
        const Eigen::Vector3d kc = c.normalized();
        double score = 0;
        for (std::size_t l = 0; l < n; ++l) {
          const double tol = std::max(3 * sigma_n(*all[l]), 1.0 * 3.14159265358979323846 / 180.0);
          score += std::abs(all[l]->normal.dot(kc)) < std::sin(tol) ? 1.0 : 0.0;
        }
        if (score > best_score) best_score = score, k = kc;
      }
    }
    if (best_score > 0) {
      for (std::size_t l = 0; l < n; ++l) {
        const double tol = std::max(3 * sigma_n(*all[l]), 1.0 * 3.14159265358979323846 / 180.0);
        robust[l] = std::abs(all[l]->normal.dot(k)) < std::sin(tol) ? 1.0 : 0.0;
      }
    }
  }
  for (int it = 0; it <= options.iterations; ++it) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < all.size(); ++i) {
      const double w = robust[i] / (sigma_n(*all[i]) * sigma_n(*all[i]));
      m += w * all[i]->normal * all[i]->normal.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m);
    k = es.eigenvectors().col(0);
    // Residuals n . k in units of each plane's sigma; Tukey at 4.685 of a robust scale >= 1.
    std::vector<double> r(all.size());
    for (std::size_t i = 0; i < all.size(); ++i)
      r[i] = std::abs(all[i]->normal.dot(k)) / sigma_n(*all[i]);
    std::vector<double> s = r;
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2), s.end());
    const double scale = std::max(1.0, 1.4826 * s[s.size() / 2]);
    for (std::size_t i = 0; i < all.size(); ++i) {
      const double u = r[i] / (4.685 * scale);
      robust[i] = u < 1 ? (1 - u * u) * (1 - u * u) : 0.0;
    }
  }
  // Keep a stable sign: toward the previous convention's +y is arbitrary; callers fix the sign.
  std::vector<const Plane*> flaps(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(nflap));
  std::vector<double> flap_weight(robust.begin(),
                                  robust.begin() + static_cast<std::ptrdiff_t>(nflap));
  axis.direction = k;
  axis.spread_deg = SpreadDeg(flaps, flap_weight, k);
  // The point: least squares over the flap planes in the plane perpendicular to k.
  const Eigen::Vector3d u = k.unitOrthogonal(), v = k.cross(u);
  // Unknowns: the point's offsets a, b along u, v and the face offset delta (the visible faces lie
  // delta toward the camera from planes through the axis: a plate's half thickness), delta held
  // near 0 by its prior.
  Eigen::Vector3d abd = Eigen::Vector3d::Zero();
  std::vector<double> pw(nflap, 1.0);
  const bool with_offset =
      options.face_offset_sigma_m > 0 && axis.spread_deg >= options.offset_min_spread_deg;
  for (int it = 0; it <= options.iterations; ++it) {
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < nflap; ++i) {
      const Plane& p = *flaps[i];
      const double sd2 =
          p.rms_m * p.rms_m / std::max(1, p.inliers) + std::pow(sigma_n(p) * 0.05, 2);
      const double w = flap_weight[i] * pw[i] / sd2;
      // n . (near + a u + b v) + delta = offset
      const Eigen::Vector3d g(p.normal.dot(u), p.normal.dot(v), with_offset ? 1.0 : 0.0);
      const double rhs = p.offset_m - p.normal.dot(near);
      a += w * g * g.transpose();
      b += w * g * rhs;
    }
    a(2, 2) +=
        with_offset ? 1.0 / (options.face_offset_sigma_m * options.face_offset_sigma_m) : 1.0;
    if (std::abs(a.topLeftCorner<2, 2>().determinant()) < 1e-30) return axis;
    abd = a.ldlt().solve(b);
    const Eigen::Vector3d point = near + abd(0) * u + abd(1) * v;
    std::vector<double> r(nflap);
    for (std::size_t i = 0; i < nflap; ++i)
      r[i] = std::abs(flaps[i]->normal.dot(point) + abd(2) - flaps[i]->offset_m);
    std::vector<double> s = r;
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2), s.end());
    const double scale = std::max(0.001, 1.4826 * s[s.size() / 2]);
    double ss = 0, ws = 0;
    for (std::size_t i = 0; i < nflap; ++i) {
      const double q = r[i] / (4.685 * scale);
      pw[i] = q < 1 ? (1 - q * q) * (1 - q * q) : 0.0;
      ss += pw[i] * r[i] * r[i], ws += pw[i];
    }
    axis.residual_m = ws > 0 ? std::sqrt(ss / ws) : 0.0;
  }
  axis.face_offset_m = abd(2);
  const Eigen::Vector2d ab(abd(0), abd(1));
  const Eigen::Vector3d point = near + ab(0) * u + ab(1) * v;
  axis.point = point + k * k.dot(near - point);
  axis.planes_used = 0;
  for (std::size_t i = 0; i < nflap; ++i) axis.planes_used += flap_weight[i] * pw[i] > 0 ? 1 : 0;
  axis.valid = axis.spread_deg >= options.min_spread_deg && axis.point.allFinite();
  return axis;
}

double LineAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double angle = AngleBetween(a, b);
  return std::min(angle, kPi - angle);
}

Eigen::Vector3d RotateAbout(const Eigen::Vector3d& v, const Eigen::Vector3d& k, double angle) {
  return v * std::cos(angle) + k.cross(v) * std::sin(angle) + k * k.dot(v) * (1 - std::cos(angle));
}

double SignedAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& k) {
  return std::atan2(k.dot(a.cross(b)), a.dot(b));
}

void FlapAngleFilter::Initialise(double theta_rad, double variance_rad2) {
  theta_ = theta_rad;
  variance_ = variance_rad2;
  initialised_ = true;
}

void FlapAngleFilter::Predict(double theta_dot_rad_per_s, double dt_s) {
  theta_ += theta_dot_rad_per_s * dt_s;
  const double q = options_.process_sigma_rad_per_s;
  variance_ += q * q * std::abs(dt_s);
}

bool FlapAngleFilter::Update(double measured_rad, double variance_rad2) {
  const double innovation = measured_rad - theta_;
  const double s = variance_ + variance_rad2;
  if (innovation * innovation > options_.gate_sigma * options_.gate_sigma * s) return false;
  const double w = options_.fixed_gain > 0 ? options_.fixed_gain : variance_ / s;
  theta_ += w * innovation;
  variance_ = options_.fixed_gain > 0 ? (1 - w) * (1 - w) * variance_ + w * w * variance_rad2
                                      : (1 - w) * variance_;
  return true;
}

double AngularVelocity(const Eigen::Vector3d& contact, const Eigen::Vector3d& velocity,
                       const Eigen::Vector3d& k, const Eigen::Vector3d& axis_point) {
  Eigen::Vector3d r = contact - axis_point;
  r -= k * k.dot(r);
  const double r2 = r.squaredNorm();
  return r2 > 1e-8 ? k.cross(r).dot(velocity) / r2 : 0.0;
}

}  // namespace toolframe::articulation
