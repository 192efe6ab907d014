# Debian's float build of Bullet (pkg-config "bullet"; never mix with bullet-float64, whose headers
# need -DBT_USE_DOUBLE_PRECISION). GLOBAL so that executables in other folders linking the static
# gf_datagen can resolve the target.
find_package(PkgConfig REQUIRED)
pkg_check_modules(GF_BULLET REQUIRED IMPORTED_TARGET GLOBAL bullet)
# HACD comes with libbullet-extras-dev: headers in <bullet>/HACD, library libHACD.
find_library(GF_HACD_LIBRARY NAMES HACD REQUIRED)
find_path(GF_HACD_INCLUDE_DIR NAMES HACD/hacdHACD.h PATH_SUFFIXES bullet REQUIRED)

gf_add_library(
  NAME gf_datagen
  SRCS
    candidates.cc
    checkpointed_chunks.cc
    convex_decomposition.cc
    convex_decomposition_hacd.cc
    datagen.cc
    geometric_labels.cc
    grasp_labeler.cc
    grasp_sim.cc
    grasp_sim_trial.cc
    label_votes.cc
    hull_cache.cc
  PUBLIC_LINK gf_core
  PRIVATE_LINK PkgConfig::GF_BULLET ${GF_HACD_LIBRARY} CGAL::CGAL spdlog::spdlog)
target_include_directories(gf_datagen SYSTEM PRIVATE ${GF_HACD_INCLUDE_DIR})

gf_add_executable(NAME gf-datagen SRCS main.cc LINK gf_datagen)
