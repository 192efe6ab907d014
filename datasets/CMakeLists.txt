# PCL's voxel grid downsamples rendered clouds (datasets/voxel_downsample.cc only).
find_package(PCL 1.10 REQUIRED COMPONENTS common filters)

gf_add_library(
  NAME gf_datasets
  SRCS
    generate_objects.cc
    import_acronym.cc
    import_objects.cc
    observation_renderer.cc
    object_writer.cc
    procedural.cc
    procedural_composite.cc
    procedural_flat.cc
    procedural_upright.cc
    render_observations.cc
    shape_builders.cc
    shape_builders_cgal.cc
    voxel_downsample.cc
  PUBLIC_LINK gf_core
  PRIVATE_LINK nlohmann_json::nlohmann_json spdlog::spdlog CGAL::CGAL ${PCL_LIBRARIES})
target_include_directories(gf_datasets SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(gf_datasets PRIVATE ${PCL_DEFINITIONS})
gf_add_executable(NAME gf-datasets SRCS main.cc LINK gf_datasets spdlog::spdlog)
