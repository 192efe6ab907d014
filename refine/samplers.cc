#include "refine/samplers.h"

#include "core/errors.h"
#include "core/gripper.h"
#include "core/options.h"
#include "core/parallel.h"
#include "core/rng.h"
#include "core/transform.h"
#include "refine/hand_boxes.h"

#include <Eigen/Eigenvalues>
#include <pcl/features/normal_3d.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#ifdef GF_HAVE_TRAIN
#include "train/grasp_vae_sampler.h"
#endif

namespace gf {
namespace {

using KdTree = pcl::KdTreeFLANN<pcl::PointXYZ>;

pcl::PointCloud<pcl::PointXYZ>::Ptr ToPcl(const std::vector<Eigen::Vector3f>& points) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(points.size());
  for (const Eigen::Vector3f& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return cloud;
}

struct CloudView {
  const std::vector<Eigen::Vector3f>& points;
  const std::vector<Eigen::Vector3f>& normals;
  const KdTree& tree;  // this thread's

  // Points within `radius` of `centre` (indices, in the tree's order: every use is order-free).
  std::vector<int> Neighbours(const Eigen::Vector3f& centre, double radius) const {
    std::vector<int> indices;
    std::vector<float> distances;
    tree.radiusSearch(
        pcl::PointXYZ(centre.x(), centre.y(), centre.z()), radius, indices, distances);
    return indices;
  }
};

// The collision boxes and the closing volume, tested for cloud points at a grasp pose. The boxes
// of our grippers are axis-aligned in the grasp frame, so a test is six comparisons.
class HandTester {
 public:
  HandTester(const GripperModel& gripper, double margin)
      : boxes_(gripper, margin, 0.0), closing_(gripper.closing_volume), margin_(margin) {
    closing_aligned_ = closing_.rotation.isIdentity(1e-12);
    closing_lo_ = closing_.center - 0.5 * closing_.size;
    closing_hi_ = closing_.center + 0.5 * closing_.size;
  }
  bool Collides(const Eigen::Vector3d& p_grasp) const { return boxes_.Contains(p_grasp); }
  // Whether any of points[indices] at T_obj_grasp is inside a box (stops at the first).
  bool Collides(const std::vector<Eigen::Vector3f>& points,
                const std::vector<int>& indices,
                const Eigen::Matrix4d& T_obj_grasp) const {
    const Eigen::Matrix3d Rt = T_obj_grasp.topLeftCorner<3, 3>().transpose();
    const Eigen::Vector3d t = T_obj_grasp.topRightCorner<3, 1>();
    for (int i : indices) {
      if (Collides(Eigen::Vector3d(Rt * (points[i].cast<double>() - t)))) return true;
    }
    return false;
  }
  // The boxes' bounds (grown by the margin) when every box is axis-aligned in the grasp frame.
  bool aligned() const { return boxes_.aligned(); }
  const std::vector<Eigen::Vector3d>& lo() const { return boxes_.lo(); }
  const std::vector<Eigen::Vector3d>& hi() const { return boxes_.hi(); }
  bool InClosing(const Eigen::Vector3d& p) const {
    return closing_aligned_ ? (p.array() >= closing_lo_.array()).all() &&
                                  (p.array() <= closing_hi_.array()).all()
                            : closing_.Contains(p);
  }
  // Half-thickness of the hand along the grasp frame's y: points farther off can touch nothing.
  double SlabHalfWidth() const {
    double half = 0.0;
    for (const OrientedBox& box : boxes_.boxes()) {
      for (const Eigen::Vector3d& c : box.Corners()) half = std::max(half, std::abs(c.y()));
    }
    for (const Eigen::Vector3d& c : closing_.Corners()) half = std::max(half, std::abs(c.y()));
    return half + margin_;
  }

