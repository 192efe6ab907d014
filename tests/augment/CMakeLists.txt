gf_add_test(
  NAME gf_augment_tests
  SRCS
    rigid_augmentation_test.cc
  LINK gf_augment)
