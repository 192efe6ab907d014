gf_add_library(
  NAME gf_augment
  SRCS
    rigid_augmentation.cc
  PUBLIC_LINK gf_core gf_datagen
  PRIVATE_LINK spdlog::spdlog)
