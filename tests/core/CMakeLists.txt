find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
gf_add_test(
  NAME gf_core_tests
  SRCS
    child_process_test.cc
    cli_test.cc
    depth_image_test.cc
    gltf_scene_test.cc
    grasp_file_test.cc
    gripper_test.cc
    manifest_test.cc
    mesh_io_test.cc
    mesh_query_test.cc
    mesh_repair_test.cc
    mesh_wrap_test.cc
    mesh_test.cc
    object_batch_test.cc
    observation_file_test.cc
    options_test.cc
    parallel_test.cc
    part_mass_test.cc
    png_plot_test.cc
    progress_test.cc
    rng_test.cc
    transform_test.cc
  LINK gf_core nlohmann_json::nlohmann_json hdf5::hdf5 assimp::assimp ${OpenCV_LIBS})
