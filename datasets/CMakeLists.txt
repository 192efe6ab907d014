gf_add_library(
  NAME gf_datasets
  SRCS
    generate_objects.cc
    import_objects.cc
    manifest.cc
    object_writer.cc
    procedural.cc
    procedural_flat.cc
    procedural_upright.cc
    shape_builders.cc
    shape_builders_cgal.cc
  PUBLIC_LINK gf_core
  PRIVATE_LINK nlohmann_json::nlohmann_json spdlog::spdlog CGAL::CGAL)
gf_add_executable(NAME gf-datasets SRCS main.cc LINK gf_datasets spdlog::spdlog)
