gf_add_test(
  NAME gf_core_tests
  SRCS
    grasp_file_test.cc
    gripper_test.cc
    mesh_io_test.cc
    mesh_query_test.cc
    mesh_repair_test.cc
    mesh_test.cc
    observation_file_test.cc
    options_test.cc
    png_plot_test.cc
    parallel_test.cc
    rng_test.cc
    transform_test.cc
  LINK gf_core nlohmann_json::nlohmann_json hdf5::hdf5)