 private:
  OpenHandBoxes boxes_;
  OrientedBox closing_;
  double margin_;
  bool closing_aligned_ = true;
  Eigen::Vector3d closing_lo_, closing_hi_;
};

double ReachRadius(const GripperModel& gripper) {
  double reach = 0.0;
  for (const OrientedBox& box : gripper.CollisionBoxes(gripper.max_opening)) {
    for (const Eigen::Vector3d& c : box.Corners()) reach = std::max(reach, c.norm());
  }
  return reach;
}

std::vector<Eigen::Vector3d> ToGraspFrame(const std::vector<Eigen::Vector3f>& points,
                                          const std::vector<int>& indices,
                                          const Eigen::Matrix4d& T_obj_grasp) {
  const Eigen::Matrix3d Rt = T_obj_grasp.topLeftCorner<3, 3>().transpose();
  const Eigen::Vector3d t = T_obj_grasp.topRightCorner<3, 1>();
  std::vector<Eigen::Vector3d> out;
  out.reserve(indices.size());
  for (int i : indices) out.push_back(Rt * (points[i].cast<double>() - t));
  return out;
}

// GPD's antipodal test on the points inside the closing volume.
bool Antipodal(const CloudView& cloud,
               const std::vector<int>& indices,
               const std::vector<Eigen::Vector3d>& points_grasp,
               const Eigen::Matrix3d& R_obj_grasp,
               const HandTester& hand,
               const SamplerOptions& options) {
  double x_min = 1e9, x_max = -1e9;
  std::vector<size_t> inside;
  for (size_t k = 0; k < points_grasp.size(); ++k) {
    if (!hand.InClosing(points_grasp[k])) continue;
    inside.push_back(k);
    x_min = std::min(x_min, points_grasp[k].x());
    x_max = std::max(x_max, points_grasp[k].x());
  }
  if (inside.empty()) return false;
  const double cos_friction = std::cos(options.friction_angle);
  int left = 0, right = 0;
  for (size_t k : inside) {
    const double nx = (R_obj_grasp.transpose() * cloud.normals[indices[k]].cast<double>()).x();
    if (points_grasp[k].x() < x_min + options.contact_band && nx <= -cos_friction) ++left;
    if (points_grasp[k].x() > x_max - options.contact_band && nx >= cos_friction) ++right;
  }
  return left >= options.min_contact_points && right >= options.min_contact_points;
}

// The points of one hand orientation in the hand's axes, split per axis-aligned collision box by
// the box's y range: finger placement shifts the hand in x and z only, so a box can only ever
// touch the points of its own y range. The same comparisons as HandTester::Collides, fewer of them.
class BoxSlabs {
 public:
  BoxSlabs(const HandTester& hand, const std::vector<Eigen::Vector3d>& turned)
      : hand_(hand), turned_(turned), slabs_(hand.lo().size()) {}
  // Splits `turned` (held by reference) anew; the buffers are kept from one orientation to the
  // next.
  void Split() {
    if (!hand_.aligned()) return;
    const HandTester& hand = hand_;
    for (Slab& slab : slabs_) {
      slab.x.clear();
      slab.z.clear();
    }
    for (const Eigen::Vector3d& q : turned_) {
      for (size_t b = 0; b < slabs_.size(); ++b) {
        if (q.y() >= hand.lo()[b].y() && q.y() <= hand.hi()[b].y()) {
          slabs_[b].x.push_back(q.x());
          slabs_[b].z.push_back(q.z());
        }
      }
    }
  }
  // Whether a point lies in a box of the hand shifted by −offset (offset.y() is 0).
  bool Collides(const Eigen::Vector3d& offset) const {
    if (!hand_.aligned()) {
      return std::any_of(turned_.begin(), turned_.end(), [&](const Eigen::Vector3d& q) {
        return hand_.Collides(Eigen::Vector3d(q - offset));
      });
    }
    for (size_t b = 0; b < slabs_.size(); ++b) {
      const Eigen::Vector3d& lo = hand_.lo()[b];
      const Eigen::Vector3d& hi = hand_.hi()[b];
      const std::vector<double>& x = slabs_[b].x;
      const std::vector<double>& z = slabs_[b].z;
      for (size_t k = 0; k < x.size(); ++k) {
        const double px = x[k] - offset.x(), pz = z[k] - offset.z();
        if (px >= lo.x() && px <= hi.x() && pz >= lo.z() && pz <= hi.z()) return true;
      }
    }
    return false;
  }

