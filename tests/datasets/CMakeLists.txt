gf_add_test(
  NAME gf_datasets_tests
  SRCS
    generate_objects_test.cc
    import_acronym_test.cc
    import_objects_test.cc
    observation_renderer_test.cc
    procedural_test.cc
    render_observations_test.cc
    shape_builders_test.cc
  LINK gf_datasets nlohmann_json::nlohmann_json hdf5::hdf5)
