#include "core/grasp_file.h"

#include "core/file_utils.h"
#include "core/hdf5_utils.h"
#include "core/json_utils.h"
#include "core/rng.h"
#include "core/transform.h"

#include "common/h5_mutations.h"
#include "common/mutations.h"
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <thread>

namespace gf {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/grasp_file_test_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::string> FilesIn(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename());
  std::sort(names.begin(), names.end());
  return names;
}

// A set with every field filled, from a fixed seed.
GraspSet MakeSet(size_t n, uint64_t seed = 1) {
  Rng rng(seed);
  GraspSet set;
  set.object.file = "meshes/Mug/mug_ü_01.obj";
  set.object.scale = 0.0125;
  set.object.density = 150.0;
  set.object.mass = 0.241;
  set.object.friction = 1.0;
  set.object.inertia << 1e-3, 2e-5, -3e-6, 2e-5, 1.5e-3, 4e-6, -3e-6, 4e-6, 9e-4;
  set.object.com = Eigen::Vector3d(0.001, -0.002, 0.05);
  set.object.volume = 0.241 / 150.0;
  set.gripper_configuration = {0.08};
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d t(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform(0, 0.2));
    set.T_obj_grasp.push_back(MakeTransform(rng.UniformRotation(), t));
    set.object_in_gripper.push_back(rng.Bernoulli(0.3) ? 1 : 0);
    set.closing_linear.push_back(rng.Uniform(0, 0.01));
    set.closing_angular.push_back(rng.Uniform(0, 0.1));
    set.shaking_linear.push_back(rng.Uniform(0, 0.02));
    set.shaking_angular.push_back(rng.Uniform(0, 0.2));
    set.reason.push_back(static_cast<uint8_t>(rng.UniformInt(0, kNumGraspReasons - 1)));
    set.source.push_back(static_cast<uint8_t>(rng.UniformInt(0, kNumGraspSources - 1)));
    set.final_width.push_back(rng.Uniform(0, 0.08));
    set.contact_count.push_back(static_cast<int32_t>(rng.UniformInt(0, 40)));
    set.candidate_index.push_back(static_cast<int64_t>(i) * 3 + (int64_t{1} << 40));
    set.parent_index.push_back(static_cast<int64_t>(i / 2));
    set.mining.push_back(static_cast<uint8_t>(i % 2));
    set.perturbation.push_back({rng.Uniform(-0.01, 0.01), 0.0, 0.002, 0.1, -0.05, 0.125});
  }
  set.options_json = "{\n  \"seed\": 7,\n  \"note\": \"quotes \\\" and ünïcödé\"\n}";
  set.seed = std::numeric_limits<uint64_t>::max() - 5;  // above INT64_MAX: must stay unsigned
  set.producer = "gf-datagen 0.1.0";
  return set;
}

void ExpectSameSets(const GraspSet& a, const GraspSet& b) {
  EXPECT_EQ(a.object, b.object);
  EXPECT_EQ(a.gripper_type, b.gripper_type);
  EXPECT_EQ(a.gripper_configuration, b.gripper_configuration);
  ASSERT_EQ(a.T_obj_grasp.size(), b.T_obj_grasp.size());
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.T_obj_grasp[i], b.T_obj_grasp[i]) << i;
  EXPECT_EQ(a.object_in_gripper, b.object_in_gripper);
  EXPECT_EQ(a.closing_linear, b.closing_linear);
  EXPECT_EQ(a.closing_angular, b.closing_angular);
  EXPECT_EQ(a.shaking_linear, b.shaking_linear);
  EXPECT_EQ(a.shaking_angular, b.shaking_angular);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.final_width, b.final_width);
  EXPECT_EQ(a.contact_count, b.contact_count);
  EXPECT_EQ(a.candidate_index, b.candidate_index);
  EXPECT_EQ(a.parent_index, b.parent_index);
  EXPECT_EQ(a.mining, b.mining);
  EXPECT_EQ(a.perturbation, b.perturbation);
  EXPECT_EQ(a.options_json, b.options_json);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.producer, b.producer);
}

