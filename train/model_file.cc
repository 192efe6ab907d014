#include "train/model_file.h"

#include "core/child_process.h"
#include "core/errors.h"
#include "core/file_utils.h"

#include <nlohmann/json.hpp>

#include <sstream>

namespace gf {

namespace {

constexpr const char* kFormat = "graspflow-stability-evaluator";
constexpr const char* kVaeFormat = "graspflow-grasp-vae";
constexpr int64_t kVersion = 1;

std::string ReadString(torch::serialize::InputArchive& archive, const std::string& key) {
  c10::IValue value;
  archive.read(key, value);
  if (!value.isString()) throw std::runtime_error("'" + key + "' is not a string");
  return value.toStringRef();
}

void WriteArchive(const std::string& path, torch::serialize::OutputArchive& archive) {
  const size_t slash = path.find_last_of('/');
  if (slash != std::string::npos) CreateDirectories(path.substr(0, slash));
  // Serialised in memory, then written by us: libtorch's file writer throws from a destructor when
  // the disk is full, which ends the process (std::terminate) instead of naming the file.
  std::ostringstream bytes;
  archive.save_to(bytes);
  AtomicFile file(path);
  WriteWholeFile(file.temp_path(), bytes.str(), path);
  file.Commit();
}

// The fields both model kinds share, before "model".
void WriteHeader(torch::serialize::OutputArchive& archive,
                 const char* format,
                 const NetworkOptions& network,
                 const std::string& options_json,
                 const std::string& gripper_name,
                 const std::vector<Eigen::Vector3d>& control_points) {
  archive.write("format", c10::IValue(std::string(format)));
  archive.write("version", c10::IValue(kVersion));
  archive.write("network", c10::IValue(OptionsToJson(network)));
  archive.write("options", c10::IValue(options_json));
  archive.write("gripper_name", c10::IValue(gripper_name));
  torch::Tensor points = torch::empty({int64_t(control_points.size()), 3}, torch::kFloat64);
  for (size_t i = 0; i < control_points.size(); ++i)
    for (int k = 0; k < 3; ++k) points[i][k] = control_points[i][k];
  archive.write("control_points", points);
}

struct Header {
  NetworkOptions network;
  std::string options_json, gripper_name;
  std::vector<Eigen::Vector3d> control_points;
};

std::string FormatOf(torch::serialize::InputArchive& archive) {
  try {
    return ReadString(archive, "format");
  } catch (const std::exception&) {
    return "";
  }
}

// Checks the format (naming the other model kind when it is that one) and reads the shared fields.
Header ReadHeader(torch::serialize::InputArchive& archive,
                  const std::string& path,
                  const std::string& expected) {
  const std::string format = FormatOf(archive);
  if (format != expected) {
    const std::string what = format == kFormat ? " (this is a stability model)"
                             : format == kVaeFormat
                                 ? " (this is a grasp VAE: pass it as --vae_model)"
                                 : "";
    throw InputError(path + ": field 'format': expected a gf-train " +
                     (expected == kFormat ? std::string("stability model") : "grasp VAE") + " (" +
                     expected + ")" + what);
  }
  c10::IValue version;
  archive.read("version", version);
  if (!version.isInt() || version.toInt() != kVersion) {
    throw InputError(path + ": field 'version': expected " + std::to_string(kVersion));
  }
  Header h;
  h.network = NetworkOptionsFromJson(ReadString(archive, "network"), path);
  h.options_json = ReadString(archive, "options");
  h.gripper_name = ReadString(archive, "gripper_name");
  torch::Tensor points;
  archive.read("control_points", points);
  if (points.dim() != 2 || points.size(1) != 3 || points.size(0) < 1) {
    throw InputError(path + ": field 'control_points': expected an n×3 array");
  }
  points = points.to(torch::kFloat64).contiguous();
  for (int64_t i = 0; i < points.size(0); ++i) {
    h.control_points.emplace_back(
        points[i][0].item<double>(), points[i][1].item<double>(), points[i][2].item<double>());
  }
  return h;
}

// The longest the child's read of a model file may take (ReadModelArchive). The paper-size model
// (configs/train/*_paper.json) reads in well under a second.
constexpr double kModelReaderTimeoutSeconds = 120.0;

// Runs `read` on the loaded archive; libtorch's and other failures become one-line InputErrors
// "<path>: not a readable gf-train <kind> (...)".
//
// libtorch itself crashes on some damaged archives (a segmentation fault in its TorchScript type
// parser, torch::jit::ScriptTypeParser, found by make fuzz's model_file target within 300 inputs),
// so the file is read first in a forked child process (core/child_process.h), as the HDF5, assimp
// and PCL readers are: a crash or a hang there becomes an InputError naming the file, and only a
// file the child read through is read here. The child computes on one thread (OpenMP's pool is not
// carried across fork()) and may allocate at most kReaderMemoryHeadroomBytes (the fuzzer made
// libtorch ask for 2.4 GB).
template <typename Read>
void ReadModelArchive(const std::string& path, const std::string& kind, const Read& read) {
  if (!FileExists(path)) throw InputError(path + ": no such " + kind);
  const auto read_once = [&] {
    try {
      torch::serialize::InputArchive archive;
      archive.load_from(path, torch::Device(torch::kCPU));
      read(archive);
    } catch (const InputError&) {
      throw;
    } catch (const c10::Error& e) {
      // libtorch's message carries its C++ backtrace: keep the first line of the message alone.
      const std::string message = e.what_without_backtrace();
      throw InputError(path + ": not a readable gf-train " + kind +
                       " (libtorch: " + message.substr(0, message.find('\n')) + ")");
    } catch (const std::exception& e) {
      const std::string message = e.what();
      throw InputError(path + ": not a readable gf-train " + kind + " (" +
                       message.substr(0, std::min<size_t>(message.find('\n'), 300)) + ")");
    }
  };
  RunInChildProcess(
      [&] {
        torch::set_num_threads(1);
        read_once();
        return std::string();
      },
      kModelReaderTimeoutSeconds,
      path,
      kReaderMemoryHeadroomBytes);
  read_once();
}

}  // namespace

NetworkOptions NetworkOptionsFromJson(const std::string& json, const std::string& where) {
  NetworkOptions options;
  OptionRegistry registry;
  options.Register(&registry);
  try {
    const nlohmann::json parsed = nlohmann::json::parse(json);
    if (!parsed.is_object()) throw InputError(where + ": field 'network': expected a JSON object");
    for (const auto& item : parsed.items()) {
      const nlohmann::json& v = item.value();
      registry.Set(item.key(), v.is_string() ? v.get<std::string>() : v.dump());
    }
    options.Check();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": field 'network': expected network options as JSON (" +
                     std::string(e.what()) + ")");
  } catch (const OptionError& e) {
    throw InputError(where + ": field 'network': " + e.what());
  }
  return options;
}

