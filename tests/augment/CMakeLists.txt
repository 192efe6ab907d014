gf_add_test(
  NAME gf_augment_tests
  SRCS
    mining_test.cc
  LINK gf_augment gf_datagen gf_datasets)