// Expects ReadGraspFile(path) to throw InputError naming the file and every one of `parts`.
void ExpectInputError(const std::string& path, const std::vector<std::string>& parts) {
  try {
    ReadGraspFile(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    for (const std::string& part : parts)
      EXPECT_NE(message.find(part), std::string::npos) << message;
  }
}

// ---- An ACRONYM-style file written with the raw HDF5 API (default properties, as h5py does) ----

struct AcronymStyle {
  size_t n = 5;
  hsize_t transform_rows = 4;  // 3 gives a wrong shape
  size_t label_count = 5;
  bool with_transforms = true;
  bool fixed_length_strings = false;  // else variable-length, as h5py writes a str
  bool bool_labels = false;           // h5py's bool (an int8 enum); else int64
  bool float32_transforms = false;
  int nan_at_grasp = -1;  // index of a grasp whose transform gets a NaN
};

void RawDataset(hid_t file,
                const std::string& name,
                hid_t type,
                std::vector<hsize_t> shape,
                const void* data,
                hid_t mem_type) {
  H5Handle space(shape.empty()
                     ? H5Screate(H5S_SCALAR)
                     : H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr),
                 H5Sclose);
  H5Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  H5Handle ds(
      H5Dcreate2(file, name.c_str(), type, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose);
  ASSERT_TRUE(ds.valid()) << name;
  ASSERT_GE(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0) << name;
}

void RawString(hid_t file, const std::string& name, const std::string& value, bool fixed) {
  H5Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (fixed) {
    H5Tset_size(type.get(), value.size());
    H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
    RawDataset(file, name, type.get(), {}, value.data(), type.get());
  } else {
    H5Tset_size(type.get(), H5T_VARIABLE);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    const char* text = value.c_str();
    RawDataset(file, name, type.get(), {}, &text, type.get());
  }
}

void RawDouble(hid_t file, const std::string& name, double value) {
  RawDataset(file, name, H5T_IEEE_F64LE, {}, &value, H5T_NATIVE_DOUBLE);
}

GraspSet WriteAcronymStyle(const std::string& path, const AcronymStyle& style) {
  GraspSet expected = MakeSet(style.n, 3);
  expected.gripper_configuration = {0.08};
  H5Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  const hid_t f = file.get();
  RawString(f, "object/file", expected.object.file, style.fixed_length_strings);
  RawDouble(f, "object/scale", expected.object.scale);
  RawDouble(f, "object/density", expected.object.density);
  RawDouble(f, "object/mass", expected.object.mass);
  RawDouble(f, "object/friction", expected.object.friction);
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> inertia = expected.object.inertia;
  RawDataset(f, "object/inertia", H5T_IEEE_F64LE, {3, 3}, inertia.data(), H5T_NATIVE_DOUBLE);
  RawDataset(f, "object/com", H5T_IEEE_F64LE, {3}, expected.object.com.data(), H5T_NATIVE_DOUBLE);
  RawDouble(f, "object/volume", expected.object.volume);
  RawString(f, "gripper/type", "panda", style.fixed_length_strings);
  RawDouble(f, "gripper/configuration", 0.08);
  if (style.with_transforms) {
    std::vector<double> flat = TransformsToFlat(expected.T_obj_grasp);
    std::vector<double> rows;  // n×rows×4: drop the bottom rows for a wrong shape
    for (size_t i = 0; i < style.n; ++i) {
      for (hsize_t r = 0; r < style.transform_rows; ++r) {
        for (int c = 0; c < 4; ++c) rows.push_back(flat[i * 16 + r * 4 + c]);
      }
    }
    if (style.nan_at_grasp >= 0) rows[static_cast<size_t>(style.nan_at_grasp) * 16 + 3] = NAN;
    RawDataset(f,
               "grasps/transforms",
               style.float32_transforms ? H5T_IEEE_F32LE : H5T_IEEE_F64LE,
               {style.n, style.transform_rows, 4},
               rows.data(),
               H5T_NATIVE_DOUBLE);
    if (style.float32_transforms) {
      for (Eigen::Matrix4d& T : expected.T_obj_grasp) T = T.cast<float>().cast<double>();
    }
  }
  expected.object_in_gripper.resize(style.label_count, 1);
  if (style.bool_labels) {
    // h5py stores numpy bool as an enum over int8 with members FALSE = 0 and TRUE = 1.
    H5Handle type(H5Tenum_create(H5T_NATIVE_INT8), H5Tclose);
    const int8_t no = 0, yes = 1;
    H5Tenum_insert(type.get(), "FALSE", &no);
    H5Tenum_insert(type.get(), "TRUE", &yes);
    std::vector<int8_t> labels(expected.object_in_gripper.begin(),
                               expected.object_in_gripper.end());
    RawDataset(f,
               "grasps/qualities/flex/object_in_gripper",
               type.get(),
               {style.label_count},
               labels.data(),
               type.get());
  } else {
    std::vector<int64_t> labels(expected.object_in_gripper.begin(),
                                expected.object_in_gripper.end());
    RawDataset(f,
               "grasps/qualities/flex/object_in_gripper",
               H5T_STD_I64LE,
               {style.label_count},
               labels.data(),
               H5T_NATIVE_INT64);
  }
  // What ReadGraspFile should give back: nothing of ours, no motion fields.
  GraspSet acronym;
  acronym.object = expected.object;
  acronym.gripper_type = "panda";
  acronym.gripper_configuration = expected.gripper_configuration;
  acronym.T_obj_grasp = expected.T_obj_grasp;
  acronym.object_in_gripper = expected.object_in_gripper;
  return acronym;
}

// ------------------------------------------------------------------------------------------------

TEST(GraspFile, RoundTripKeepsEveryFieldExactly) {
  const std::string dir = TempDir("round_trip");
  const GraspSet set = MakeSet(257);
  WriteGraspFile(dir + "/a.h5", set);
  ExpectSameSets(set, ReadGraspFile(dir + "/a.h5"));
}

TEST(GraspFile, RoundTripAcrossChunkBoundariesAndEdgeShapes) {
  const std::string dir = TempDir("chunks");
  // 70000 grasps: 18 transform chunks (at most 4096 rows each) and two 1-D chunks.
  GraspSet big = MakeSet(70000, 5);
  big.gripper_configuration = {0.08, 0.0, 0.04};  // more than one value: stored 1-D
  WriteGraspFile(dir + "/big.h5", big);
  ExpectSameSets(big, ReadGraspFile(dir + "/big.h5"));

  GraspSet none = MakeSet(0);
  none.gripper_configuration.clear();
  none.producer.clear();
  none.options_json.clear();
  WriteGraspFile(dir + "/none.h5", none);
  ExpectSameSets(none, ReadGraspFile(dir + "/none.h5"));

  GraspSet sparse = MakeSet(10);  // optional fields left out
  sparse.closing_angular.clear();
  sparse.shaking_linear.clear();
  sparse.contact_count.clear();
  sparse.source.clear();
  WriteGraspFile(dir + "/sparse.h5", sparse);
  ExpectSameSets(sparse, ReadGraspFile(dir + "/sparse.h5"));
}

TEST(GraspFile, SameSetGivesByteIdenticalFiles) {
  const std::string dir = TempDir("bytes");
  const GraspSet set = MakeSet(5000, 9);
  WriteGraspFile(dir + "/a.h5", set);
  // HDF5 object headers hold times in seconds unless disabled: let the clock move on.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  WriteGraspFile(dir + "/b.h5", set);
  // EXPECT_TRUE, not EXPECT_EQ: a failure must not print megabytes of binary.
  const std::string a = ReadFileToString(dir + "/a.h5");
  EXPECT_TRUE(a == ReadFileToString(dir + "/b.h5")) << "a.h5 and b.h5 differ";
  WriteGraspFile(dir + "/a.h5", set);  // overwriting in place too
  EXPECT_TRUE(a == ReadFileToString(dir + "/a.h5")) << "the rewrite differs";
  GraspSet other = set;
  other.seed = 1;
  WriteGraspFile(dir + "/c.h5", other);
  EXPECT_FALSE(a == ReadFileToString(dir + "/c.h5")) << "a different seed gave the same bytes";
}

TEST(GraspFile, ReadsAcronymFilesWithoutOurFields) {
  const std::string dir = TempDir("acronym");
  AcronymStyle style;
  GraspSet expected = WriteAcronymStyle(dir + "/vlen.h5", style);
  GraspSet read = ReadGraspFile(dir + "/vlen.h5");
  ExpectSameSets(expected, read);
  EXPECT_TRUE(read.closing_linear.empty() && read.shaking_angular.empty());
  EXPECT_TRUE(read.reason.empty() && read.source.empty() && read.candidate_index.empty());
  EXPECT_TRUE(read.options_json.empty() && read.producer.empty());
  EXPECT_EQ(read.seed, 0u);

  // Variants other tools write: fixed-length strings, h5py bool labels, float32 transforms.
  style.fixed_length_strings = true;
  style.bool_labels = true;
  style.float32_transforms = true;
  expected = WriteAcronymStyle(dir + "/variants.h5", style);
  ExpectSameSets(expected, ReadGraspFile(dir + "/variants.h5"));
}

TEST(GraspFile, OurFilesHaveTheAcronymDatasetsWithAcronymTypes) {
  const std::string dir = TempDir("layout");
  WriteGraspFile(dir + "/a.h5", MakeSet(3));
  const H5Reader reader(dir + "/a.h5");
  for (const char* name : {"object/file",
                           "object/scale",
                           "object/density",
                           "object/mass",
                           "object/friction",
                           "object/inertia",
                           "object/com",
                           "object/volume",
                           "gripper/type",
                           "gripper/configuration",
                           "grasps/transforms",
                           "grasps/qualities/flex/object_in_gripper",
                           "grasps/qualities/flex/object_motion_during_shaking_angular"}) {
    EXPECT_TRUE(reader.Has(name)) << name;
  }
  const H5Dataset label = reader.Open("grasps/qualities/flex/object_in_gripper");
  H5Handle int64(H5Tcopy(H5T_STD_I64LE), H5Tclose);
  EXPECT_GT(H5Tequal(label.type.get(), int64.get()), 0);
  const H5Dataset transforms = reader.Open("grasps/transforms");
  EXPECT_EQ(transforms.shape, (std::vector<hsize_t>{3, 4, 4}));
  const H5Dataset file = reader.Open("object/file");
  EXPECT_GT(H5Tis_variable_str(file.type.get()), 0);
  EXPECT_TRUE(reader.Open("gripper/configuration").shape.empty());  // a scalar, as ACRONYM's
}

TEST(GraspFileErrors, MalformedFilesNameTheFileAndTheDataset) {
  const std::string dir = TempDir("errors");
  AcronymStyle style;

  style.transform_rows = 3;
  WriteAcronymStyle(dir + "/shape.h5", style);
  ExpectInputError(dir + "/shape.h5", {"'grasps/transforms'", "Nx4x4", "5x3x4"});

  style = AcronymStyle();
  style.label_count = 4;
  WriteAcronymStyle(dir + "/labels.h5", style);
  ExpectInputError(dir + "/labels.h5", {"'grasps/qualities/flex/object_in_gripper'", "5 entries"});

  style = AcronymStyle();
  style.with_transforms = false;
  WriteAcronymStyle(dir + "/missing.h5", style);
  ExpectInputError(dir + "/missing.h5", {"'grasps/transforms'", "missing"});

  style = AcronymStyle();
  style.nan_at_grasp = 2;
  WriteAcronymStyle(dir + "/nan.h5", style);
  ExpectInputError(dir + "/nan.h5", {"'grasps/transforms'", "entry 2", "not finite"});

  std::ofstream(dir + "/text.h5") << "grasps/transforms: not really\n";
  ExpectInputError(dir + "/text.h5", {"not an HDF5 file"});
  ExpectInputError(dir + "/absent.h5", {"no such file"});
}

TEST(GraspFileErrors, BadValuesInOurFieldsAreRejected) {
  const std::string dir = TempDir("our_errors");
  WriteGraspFile(dir + "/a.h5", MakeSet(4));
  // Replace datasets in a copy with raw HDF5: a short reason array, then an unknown reason.
  const auto rewrite = [&](const std::string& name, const std::vector<uint8_t>& values) {
    fs::copy_file(dir + "/a.h5", dir + "/b.h5", fs::copy_options::overwrite_existing);
    H5Handle file(H5Fopen((dir + "/b.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    ASSERT_GE(H5Ldelete(file.get(), name.c_str(), H5P_DEFAULT), 0);
    RawDataset(file.get(), name, H5T_STD_U8LE, {values.size()}, values.data(), H5T_NATIVE_UINT8);
  };
  rewrite("grasps/graspflow/reason", {0, 1, 2});
  ExpectInputError(dir + "/b.h5", {"'grasps/graspflow/reason'", "expected 4 entries"});
  rewrite("grasps/graspflow/reason", {0, 1, 2, 9});
  ExpectInputError(dir + "/b.h5", {"'grasps/graspflow/reason'", "entry 3 is 9"});
  rewrite("grasps/qualities/flex/object_in_gripper", {0, 1, 2, 1});
  ExpectInputError(dir + "/b.h5", {"'grasps/qualities/flex/object_in_gripper'", "not 0 or 1"});
}

TEST(GraspFileAtomic, NoTemporaryRemainsAndFailedWritesLeaveNoFile) {
  const std::string dir = TempDir("atomic");
  WriteGraspFile(dir + "/sub/a.h5", MakeSet(10));  // creates the folder
  EXPECT_EQ(FilesIn(dir + "/sub"), std::vector<std::string>{"a.h5"});

  GraspSet bad = MakeSet(10);
  bad.final_width.pop_back();
  EXPECT_THROW(WriteGraspFile(dir + "/sub/bad.h5", bad), std::invalid_argument);
  EXPECT_EQ(FilesIn(dir + "/sub"), std::vector<std::string>{"a.h5"});

  // The final rename fails (the destination is a non-empty folder): the temporary must go.
  fs::create_directories(dir + "/sub/taken.h5/inside");
  EXPECT_THROW(WriteGraspFile(dir + "/sub/taken.h5", MakeSet(10)), std::runtime_error);
  EXPECT_EQ(FilesIn(dir + "/sub"), (std::vector<std::string>{"a.h5", "taken.h5"}));
  EXPECT_TRUE(fs::is_directory(dir + "/sub/taken.h5"));

  // A failed rewrite leaves the previous file untouched.
  const std::string before = ReadFileToString(dir + "/sub/a.h5");
  EXPECT_THROW(WriteGraspFile(dir + "/sub/a.h5", bad), std::invalid_argument);
  EXPECT_TRUE(before == ReadFileToString(dir + "/sub/a.h5")) << "a.h5 changed";
}

TEST(GraspFileSet, CheckNamesTheBadField) {
  const auto expect_bad = [](const std::function<void(GraspSet&)>& change,
                             const std::string& field) {
    GraspSet set = MakeSet(6);
    change(set);
    try {
      set.Check();
      ADD_FAILURE() << "no error for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + field + "'"), std::string::npos) << e.what();
    }
  };
  EXPECT_NO_THROW(MakeSet(6).Check());
  expect_bad([](GraspSet& s) { s.closing_linear.push_back(0); }, "closing_linear");
  expect_bad([](GraspSet& s) { s.object_in_gripper.clear(); }, "object_in_gripper");
  expect_bad([](GraspSet& s) { s.object_in_gripper[1] = 2; }, "object_in_gripper");
  expect_bad([](GraspSet& s) { s.reason[0] = kNumGraspReasons; }, "reason");
  expect_bad([](GraspSet& s) { s.source[0] = kNumGraspSources; }, "source");
  expect_bad([](GraspSet& s) { s.final_width[2] = NAN; }, "final_width");
  expect_bad([](GraspSet& s) { s.candidate_index.pop_back(); }, "candidate_index");
  expect_bad([](GraspSet& s) { s.mining[0] = 2; }, "mining");
  expect_bad([](GraspSet& s) { s.perturbation[1][3] = std::nan(""); }, "perturbation");
  expect_bad([](GraspSet& s) { s.T_obj_grasp[0](3, 0) = 1; }, "T_obj_grasp");
  expect_bad([](GraspSet& s) { s.object.scale = 0; }, "object.scale");
  expect_bad([](GraspSet& s) { s.object.file.push_back('\0'); }, "object.file");
  GraspSet optional_empty = MakeSet(6);
  optional_empty.shaking_angular.clear();
  optional_empty.contact_count.clear();
  EXPECT_NO_THROW(optional_empty.Check());
}

TEST(GraspFileSet, AppendConcatenatesAndRejectsMismatches) {
  const GraspSet a = MakeSet(5, 1);
  const GraspSet b = MakeSet(7, 2);
  GraspSet all;  // a default set takes the first part's object, gripper and metadata
  all.Append(a);
  all.Append(b);
  ASSERT_EQ(all.size(), 12u);
  all.Check();
  EXPECT_EQ(all.object, a.object);
  EXPECT_EQ(all.producer, a.producer);
  EXPECT_EQ(all.T_obj_grasp[5], b.T_obj_grasp[0]);
  EXPECT_EQ(all.candidate_index[11], b.candidate_index[6]);
  EXPECT_EQ(all.reason[4], a.reason[4]);

  GraspSet other_object = MakeSet(3);
  other_object.object.mass = 1.0;
  const auto expect_rejected = [&](const GraspSet& part, const std::string& field) {
    GraspSet target = a;
    try {
      target.Append(part);
      ADD_FAILURE() << "no error for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + field + "'"), std::string::npos) << e.what();
    }
    ExpectSameSets(a, target);  // unchanged
  };
  expect_rejected(other_object, "object.mass");
  GraspSet no_width = MakeSet(3);
  no_width.final_width.clear();
  expect_rejected(no_width, "final_width");
  GraspSet other_gripper = MakeSet(3);
  other_gripper.gripper_type = "robotiq_2f85";
  expect_rejected(other_gripper, "gripper_type");
}

TEST(GraspFileSet, EnumNamesMatchTheFormatDocs) {
  EXPECT_STREQ(ToString(GraspReason::kHeld), "held");
  EXPECT_STREQ(ToString(GraspReason::kCollision), "collision");
  EXPECT_STREQ(ToString(GraspReason::kEmpty), "empty");
  EXPECT_STREQ(ToString(GraspReason::kLostWhileClosing), "lost_closing");
  EXPECT_STREQ(ToString(GraspReason::kLostWhileShaking), "lost_shaking");
  EXPECT_STREQ(ToString(GraspReason::kNotSimulated), "not_simulated");
  EXPECT_STREQ(ToString(static_cast<GraspReason>(kNumGraspReasons)), "unknown");
  EXPECT_STREQ(ToString(GraspSource::kAntipodal), "antipodal");
  EXPECT_STREQ(ToString(GraspSource::kRandom), "random");
  EXPECT_STREQ(ToString(GraspSource::kFarNegative), "far_negative");
  EXPECT_STREQ(ToString(GraspSource::kPerturbed), "perturbed");
  EXPECT_STREQ(ToString(GraspSource::kImported), "imported");
  EXPECT_STREQ(ToString(GraspSource::kOnPolicy), "on_policy");
}

// Mutated grasp files (issue 19): each ends in a set or an error naming the file — HDF5's own
// checks, ours of shapes and types, never a crash.
TEST(GraspFile, MutatedFilesEndInASetOrAClearError) {
  const std::string dir = TempDir("mutations");
  WriteGraspFile(dir + "/seed.h5", MakeSet(40));
  const testing::MutationTally tally = testing::RunMutations(
      dir + "/seed.h5", dir + "/mutated.h5", 300, [](const std::string& p) { ReadGraspFile(p); });
  EXPECT_GT(tally.refused, 30);
}

// Structural mutations (issue 19): valid HDF5 whose datasets are missing, retyped, reshaped,
// resized or declared with 2^32 unwritten rows — in our layout and in ACRONYM's (h5py's defaults,
// no graspflow group). Each ends in a set or an error naming the file, with no huge allocation.
TEST(GraspFile, StructurallyMutatedFilesEndInASetOrAClearError) {
  const std::string dir = TempDir("structural");
  WriteGraspFile(dir + "/ours.h5", MakeSet(40));
  WriteAcronymStyle(dir + "/acronym.h5", AcronymStyle{});
  for (const char* seed : {"ours.h5", "acronym.h5"}) {
    const testing::MutationTally tally = testing::RunH5Mutations(
        dir + "/" + seed, dir + "/mutated.h5", [](const std::string& p) { ReadGraspFile(p); });
    EXPECT_GT(tally.refused, tally.accepted) << seed;
    EXPECT_GT(tally.accepted, 0) << seed;  // optional datasets may go
  }
  // 2^32 rows declared on a few bytes: refused before anything is allocated.
  testing::WriteH5Mutation(
      dir + "/ours.h5", dir + "/huge.h5", "grasps/transforms", testing::H5Mutation::kHugeUnwritten);
  try {
    ReadGraspFile(dir + "/huge.h5");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("declares 4294967296x4x4 entries"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace gf
