gf_add_test(
  NAME gf_refine_tests
  SRCS
    classifier_test.cc
    flow_test.cc
    panda_arm_test.cc
  LINK gf_refine)
