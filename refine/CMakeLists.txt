gf_add_library(
  NAME gf_refine
  SRCS
    classifier.cc
    execution_classifier.cc
    flow.cc
    handover_classifier.cc
    panda_arm.cc
    scene.cc
  PUBLIC_LINK gf_core
  PRIVATE_LINK spdlog::spdlog nlohmann_json::nlohmann_json)
target_compile_definitions(gf_refine PRIVATE GF_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
