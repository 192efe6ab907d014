gf_add_library(
  NAME gf_augment
  SRCS
    mining.cc
  PUBLIC_LINK gf_core gf_datagen
  PRIVATE_LINK spdlog::spdlog)

gf_add_executable(NAME gf-augment SRCS main.cc LINK gf_augment)