 private:
  struct Slab {
    std::vector<double> x, z;
  };
  const HandTester& hand_;
  const std::vector<Eigen::Vector3d>& turned_;
  std::vector<Slab> slabs_;
};

// One attempt's outcome: a grasp that passed the scene's rules, or the rule that dropped the last
// candidate the attempt found (none: the sampler's own search found nothing).
struct Attempt {
  std::optional<Eigen::Matrix4d> grasp;
  std::optional<GraspRule> dropped;
  bool antipodal = true;  // false: a GPD hand without antipodal contacts (require_antipodal off)
  // Takes T when the scene's rules keep it; true then.
  bool Offer(const Eigen::Matrix4d& T, const SceneGraspFilter& filter) {
    const GraspRule rule = filter.Check(T);
    if (rule != GraspRule::kKept) {
      dropped = rule;
      return false;
    }
    grasp = T;
    return true;
  }
};

// The scene's rules are applied to each candidate inside the search, so that a hand orientation
// the table forbids gives way to the next one.
Attempt GpdAttempt(const CloudView& cloud,
                   const GripperModel& gripper,
                   const HandTester& hand,
                   const SceneGraspFilter& filter,
                   const SamplerOptions& options,
                   double reach,
                   Rng* rng) {
  Attempt attempt;
  const int n = static_cast<int>(cloud.points.size());
  const Eigen::Vector3f& p = cloud.points[rng->UniformInt(0, n - 1)];
  // Local reference frame from the normals around p.
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean_normal = Eigen::Vector3d::Zero();
  for (int i : cloud.Neighbours(p, options.frame_radius)) {
    const Eigen::Vector3d normal = cloud.normals[i].cast<double>();
    M += normal * normal.transpose();
    mean_normal += normal;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(M);
  Eigen::Vector3d normal = eigen.eigenvectors().col(2);
  if (normal.dot(mean_normal) < 0.0) normal = -normal;
  const Eigen::Vector3d curvature_axis = eigen.eigenvectors().col(0);
  const Eigen::Vector3d binormal = curvature_axis.cross(normal);
  const std::vector<int> neighbours = cloud.Neighbours(p, reach);
  const double slab = hand.SlabHalfWidth();
  const int first = static_cast<int>(rng->UniformInt(0, options.orientations - 1));
  std::optional<Eigen::Matrix4d> fallback;  // the first free, occupied, kept hand
  std::vector<int> indices;                 // the neighbours in the hand's slab, per orientation
  std::vector<Eigen::Vector3d> turned;      // R_obj_handᵀ (q − p) of those
  indices.reserve(neighbours.size());
  turned.reserve(neighbours.size());
  BoxSlabs slabs(hand, turned);
  for (int o = 0; o < options.orientations; ++o) {
    const double angle =
        -0.5 * kPi + kPi * ((first + o) % options.orientations) / options.orientations;
    // The approach is the inward normal turned about the curvature axis; fingers close along the
    // binormal turned the same way.
    const Eigen::Matrix3d turn = AxisAngleRotation(curvature_axis, angle);
    Eigen::Matrix3d R;
    R.col(2) = turn * -normal;
    R.col(0) = turn * binormal;
    R.col(1) = R.col(2).cross(R.col(0));
    if (filter.table() != nullptr) R = LevelClosingAxis(R, *filter.table(), options.friction_angle);
    // Finger placement only shifts the hand along x and z: crop the points to its y slab and turn
    // them into the hand's axes once; a placement then only subtracts its offset.
    indices.clear();
    turned.clear();
    for (int i : neighbours) {
      const Eigen::Vector3d q = R.transpose() * (cloud.points[i].cast<double>() - p.cast<double>());
      if (std::abs(q.y()) <= slab) {
        indices.push_back(i);
        turned.push_back(q);
      }
    }
    const auto pose = [&](double lateral, double bite) {
      const Eigen::Vector3d origin =
          p.cast<double>() + lateral * R.col(0) + (bite - gripper.fingertip_depth) * R.col(2);
      return MakeTransform(R, origin);
    };
    // The points in the grasp frame of pose(lateral, bite) are turned − offset.
    const auto offset = [&](double lateral, double bite) {
      return Eigen::Vector3d(lateral, 0.0, bite - gripper.fingertip_depth);
    };
    slabs.Split();
    const auto collides = [&](double lateral, double bite) {
      return slabs.Collides(offset(lateral, bite));
    };
    // On a table the first bite is at most what keeps the fingertips above it: a lying fork's top
    // is a few mm high, and a 1 cm bite would put the fingers into the table.
    double first_bite = options.init_bite;
    while (first_bite > -0.02 && filter.IntoTable(pose(0.0, first_bite))) first_bite -= 0.002;
    std::vector<double> feasible;
    for (int f = 0; f < options.finger_placements; ++f) {
      const double lateral =
          options.finger_placements == 1
              ? 0.0
              : gripper.max_opening * (-0.5 + double(f) / (options.finger_placements - 1));
      if (collides(lateral, first_bite)) continue;
      const Eigen::Vector3d o = offset(lateral, first_bite);
      if (std::any_of(turned.begin(), turned.end(), [&](const Eigen::Vector3d& q) {
            return hand.InClosing(Eigen::Vector3d(q - o));
          })) {
        feasible.push_back(lateral);
      }
    }
    if (feasible.empty()) continue;
    const double lateral = feasible[feasible.size() / 2];
    // Deepen in 5 mm steps while the hand stays free of the cloud and above the table.
    double bite = first_bite;
    const double max_bite = gripper.closing_volume.size.z();
    while (bite + 0.005 <= max_bite && !collides(lateral, bite + 0.005) &&
           !filter.IntoTable(pose(lateral, bite + 0.005))) {
      bite += 0.005;
    }
    const Eigen::Matrix4d T = pose(lateral, bite);
    if (Antipodal(cloud, indices, ToGraspFrame(cloud.points, indices, T), R, hand, options)) {
      if (attempt.Offer(T, filter)) return attempt;
    } else if (!options.require_antipodal && !fallback && filter.Check(T) == GraspRule::kKept) {
      fallback = T;
    }
  }
  // GPD's own candidates need only a free hand with points between the fingers; the antipodal
  // test, which thin parts seen from above (normals all up) never pass, is a preference here.
  if (fallback) {
    attempt.grasp = fallback;
    attempt.dropped.reset();
    attempt.antipodal = false;
  }
  return attempt;
}

Attempt AntipodalAttempt(const CloudView& cloud,
                         const GripperModel& gripper,
                         const HandTester& hand,
                         const SceneGraspFilter& filter,
                         const SamplerOptions& options,
                         double reach,
                         Rng* rng) {
  Attempt attempt;
  const int n = static_cast<int>(cloud.points.size());
  const int i = static_cast<int>(rng->UniformInt(0, n - 1));
  const Eigen::Vector3d p = cloud.points[i].cast<double>();
  const Eigen::Vector3d axis = -cloud.normals[i].cast<double>();  // into the object
  const double cos_friction = std::cos(options.friction_angle);
  double best = -1.0;
  for (int j : cloud.Neighbours(cloud.points[i], gripper.max_opening)) {
    const Eigen::Vector3d v = cloud.points[j].cast<double>() - p;
    const double s = v.dot(axis);
    if (s < 0.002 || s > gripper.max_opening - 0.004) continue;
    if ((v - s * axis).norm() > options.pair_radius) continue;
    if (cloud.normals[j].cast<double>().dot(axis) < cos_friction) continue;
    best = std::max(best, s);
  }
  const double roll0 = rng->Uniform(0.0, 2.0 * kPi);
  if (best < 0.0) return attempt;
  const Eigen::Vector3d centre = p + 0.5 * best * axis;
  const std::vector<int> indices = cloud.Neighbours(centre.cast<float>(), reach);
  // Rolls 45° apart from a random one; on a table, a closing axis near the table's plane is made
  // parallel to it and the rolls start near the top-down one, nearest first (0, +45°, −45°, ...).
  Eigen::Vector3d closing = axis;
  std::vector<double> rolls;
  if (const TablePlane* table = filter.table()) {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    R.col(0) = closing;
    R = LevelClosingAxis(R, *table, options.friction_angle);
    closing = R.col(0);
    // The approach at roll r is cos r·z0 + sin r·(x × z0), and x × z0 = −y0 (GraspFromClosingAxis).
    const Eigen::Matrix3d R0 =
        GraspFromClosingAxis(centre, closing, 0.0, 0.0).topLeftCorner<3, 3>();
    const double top_down = std::atan2(table->normal.dot(R0.col(1)), -table->normal.dot(R0.col(2)));
    const double start = top_down + 0.125 * kPi * std::sin(roll0);  // within ±22.5°
    for (int r : {0, 1, -1, 2, -2, 3, -3, 4}) rolls.push_back(start + r * kPi / 4.0);
  } else {
    for (int r = 0; r < 8; ++r) rolls.push_back(roll0 + r * kPi / 4.0);
  }
  for (double roll : rolls) {
    const Eigen::Matrix4d T = GraspFromClosingAxis(centre, closing, roll, gripper.tcp_depth);
    if (!hand.Collides(cloud.points, indices, T) && attempt.Offer(T, filter)) return attempt;
  }
  return attempt;
}

// A decoded grasp shaped to the table as the other samplers shape theirs: a closing axis within
// the friction angle of the table laid into it, then the hand backed off along its approach in
// 2 mm steps (up to 3 cm, as GPD's first bite) while it reaches below the table. The VAE learnt
// grasps of free-floating objects; on a table, most of those on a flat object touch it otherwise
// (measured on the study's resting poses: 97 % of the raw samples reached below the table).
Eigen::Matrix4d FitToTable(Eigen::Matrix4d T, const SceneGraspFilter& filter, double friction) {
  const TablePlane* table = filter.table();
  if (table == nullptr) return T;
  T.topLeftCorner<3, 3>() = LevelClosingAxis(T.topLeftCorner<3, 3>(), *table, friction);
  const Eigen::Vector3d approach = T.block<3, 1>(0, 2);
  for (int step = 0; step < 15 && filter.IntoTable(T); ++step)
    T.block<3, 1>(0, 3) -= 0.002 * approach;
  return T;
}

// Attempts in blocks: attempt i decodes z_i drawn from Rng(seed, stream, i), fitted to the table,
// and the scene's rules keep it or drop it; counted in attempt order, so the result is the same
// for any block size.
std::vector<Eigen::Matrix4d> SampleVaeGrasps(const std::vector<Eigen::Vector3f>& points,
                                             const GripperModel& gripper,
                                             const SamplerOptions& options,
                                             uint64_t seed,
                                             uint64_t stream,
                                             const SceneGraspFilter& filter,
                                             SamplerCounts* counts) {
#ifdef GF_HAVE_TRAIN
  const std::unique_ptr<GraspVaeSampler> vae = GraspVaeSampler::Load(options.vae_model);
  vae->CheckGripper(gripper);
  SamplerCounts local;
  std::vector<Eigen::Matrix4d> out;
  const int latent = vae->latent();
  const int64_t max_attempts = int64_t{options.count} * options.vae_attempts_per_grasp;
  const int64_t block = std::max<int64_t>(256, 4 * int64_t{options.count});
  for (int64_t begin = 0; begin < max_attempts && static_cast<int>(out.size()) < options.count;
       begin += block) {
    const int64_t size = std::min(block, max_attempts - begin);
    std::vector<float> codes(static_cast<size_t>(size) * latent);
    for (int64_t k = 0; k < size; ++k) {
      Rng rng(seed, stream, static_cast<uint64_t>(begin + k));
      for (int d = 0; d < latent; ++d) codes[k * latent + d] = static_cast<float>(rng.Normal());
    }
    const std::vector<Eigen::Matrix4d> decoded = vae->Decode(points, codes);
    for (const Eigen::Matrix4d& decoded_T : decoded) {
      if (static_cast<int>(out.size()) >= options.count) break;
      ++local.attempts;
      const Eigen::Matrix4d T = FitToTable(decoded_T, filter, options.friction_angle);
      const GraspRule rule = filter.Check(T);
      if (rule == GraspRule::kKept) {
        ++local.kept;
        out.push_back(T);
      } else {
        filter.Count(rule, &local);
      }
    }
  }
  if (counts != nullptr) *counts += local;
  return out;
#else
  (void)points, (void)gripper, (void)options, (void)seed, (void)stream, (void)filter, (void)counts;
  throw InputError("--sampler vae: this build has no train stage (libtorch); use gpd");
#endif
}

}  // namespace

std::vector<std::string> SamplerChain(const std::string& text) {
  std::vector<std::string> names;
  size_t begin = 0;
  while (begin <= text.size()) {
    const size_t comma = std::min(text.find(',', begin), text.size());
    names.push_back(text.substr(begin, comma - begin));
    begin = comma + 1;
  }
  return names;
}

void SamplerOptions::Check() const {
  for (const std::string& name : SamplerChain(sampler)) {
    CheckOption(
        name == "auto" || name == "vae" || name == "gpd" || name == "antipodal" ||
            name == "uniform",
        "sampler",
        "auto, vae, gpd, antipodal or uniform, or a comma-separated chain (e.g. vae,uniform)");
    CheckOption(name != "vae" || !vae_model.empty(),
                "vae_model",
                "a grasp VAE (gf-train --model vae output) for --sampler vae");
  }
  CheckOption(count >= 1 && count <= 1000000, "n", "an integer in [1, 1e6]");
  CheckOption(max_attempts_per_grasp >= 1, "sampler_attempts", "an integer >= 1");
  CheckOption(vae_attempts_per_grasp >= 1, "vae_attempts", "an integer >= 1");
  CheckOption(
      normal_radius > 0.0 && normal_radius < 0.2, "normal_radius", "a radius in (0, 0.2) m");
  CheckOption(frame_radius > 0.0 && frame_radius < 0.2, "frame_radius", "a radius in (0, 0.2) m");
  CheckOption(orientations >= 1 && orientations <= 64, "gpd_orientations", "an integer in [1, 64]");
  CheckOption(finger_placements >= 1 && finger_placements <= 100,
              "gpd_finger_placements",
              "an integer in [1, 100]");
  CheckOption(init_bite >= 0.0 && init_bite < 0.1, "gpd_init_bite", "a depth in [0, 0.1) m");
  CheckOption(
      friction_angle > 0.0 && friction_angle < 1.5, "friction_angle", "an angle in (0, 1.5) rad");
  CheckOption(min_contact_points >= 1, "min_contact_points", "an integer >= 1");
  CheckOption(contact_band > 0.0, "contact_band", "a positive distance (m)");
  CheckOption(pair_radius > 0.0, "pair_radius", "a positive radius (m)");
  CheckOption(collision_margin >= 0.0, "collision_margin", "a margin >= 0 m");
  scene_rules.Check();
}

std::string SamplerOptions::Resolved() const {
  std::vector<std::string> names;
  for (const std::string& name : SamplerChain(sampler)) {
    const std::string real = name != "auto" ? name : vae_model.empty() ? "gpd" : "vae";
    // A sampler named twice would repeat its own grasps ("auto,gpd" without a VAE).
    if (std::find(names.begin(), names.end(), real) == names.end()) names.push_back(real);
  }
  std::string out;
  for (const std::string& name : names) out += (out.empty() ? "" : ",") + name;
  return out;
}

void SamplerOptions::Register(OptionRegistry* r) {
  r->Add(
      "sampler",
      &sampler,
      "base sampler q0 when no --grasps file: auto (vae with --vae_model, else gpd) | vae | gpd | "
      "antipodal | uniform, or a chain (vae,uniform)");
  r->Add("vae_model", &vae_model, "grasp VAE for --sampler vae (gf-train --model vae output)");
  r->Add("n", &count, "grasps to sample");
  r->Add("sampler_attempts", &max_attempts_per_grasp, "sampler attempts per requested grasp");
  r->Add(
      "vae_attempts", &vae_attempts_per_grasp, "VAE samples drawn per requested grasp (at most)");
  r->Add("normal_radius", &normal_radius, "PCL normal-estimation radius, m");
  r->Add("frame_radius", &frame_radius, "GPD local-frame radius, m");
  r->Add("gpd_orientations", &orientations, "GPD hand orientations about the curvature axis");
  r->Add("gpd_finger_placements", &finger_placements, "GPD lateral finger placements");
  r->Add("gpd_init_bite", &init_bite, "GPD initial bite, m");
  r->Add("friction_angle", &friction_angle, "antipodal friction-cone half-angle, rad");
  r->Add("gpd_require_antipodal",
         &require_antipodal,
         "GPD: only hands with antipodal contacts (else those are preferred)");
  r->Add("min_contact_points", &min_contact_points, "GPD antipodal test: points per finger side");
  r->Add("contact_band", &contact_band, "GPD antipodal test: contact band at each side, m");
  r->Add("pair_radius", &pair_radius, "antipodal sampler: opposite-point distance to the line, m");
  r->Add("collision_margin", &collision_margin, "gripper-cloud collision margin, m");
  scene_rules.Register(r);
}

std::vector<Eigen::Vector3f> EstimateNormals(const std::vector<Eigen::Vector3f>& points,
                                             double radius,
                                             const std::vector<Eigen::Vector3d>& cameras_obj) {
  const pcl::PointCloud<pcl::PointXYZ>::Ptr cloud = ToPcl(points);
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  for (const Eigen::Vector3f& p : points) centroid += p;
  centroid /= std::max<size_t>(points.size(), 1);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimation;
  estimation.setInputCloud(cloud);
  estimation.setRadiusSearch(radius);
  pcl::PointCloud<pcl::Normal> normals;
  estimation.compute(normals);
  std::vector<Eigen::Vector3f> out(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    Eigen::Vector3f n(normals[i].normal_x, normals[i].normal_y, normals[i].normal_z);
    const Eigen::Vector3f away = points[i] - centroid;
    if (!n.allFinite() || n.norm() < 0.5)
      n = away.norm() > 0 ? away.normalized() : Eigen::Vector3f::UnitZ();
    if (n.dot(away) < 0.0f) n = -n;
    out[i] = n.normalized();
  }
  OrientNormalsToCameras(points, cameras_obj, &out);
  return out;
}

int CountGripperCollisions(const std::vector<Eigen::Vector3f>& points,
                           const GripperModel& gripper,
                           const Eigen::Matrix4d& T_obj_grasp,
                           double margin) {
  const std::vector<OrientedBox> boxes = gripper.CollisionBoxes(gripper.max_opening);
  const Eigen::Matrix4d T_grasp_obj = InvertRigid(T_obj_grasp);
  int count = 0;
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector3d q = (T_grasp_obj * p.cast<double>().homogeneous()).head<3>();
    for (const OrientedBox& box : boxes) {
      if (box.Contains(q, margin)) {
        ++count;
        break;
      }
    }
  }
  return count;
}

std::vector<Eigen::Matrix4d> SampleGrasps(const std::vector<Eigen::Vector3f>& points,
                                          const GripperModel& gripper,
                                          const SamplerOptions& options,
                                          uint64_t seed,
                                          const std::string& object_id,
                                          const SamplerScene& scene,
                                          SamplerCounts* counts) {
  options.Check();
  if (points.empty()) throw std::invalid_argument("SampleGrasps: the cloud is empty");
  const std::string sampler = options.Resolved();
  if (SamplerChain(sampler).size() != 1) {
    throw std::invalid_argument("SampleGrasps: one sampler at a time, got '" + sampler + "'");
  }
  const uint64_t stream = HashString(object_id + "/" + sampler);
  const SceneGraspFilter filter(scene, gripper, options.scene_rules, points);
  if (sampler == "vae") {
    return SampleVaeGrasps(points, gripper, options, seed, stream, filter, counts);
  }
  const int threads = ResolveThreadCount(options.threads);

  // The uniform sampler's box: the cloud's, grown by the gripper's reach.
  Eigen::Vector3f lo = points[0], hi = points[0];
  for (const Eigen::Vector3f& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const auto uniform_attempt = [&](Rng* rng) {
    const Eigen::Matrix3d R = rng->UniformRotation().toRotationMatrix();
    Eigen::Vector3d t;
    for (int k = 0; k < 3; ++k) {
      t[k] = rng->Uniform(lo[k] - gripper.fingertip_depth, hi[k] + gripper.fingertip_depth);
    }
    return MakeTransform(R, t);
  };

  std::vector<Eigen::Vector3f> normals;
  std::vector<KdTree> trees;  // one per thread: FLANN's searches are not documented thread-safe
  if (sampler != "uniform") {
    normals = EstimateNormals(points, options.normal_radius, scene.cameras_obj);
    const pcl::PointCloud<pcl::PointXYZ>::Ptr cloud = ToPcl(points);
    trees.resize(threads);
    for (KdTree& tree : trees) {
      tree.setSortedResults(false);
      tree.setInputCloud(cloud);
    }
  }
  const HandTester hand(gripper, options.collision_margin);
  const double reach = ReachRadius(gripper) + 0.01;

  SamplerCounts local;
  std::vector<Eigen::Matrix4d> out;
  const int64_t max_attempts = int64_t{options.count} * options.max_attempts_per_grasp;
  const int64_t block = std::max<int64_t>(64, 2 * options.count);
  for (int64_t begin = 0; begin < max_attempts && static_cast<int>(out.size()) < options.count;
       begin += block) {
    const int64_t size = std::min(block, max_attempts - begin);
    std::vector<Attempt> results(size);
    ParallelFor(size, threads, [&](size_t k, int thread) {
      Rng rng(seed, stream, static_cast<uint64_t>(begin + k));
      if (sampler == "uniform") {
        results[k].Offer(uniform_attempt(&rng), filter);
      } else {
        const CloudView cloud{points, normals, trees[thread]};
        results[k] = sampler == "gpd"
                         ? GpdAttempt(cloud, gripper, hand, filter, options, reach, &rng)
                         : AntipodalAttempt(cloud, gripper, hand, filter, options, reach, &rng);
      }
    });
    // Counted in attempt order up to the grasp that completes the set: the same for any thread
    // count.
    for (const Attempt& a : results) {
      if (static_cast<int>(out.size()) >= options.count) break;
      ++local.attempts;
      if (a.grasp) {
        ++local.kept;
        local.non_antipodal += !a.antipodal;
        out.push_back(*a.grasp);
      } else if (a.dropped) {
        filter.Count(*a.dropped, &local);
      } else {
        ++local.no_grasp;
      }
    }
  }
  if (counts != nullptr) *counts += local;
  return out;
}

}  // namespace gf
