# Plots and renders (core/png_plot.cc): OpenCV's drawing and PNG codec only.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

gf_add_library(
  NAME gf_core
  SRCS
    batch_report.cc
    child_process.cc
    depth_image.cc
    cli.cc
    file_utils.cc
    gltf_scene.cc
    grasp_file.cc
    gripper.cc
    hdf5_utils.cc
    json_utils.cc
    local_ranks.cc
    manifest.cc
    mesh.cc
    mesh_io.cc
    mesh_query.cc
    mesh_repair.cc
    mesh_wrap.cc
    object_batch.cc
    observation_file.cc
    options.cc
    parallel.cc
    part_mass.cc
    png_plot.cc
    progress.cc
    rng.cc
    transform.cc
  # nlohmann_json is public for json_fwd.hpp in options.h (header-only).
  PUBLIC_LINK Eigen3::Eigen Threads::Threads nlohmann_json::nlohmann_json
  PRIVATE_LINK spdlog::spdlog assimp::assimp CGAL::CGAL hdf5::hdf5 ${OpenCV_LIBS})
target_compile_definitions(gf_core PRIVATE GF_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