void WriteModelFile(const std::string& path,
                    GraspEvaluatorNet& net,
                    const std::string& options_json,
                    const std::string& gripper_name,
                    const std::vector<Eigen::Vector3d>& control_points) {
  torch::serialize::OutputArchive archive;
  WriteHeader(archive, kFormat, net->options(), options_json, gripper_name, control_points);
  torch::serialize::OutputArchive model;
  net->save(model);
  archive.write("model", model);
  WriteArchive(path, archive);
}

ModelFile ReadModelFile(const std::string& path) {
  ModelFile out;
  ReadModelArchive(path, "model file", [&](torch::serialize::InputArchive& archive) {
    Header h = ReadHeader(archive, path, kFormat);
    out.network = h.network;
    out.options_json = std::move(h.options_json);
    out.gripper_name = std::move(h.gripper_name);
    out.control_points = std::move(h.control_points);
    out.net = GraspEvaluatorNet(out.network);
    torch::serialize::InputArchive model;
    archive.read("model", model);
    out.net->load(model);
    out.net->eval();
  });
  return out;
}

void WriteVaeModelFile(const std::string& path,
                       GraspVaeNet& net,
                       const std::string& options_json,
                       const std::string& gripper_name,
                       const std::vector<Eigen::Vector3d>& control_points) {
  torch::serialize::OutputArchive archive;
  WriteHeader(archive, kVaeFormat, net->network(), options_json, gripper_name, control_points);
  archive.write("latent", c10::IValue(int64_t(net->latent())));
  torch::serialize::OutputArchive model;
  net->save(model);
  archive.write("model", model);
  WriteArchive(path, archive);
}

VaeModelFile ReadVaeModelFile(const std::string& path) {
  VaeModelFile out;
  ReadModelArchive(path, "model file", [&](torch::serialize::InputArchive& archive) {
    Header h = ReadHeader(archive, path, kVaeFormat);
    out.network = h.network;
    out.options_json = std::move(h.options_json);
    out.gripper_name = std::move(h.gripper_name);
    out.control_points = std::move(h.control_points);
    c10::IValue latent;
    archive.read("latent", latent);
    if (!latent.isInt() || latent.toInt() < 1 || latent.toInt() > 256) {
      throw InputError(path + ": field 'latent': expected an integer in [1, 256]");
    }
    out.latent = static_cast<int>(latent.toInt());
    out.net = GraspVaeNet(out.network,
                          out.latent,
                          ControlPointCentroid(out.control_points),
                          static_cast<int>(out.control_points.size()));
    torch::serialize::InputArchive model;
    archive.read("model", model);
    out.net->load(model);
    out.net->eval();
  });
  return out;
}

void WriteCheckpoint(const std::string& path,
                     torch::nn::Module& net,
                     torch::optim::Adam& optimizer,
                     const CheckpointInfo& info) {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string("graspflow-train-checkpoint")));
  archive.write("epoch", c10::IValue(int64_t(info.epoch)));
  archive.write("history", c10::IValue(info.history_json));
  archive.write("resume_key", c10::IValue(info.resume_key));
  torch::serialize::OutputArchive model, adam;
  net.save(model);
  optimizer.save(adam);
  archive.write("model", model);
  archive.write("optimizer", adam);
  WriteArchive(path, archive);
}

CheckpointInfo ReadCheckpoint(const std::string& path,
                              torch::nn::Module& net,
                              torch::optim::Adam& optimizer) {
  CheckpointInfo info;
  ReadModelArchive(path, "checkpoint", [&](torch::serialize::InputArchive& archive) {
    c10::IValue epoch;
    archive.read("epoch", epoch);
    if (!epoch.isInt() || epoch.toInt() < 0 || epoch.toInt() > 1000000) {
      throw InputError(path + ": field 'epoch': expected an integer in [0, 1000000]");
    }
    info.epoch = static_cast<int>(epoch.toInt());
    info.history_json = ReadString(archive, "history");
    info.resume_key = ReadString(archive, "resume_key");
    torch::serialize::InputArchive model, adam;
    archive.read("model", model);
    archive.read("optimizer", adam);
    net.load(model);
    optimizer.load(adam);
  });
  return info;
}

}  // namespace gf
