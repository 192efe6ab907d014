#include "core/manifest.h"

#include "core/file_utils.h"
#include "core/json_utils.h"
#include "core/rng.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <stdexcept>

namespace gf {
namespace {

nlohmann::ordered_json ToJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

ObjectRecord ReadRecord(const JsonObject& json) {
  json.RejectUnknownKeys({"id",
                          "category",
                          "source",
                          "mesh",
                          "scale",
                          "mass",
                          "friction",
                          "parts",
                          "part_densities",
                          "split",
                          "volume",
                          "extent",
                          "centroid",
                          "watertight"});
  ObjectRecord r;
  r.id = json.String("id");
  if (!IsValidObjectId(r.id)) json.Fail("id", "expected [a-z0-9_-]+, got '" + r.id + "'");
  r.category = json.String("category");
  r.source = json.String("source");
  r.mesh = json.String("mesh");
  r.scale = json.PositiveNumber("scale");
  r.mass = json.PositiveNumber("mass");
  r.friction = json.PositiveNumber("friction");
  r.parts = json.Strings("parts");
  if (json.Has("part_densities")) {
    r.part_densities = json.Numbers("part_densities");
    if (r.part_densities.size() != r.parts.size()) {
      json.Fail("part_densities",
                "expected one density per part (" + std::to_string(r.parts.size()) + "), got " +
                    std::to_string(r.part_densities.size()));
    }
    for (double d : r.part_densities) {
      if (!(d > 0.0)) json.Fail("part_densities", "expected positive densities");
    }
  }
  r.split = json.String("split");
  if (r.split != "train" && r.split != "test") json.Fail("split", "expected \"train\" or \"test\"");
  r.volume = json.Number("volume");
  r.extent = json.Vector3("extent");
  r.centroid = json.Vector3("centroid");
  r.watertight = json.Boolean("watertight");
  return r;
}

}  // namespace

const ObjectRecord* ObjectManifest::Find(const std::string& id) const {
  for (const ObjectRecord& r : objects) {
    if (r.id == id) return &r;
  }
  return nullptr;
}

void ObjectManifest::Upsert(const ObjectRecord& record) {
  const auto it = std::lower_bound(
      objects.begin(), objects.end(), record.id, [](const ObjectRecord& r, const std::string& id) {
        return r.id < id;
      });
  if (it != objects.end() && it->id == record.id) {
    *it = record;
  } else {
    objects.insert(it, record);
  }
}

ObjectManifest ReadManifest(const std::string& path) {
  const nlohmann::json json = ReadJsonFile(path);
  const JsonObject root(json, path);
  root.RejectUnknownKeys({"format", "version", "objects"});
  if (root.String("format") != "graspflow-objects") {
    root.Fail("format", "expected \"graspflow-objects\"");
  }
  if (root.Integer("version") != kManifestVersion) {
    root.Fail("version", "expected " + std::to_string(kManifestVersion));
  }
  ObjectManifest manifest;
  for (const JsonObject& object : root.Objects("objects")) {
    const ObjectRecord record = ReadRecord(object);
    if (manifest.Find(record.id) != nullptr) object.Fail("id", "duplicate id '" + record.id + "'");
    manifest.Upsert(record);
  }
  return manifest;
}

void WriteManifest(const std::string& path, const ObjectManifest& manifest) {
  nlohmann::ordered_json objects = nlohmann::ordered_json::array();
  for (const ObjectRecord& r : manifest.objects) {
    if (r.split != "train" && r.split != "test") {
      throw std::invalid_argument(path + ": object '" + r.id + "' has no train/test split");
    }
    nlohmann::ordered_json object = {{"id", r.id},
                                     {"category", r.category},
                                     {"source", r.source},
                                     {"mesh", r.mesh},
                                     {"scale", r.scale},
                                     {"mass", r.mass},
                                     {"friction", r.friction},
                                     {"parts", r.parts}};
    // Written only when set, so the manifests of uniform objects stay as they were.
    if (!r.part_densities.empty()) object["part_densities"] = r.part_densities;
    object["split"] = r.split;
    object["volume"] = r.volume;
    object["extent"] = ToJson(r.extent);
    object["centroid"] = ToJson(r.centroid);
    object["watertight"] = r.watertight;
    objects.push_back(object);
  }
  const nlohmann::ordered_json root = {
      {"format", "graspflow-objects"}, {"version", kManifestVersion}, {"objects", objects}};
  WriteFileAtomically(path, root.dump(2) + "\n");
}

std::string SanitizeObjectId(const std::string& name) {
  std::string id;
  for (const char c : name) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (std::isalnum(u)) {
      id += static_cast<char>(std::tolower(u));
    } else if (c == '-' || c == '_') {
      id += c;
    } else if (!id.empty() && id.back() != '_') {
      id += '_';
    }
  }
  while (!id.empty() && id.back() == '_') id.pop_back();
  return id.empty() ? "object" : id;
}

bool IsValidObjectId(const std::string& id) {
  return !id.empty() && std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

void AssignSplits(double test_fraction, uint64_t seed, ObjectManifest* manifest) {
  struct Category {
    size_t total = 0;
    size_t test = 0;
    std::vector<std::pair<uint64_t, ObjectRecord*>> unassigned;
  };
  std::map<std::string, Category> by_category;
  for (ObjectRecord& r : manifest->objects) {
    Category& c = by_category[r.category];
    ++c.total;
    if (r.split == "test") ++c.test;
    if (r.split.empty()) c.unassigned.emplace_back(Rng(seed, HashString(r.id)).NextU64(), &r);
  }
  for (auto& [name, c] : by_category) {
    std::sort(c.unassigned.begin(), c.unassigned.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first < b.first : a.second->id < b.second->id;
    });
    size_t target = static_cast<size_t>(std::lround(test_fraction * c.total));
    if (test_fraction > 0.0 && c.total >= 2) target = std::max<size_t>(target, 1);
    for (auto& [key, record] : c.unassigned) {
      const bool to_test = c.test < target;
      record->split = to_test ? "test" : "train";
      c.test += to_test;
    }
  }
}

std::vector<std::string> ValidationObjectIds(const ObjectManifest& manifest, int per_category) {
  std::map<std::string, std::vector<std::pair<uint64_t, std::string>>> train_by_category;
  for (const ObjectRecord& r : manifest.objects)
    if (r.split == "train") train_by_category[r.category].push_back({HashString(r.id), r.id});
  std::vector<std::string> ids;
  for (auto& [category, hashed] : train_by_category) {
    std::sort(hashed.begin(), hashed.end());
    const size_t held =
        std::min<size_t>(static_cast<size_t>(std::max(per_category, 0)), hashed.size() - 1);
    for (size_t i = 0; i < held; ++i) ids.push_back(hashed[i].second);
  }
  return ids;
}

}  // namespace gf
