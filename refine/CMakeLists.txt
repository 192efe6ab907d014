gf_add_library(
  NAME gf_refine
  SRCS
    panda_arm.cc
  PUBLIC_LINK gf_core
  PRIVATE_LINK spdlog::spdlog)
