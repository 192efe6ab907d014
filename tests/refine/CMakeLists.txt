gf_add_test(
  NAME gf_refine_tests
  SRCS
    panda_arm_test.cc
  LINK gf_refine)
