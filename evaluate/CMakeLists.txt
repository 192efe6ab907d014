gf_add_library(
  NAME gf_evaluate
  SRCS
    evaluate.cc
    grasp_judge.cc
    grasp_render.cc
    report.cc
  PUBLIC_LINK gf_core gf_datagen gf_refine
  PRIVATE_LINK spdlog::spdlog nlohmann_json::nlohmann_json)

gf_add_executable(NAME gf-evaluate SRCS main.cc LINK gf_evaluate)
