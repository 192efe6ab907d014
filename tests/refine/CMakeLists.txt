gf_add_test(
  NAME gf_refine_tests
  SRCS
    classifier_test.cc
    execution_classifier_test.cc
    flow_test.cc
    panda_arm_test.cc
    refine_test.cc
    samplers_test.cc
  LINK gf_refine)
