#include "evaluate/onpolicy_grasps.h"

#include <algorithm>
#include <map>
#include <stdexcept>
#include <tuple>

namespace gf {

void WriteOnPolicyGrasps(const std::string& path,
                         const GraspSet& header,
                         const std::vector<OutcomeRow>& rows,
                         const std::vector<Eigen::Matrix4d>& poses,
                         int round,
                         const std::string& options_json) {
  if (rows.size() != poses.size()) {
    throw std::invalid_argument("WriteOnPolicyGrasps: rows and poses differ in size");
  }
  GraspSet set = header;
  set.options_json = options_json;
  set.seed = 0;
  set.producer = "gf-evaluate --training_output";
  // The Base grasp of each (protocol, sampler, placement, initial index): every refinement's
  // parent.
  using Key = std::tuple<std::string, std::string, int, int>;
  std::map<Key, int64_t> base_row;
  for (size_t i = 0; i < rows.size(); ++i) {
    const OutcomeRow& r = rows[i];
    if (r.object_id != rows.front().object_id) {
      throw std::invalid_argument("WriteOnPolicyGrasps: rows of several objects");
    }
    if (r.method == "Base")
      base_row.emplace(Key{r.protocol, r.sampler, r.placement, r.initial_index}, int64_t(i));
  }
  std::vector<std::string> methods;
  std::vector<int64_t> method, protocol, placement, initial_index;
  std::vector<double> hold_fraction, p;
  for (size_t i = 0; i < rows.size(); ++i) {
    const OutcomeRow& r = rows[i];
    set.T_obj_grasp.push_back(poses[i]);
    set.object_in_gripper.push_back(r.held ? 1 : 0);  // the trial's label, as datagen's
    set.source.push_back(static_cast<uint8_t>(GraspSource::kOnPolicy));
    const auto base = base_row.find(Key{r.protocol, r.sampler, r.placement, r.initial_index});
    set.parent_index.push_back(base == base_row.end() ? int64_t(i) : base->second);
    auto m = std::find(methods.begin(), methods.end(), r.method);
    if (m == methods.end()) m = methods.insert(methods.end(), r.method);
    method.push_back(m - methods.begin());
    protocol.push_back(r.protocol == "robot" ? 1 : 0);
    placement.push_back(r.placement);
    initial_index.push_back(r.initial_index);
    hold_fraction.push_back(r.hold_fraction);
    p.push_back(r.p);
  }
  std::string method_names;
  for (const std::string& name : methods) method_names += (method_names.empty() ? "" : ",") + name;
  const std::string g = "grasps/graspflow/on_policy/";
  ExtraDatasets extras;
  extras.groups = {"grasps/graspflow/on_policy"};
  extras.strings = {{g + "methods", method_names}};
  extras.integers = {{g + "method", method},
                     {g + "protocol", protocol},
                     {g + "placement", placement},
                     {g + "initial_index", initial_index},
                     {g + "round", std::vector<int64_t>(rows.size(), round)}};
  const size_t n = rows.size();
  extras.doubles = {{g + "hold_fraction", {n}, hold_fraction}, {g + "p", {n}, p}};
  WriteGraspFile(path, set, extras);
}

}  // namespace gf
