// Structural mutations of an HDF5 file, for the readers' mutation tests (issue 19): the byte
// mutations of mutations.h mostly break HDF5's own structures, which libhdf5 refuses; these keep
// the file valid HDF5 and break what our readers expect of it — every dataset of a valid file in
// turn deleted, made a string, made int8, filled with NaN, given another rank, one entry fewer or
// more, emptied, or declared with 2^32 rows that are never written (a huge count in a header).
#pragma once

#include "common/mutations.h"
#include <hdf5.h>

#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace gf {
namespace testing {

enum class H5Mutation {
  kDeleted,
  kString,
  kInt8,
  kNaN,
  kRankPlusOne,
  kOneFewer,
  kOneMore,
  kEmpty,
  kHugeUnwritten
};
inline constexpr int kH5MutationCount = 9;

namespace internal {
inline void CollectDatasets(hid_t group, const std::string& prefix, std::vector<std::string>* out) {
  std::vector<std::string> children;
  H5Literate(
      group,
      H5_INDEX_NAME,
      H5_ITER_INC,
      nullptr,
      [](hid_t, const char* child, const H5L_info_t*, void* names) -> herr_t {
        static_cast<std::vector<std::string>*>(names)->push_back(child);
        return 0;
      },
      &children);
  for (const std::string& child : children) {
    const hid_t object = H5Oopen(group, child.c_str(), H5P_DEFAULT);
    if (object < 0) continue;
    const std::string name = prefix + child;
    if (H5Iget_type(object) == H5I_DATASET) out->push_back(name);
    if (H5Iget_type(object) == H5I_GROUP) CollectDatasets(object, name + "/", out);
    H5Oclose(object);
  }
}
}  // namespace internal

// The datasets of `path`, by full name ("grasps/transforms"), in name order.
inline std::vector<std::string> H5DatasetNames(const std::string& path) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error(path + ": cannot open");
  std::vector<std::string> names;
  internal::CollectDatasets(file, "", &names);
  H5Fclose(file);
  return names;
}

// Writes to `to` a copy of `from` whose dataset `name` is replaced as `mutation` says.
inline void WriteH5Mutation(const std::string& from,
                            const std::string& to,
                            const std::string& name,
                            H5Mutation mutation) {
  const hid_t source = H5Fopen(from.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t target = H5Fcreate(to.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (source < 0 || target < 0) throw std::runtime_error(from + " -> " + to + ": cannot open");
  H5Literate(
      source,
      H5_INDEX_NAME,
      H5_ITER_INC,
      nullptr,
      [](hid_t group, const char* child, const H5L_info_t*, void* out) -> herr_t {
        return H5Ocopy(group, child, *static_cast<hid_t*>(out), child, H5P_DEFAULT, H5P_DEFAULT);
      },
      const_cast<hid_t*>(&target));

  // The original's shape, then the replacement.
  std::vector<hsize_t> shape;
  {
    const hid_t dataset = H5Dopen2(source, name.c_str(), H5P_DEFAULT);
    const hid_t space = H5Dget_space(dataset);
    shape.resize(static_cast<size_t>(H5Sget_simple_extent_ndims(space)));
    H5Sget_simple_extent_dims(space, shape.data(), nullptr);
    H5Sclose(space);
    H5Dclose(dataset);
  }
  H5Ldelete(target, name.c_str(), H5P_DEFAULT);
  if (shape.empty()) shape = {1};  // a scalar: mutated as a 1-entry array
  hid_t type = H5T_NATIVE_DOUBLE;
  double fill = 0.0;
  switch (mutation) {
    case H5Mutation::kDeleted:
      break;
    case H5Mutation::kString:
      shape = {};
      break;
    case H5Mutation::kInt8:
      type = H5T_NATIVE_INT8;
      break;
    case H5Mutation::kNaN:
      fill = std::numeric_limits<double>::quiet_NaN();
      break;
    case H5Mutation::kRankPlusOne:
      shape.push_back(2);
      break;
    case H5Mutation::kOneFewer:
      shape[0] = shape[0] > 0 ? shape[0] - 1 : 0;
      break;
    case H5Mutation::kOneMore:
      shape[0] += 1;
      break;
    case H5Mutation::kEmpty:
      shape[0] = 0;
      break;
    case H5Mutation::kHugeUnwritten:
      shape[0] = hsize_t{1} << 32;
      break;
  }
  if (mutation == H5Mutation::kString) {
    const hid_t string_type = H5Tcopy(H5T_C_S1);
    H5Tset_size(string_type, 4);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t dataset =
        H5Dcreate2(target, name.c_str(), string_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(dataset, string_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, "abc");
    H5Dclose(dataset);
    H5Sclose(space);
    H5Tclose(string_type);
  } else if (mutation != H5Mutation::kDeleted) {
    const hid_t space = H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    hsize_t count = 1;
    for (const hsize_t n : shape) count *= n;
    if (mutation == H5Mutation::kHugeUnwritten) {
      // Chunked, no chunk written: a few bytes on disk declare 2^32 rows.
      std::vector<hsize_t> chunk(shape.size(), 1);
      H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
    }
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    const hid_t dataset = H5Dcreate2(target, name.c_str(), type, space, lcpl, dcpl, H5P_DEFAULT);
    if (mutation != H5Mutation::kHugeUnwritten && count > 0) {
      const std::vector<double> values(count, fill);
      H5Dwrite(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    }
    H5Dclose(dataset);
    H5Pclose(lcpl);
    H5Pclose(dcpl);
    H5Sclose(space);
  }
  H5Fclose(target);
  H5Fclose(source);
}

// Every structural mutation of every dataset of `original`, each read as RunReaderOn says.
inline MutationTally RunH5Mutations(const std::string& original,
                                    const std::string& path,
                                    const std::function<void(const std::string&)>& read) {
  const std::vector<std::string> names = H5DatasetNames(original);
  EXPECT_FALSE(names.empty()) << original;
  const auto write = [&](int i, const std::string& to) {
    WriteH5Mutation(original,
                    to,
                    names[static_cast<size_t>(i / kH5MutationCount)],
                    static_cast<H5Mutation>(i % kH5MutationCount));
  };
  return RunReaderOn("structural mutations of " + original,
                     path,
                     static_cast<int>(names.size()) * kH5MutationCount,
                     write,
                     read);
}

}  // namespace testing
}  // namespace gf
