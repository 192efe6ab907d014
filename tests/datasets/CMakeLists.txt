gf_add_test(
  NAME gf_datasets_tests
  SRCS
    manifest_test.cc
    procedural_test.cc
    shape_builders_test.cc
  LINK gf_datasets nlohmann_json::nlohmann_json)
