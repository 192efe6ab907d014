// RunGenerateObjects: the procedural object set.
#include "core/options.h"
#include "core/rng.h"
#include "datasets/object_set.h"
#include "datasets/object_writer.h"
#include "datasets/procedural.h"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <stdexcept>

namespace gf {

void ObjectDefaults::Check() const {
  CheckOption(mass > 0.0, "mass", "a positive mass in kg");
  CheckOption(friction > 0.0, "friction", "a positive friction coefficient");
  CheckOption(test_fraction >= 0.0 && test_fraction < 1.0, "test_fraction", "a fraction in [0, 1)");
  CheckOption(
      split.empty() || split == "train" || split == "test", "split", "train, test or empty");
}

void ObjectDefaults::Register(OptionRegistry* r) {
  r->Add("mass", &mass, "object mass written to the manifest, kg");
  r->Add("friction", &friction, "object friction coefficient written to the manifest");
  r->Add("test_fraction", &test_fraction, "share of each category held out as test objects");
  r->Add("split_seed", &split_seed, "seed of the train/test split");
  r->Add(
      "split", &split, "train | test: the split of every object written (empty: by test_fraction)");
}

void GenerateObjectsOptions::Check() const {
  CheckOption(!output_dir.empty(), "output", "an output folder");
  for (const std::string& c : categories) {
    try {
      ParseObjectCategory(c);
    } catch (const std::invalid_argument& e) {
      throw OptionError(std::string("option 'categories': ") + e.what());
    }
  }
  CheckOption(objects_per_category >= 1 && objects_per_category <= 100000,
              "per_category",
              "a count in [1, 100000]");
  CheckOption(
      angular_segments >= 8 && angular_segments <= 512, "angular_segments", "a count in [8, 512]");
  CheckOption(threads >= 0, "threads", "0 (all cores) or a positive count");
  defaults.Check();
}

void GenerateObjectsOptions::Register(OptionRegistry* r) {
  r->Add("output", &output_dir, "folder of the object set (manifest.json, meshes/)");
  r->Add(
      "categories",
      &categories,
      "comma-separated categories (empty: the paper's 10; composite: random unions of primitives)");
  r->Add("per_category", &objects_per_category, "objects generated per category");
  r->Add("seed", &seed, "seed of the shapes: the same seed gives byte-identical files");
  r->Add("angular_segments", &angular_segments, "segments around round shapes");
  r->Add("part_densities",
         &part_densities,
         "per-part densities where a category's parts differ in material (hammer: steel head, "
         "wooden handle; scissors: steel blades, plastic handles); false: uniform");
  r->Add("threads", &threads, "worker threads (0: all cores)");
  defaults.Register(r);
}

ObjectSetSummary RunGenerateObjects(const GenerateObjectsOptions& options) {
  options.Check();
  std::vector<ObjectCategory> categories;
  for (const std::string& c : options.categories) categories.push_back(ParseObjectCategory(c));
  if (categories.empty()) categories = PaperObjectCategories();

  struct Item {
    ObjectCategory category;
    int index;
  };
  std::vector<Item> items;
  for (ObjectCategory c : categories) {
    for (int i = 0; i < options.objects_per_category; ++i) items.push_back({c, i});
  }
  ProceduralObjectOptions shape_options;
  shape_options.angular_segments = options.angular_segments;

  const ObjectResults results = BuildObjects(
      items.size(),
      options.threads,
      "generate objects",
      [&](size_t k) { return ToString(items[k].category); },
      [&](size_t k) {
        const Item& item = items[k];
        const std::string name = ToString(item.category);
        char id[64];
        std::snprintf(id, sizeof(id), "%s_%03d", name.c_str(), item.index);
        const uint64_t shape_seed = Rng(options.seed, HashString(name), item.index).NextU64();
        try {
          const ProceduralObject object =
              GenerateProceduralObject(item.category, shape_seed, shape_options);
          const MeshTopology topology = ComputeTopology(object.mesh);
          if (!topology.IsWatertight()) {
            throw std::runtime_error("generated mesh is not watertight (" +
                                     std::to_string(topology.boundary_edges) + " border edges)");
          }
          ObjectRecord record =
              WriteObject(object.mesh,
                          id,
                          name,
                          "procedural:" + name + ":seed=" + std::to_string(shape_seed),
                          1.0,
                          options.defaults,
                          options.output_dir);
          if (options.part_densities) record.part_densities = CategoryPartDensities(item.category);
          return record;
        } catch (const std::exception& e) {
          throw std::runtime_error(std::string(id) + ": " + e.what());
        }
      });
  return FinishObjectSet(
      options.output_dir, "generate", OptionsToJson(options), options.defaults, results);
}

}  // namespace gf
