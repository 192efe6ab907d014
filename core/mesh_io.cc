#include "core/mesh_io.h"

#include "core/child_process.h"
#include "core/errors.h"
#include "core/file_utils.h"
#include "core/options.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace gf {
namespace {

void AppendNode(const aiScene& scene,
                const aiNode& node,
                const aiMatrix4x4& parent_transform,
                bool parts_from_submeshes,
                TriangleMesh* mesh) {
  const aiMatrix4x4 transform = parent_transform * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& sub = *scene.mMeshes[node.mMeshes[m]];
    const int offset = static_cast<int>(mesh->vertices.size());
    for (unsigned v = 0; v < sub.mNumVertices; ++v) {
      const aiVector3D p = transform * sub.mVertices[v];
      mesh->vertices.emplace_back(p.x, p.y, p.z);
    }
    int part = -1;
    if (parts_from_submeshes) {
      const std::string name =
          sub.mName.length > 0 ? sub.mName.C_Str() : "part_" + std::to_string(node.mMeshes[m]);
      part = mesh->AddPart(name);
    }
    for (unsigned f = 0; f < sub.mNumFaces; ++f) {
      const aiFace& face = sub.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines; triangulation handled polygons
      mesh->faces.emplace_back(offset + static_cast<int>(face.mIndices[0]),
                               offset + static_cast<int>(face.mIndices[1]),
                               offset + static_cast<int>(face.mIndices[2]));
      if (part >= 0) mesh->face_parts.push_back(part);
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    AppendNode(scene, *node.mChildren[c], transform, parts_from_submeshes, mesh);
  }
}

// Some loaders trust the element counts in a header and try to allocate or loop over them (assimp's
// OFF reader spends about a minute on a file that claims 3.5e11 vertices). Every element takes at
// least one byte, so counts beyond the file size are rejected before assimp sees the file.
void CheckDeclaredElementCounts(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext != "off" && ext != "ply") return;
  std::ifstream in(path);
  std::string line;
  double declared = 0.0;  // double: the counts may not fit any integer type
  if (ext == "off") {
    // The counts follow the magic word, on the same line or the next non-comment one.
    std::string head;
    for (int lines = 0; lines < 2 && std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      head += line + " ";
      ++lines;
    }
    std::istringstream words(head);
    std::string magic;
    words >> magic;
    if (magic.find("OFF") == std::string::npos) return;  // let assimp report the format error
    double vertices = 0.0, faces = 0.0;
    if (words >> vertices >> faces) declared = vertices + faces;
  } else {
    bool ended = false;
    while (std::getline(in, line)) {
      if (line.rfind("end_header", 0) == 0) {
        ended = true;
        break;
      }
      std::istringstream words(line);
      std::string keyword, name;
      double count = 0.0;
      if (words >> keyword >> name >> count && keyword == "element") declared += count;
    }
    // assimp's PLY reader loops forever on a header that never ends (a truncated file).
    if (!ended) {
      throw InputError(path + ": header: no end_header line (corrupt or truncated PLY)");
    }
  }
  const double size = static_cast<double>(std::filesystem::file_size(path));
  if (declared > size) {
    std::ostringstream message;
    message << path << ": header: declares " << declared
            << " vertices and faces, but the file has only " << size
            << " bytes (corrupt or truncated)";
    throw InputError(message.str());
  }
}

// The loaded mesh as bytes, to cross from the reader process: counts, then the arrays.
template <typename T>
void Put(std::string* out, const T& value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

std::string SerializeMesh(const TriangleMesh& mesh) {
  std::string out;
  Put(&out, static_cast<uint64_t>(mesh.vertices.size()));
  Put(&out, static_cast<uint64_t>(mesh.faces.size()));
  Put(&out, static_cast<uint64_t>(mesh.face_parts.size()));
  Put(&out, static_cast<uint64_t>(mesh.part_names.size()));
  for (const Eigen::Vector3d& v : mesh.vertices)
    for (int k = 0; k < 3; ++k) Put(&out, v[k]);
  for (const Eigen::Vector3i& f : mesh.faces)
    for (int k = 0; k < 3; ++k) Put(&out, static_cast<int32_t>(f[k]));
  for (int p : mesh.face_parts) Put(&out, static_cast<int32_t>(p));
  for (const std::string& name : mesh.part_names) {
    Put(&out, static_cast<uint64_t>(name.size()));
    out += name;
  }
  return out;
}

TriangleMesh DeserializeMesh(const std::string& bytes, const std::string& path) {
  size_t at = 0;
  const auto get = [&](auto* value) {
    if (bytes.size() - at < sizeof(*value))
      throw InputError(path + ": the reader process returned a truncated mesh");
    std::memcpy(value, bytes.data() + at, sizeof(*value));
    at += sizeof(*value);
  };
  uint64_t vertices = 0, faces = 0, face_parts = 0, part_names = 0;
  get(&vertices);
  get(&faces);
  get(&face_parts);
  get(&part_names);
  if (vertices * 24 + faces * 12 + face_parts * 4 > bytes.size())
    throw InputError(path + ": the reader process returned a truncated mesh");
  TriangleMesh mesh;
  mesh.vertices.resize(vertices);
  for (Eigen::Vector3d& v : mesh.vertices)
    for (int k = 0; k < 3; ++k) get(&v[k]);
  mesh.faces.resize(faces);
  for (Eigen::Vector3i& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      int32_t index = 0;
      get(&index);
      f[k] = index;
    }
  }
  mesh.face_parts.resize(face_parts);
  for (int& p : mesh.face_parts) {
    int32_t part = 0;
    get(&part);
    p = part;
  }
  for (uint64_t k = 0; k < part_names; ++k) {
    uint64_t size = 0;
    get(&size);
    if (size > bytes.size() - at)
      throw InputError(path + ": the reader process returned a truncated mesh");
    mesh.part_names.push_back(bytes.substr(at, size));
    at += size;
  }
  return mesh;
}

// assimp's part of LoadMesh; runs in the reader process.
TriangleMesh ReadWithAssimp(const std::string& path, bool parts_from_submeshes) {
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure);
  if (scene == nullptr) {
    throw InputError(path + ": cannot be read as a mesh (" + importer.GetErrorString() + ")");
  }
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0 || scene->mRootNode == nullptr) {
    throw InputError(path + ": the file holds no complete mesh (empty or incomplete scene)");
  }
  TriangleMesh mesh;
  AppendNode(*scene, *scene->mRootNode, aiMatrix4x4(), parts_from_submeshes, &mesh);
  return mesh;
}

}  // namespace

bool IsMeshFileExtension(const std::string& path) {
  const std::string ext = LowerExtension(path);
  // Material and texture companions of OBJ files are never meshes, even where assimp lists them.
  if (ext.empty() || ext == "mtl" || ext == "png" || ext == "jpg" || ext == "txt") return false;
  return Assimp::Importer().IsExtensionSupported("." + ext);
}

void MeshLoadOptions::Check() const {
  CheckOption(std::isfinite(scale) && scale > 0.0, "scale", "a positive number");
  CheckOption(reader_timeout_seconds > 0.0, "reader_timeout_seconds", "a positive time in s");
}

void MeshValidationOptions::Check() const {
  CheckOption(min_extent > 0.0, "min_extent", "a positive length in metres");
  CheckOption(max_extent > min_extent, "max_extent", "a length greater than min_extent");
  CheckOption(max_faces > 0, "max_faces", "a positive count");
}

TriangleMesh LoadMesh(const std::string& path, const MeshLoadOptions& options) {
  options.Check();
  if (!FileExists(path)) throw InputError(path + ": no such file");
  CheckDeclaredElementCounts(path);
  TriangleMesh mesh = DeserializeMesh(
      RunInChildProcess(
          [&] { return SerializeMesh(ReadWithAssimp(path, options.parts_from_submeshes)); },
          options.reader_timeout_seconds,
          path),
      path);
  if (mesh.faces.empty()) throw InputError(path + ": faces: the file holds no triangles");
  for (Eigen::Vector3d& v : mesh.vertices) v *= options.scale;
  return mesh;
}

void ValidateMesh(const TriangleMesh& mesh,
                  const std::string& file,
                  const MeshValidationOptions& options) {
  options.Check();
  if (mesh.faces.empty()) throw InputError(file + ": faces: expected at least one triangle");
  if (static_cast<int64_t>(mesh.faces.size()) > options.max_faces) {
    throw InputError(file + ": faces: " + std::to_string(mesh.faces.size()) +
                     " triangles, expected at most " + std::to_string(options.max_faces) +
                     " (simplify the mesh or raise max_faces)");
  }
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      throw InputError(file + ": vertices: vertex " + std::to_string(i) +
                       " has a non-finite coordinate");
    }
  }
  const int n = static_cast<int>(mesh.vertices.size());
  size_t degenerate = 0;
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const Eigen::Vector3i& f = mesh.faces[i];
    if (f.minCoeff() < 0 || f.maxCoeff() >= n) {
      throw InputError(file + ": faces: face " + std::to_string(i) +
                       " indexes a vertex out of range [0, " + std::to_string(n) + ")");
    }
    if (FaceArea(mesh, static_cast<int>(i)) <= 0.0) ++degenerate;
  }
  if (degenerate == mesh.faces.size()) {
    throw InputError(file + ": faces: all " + std::to_string(degenerate) +
                     " triangles are degenerate (zero area)");
  }
  const MassProperties props = ComputeMassProperties(mesh);
  const double extent = props.Extent().maxCoeff();
  if (extent < options.min_extent || extent > options.max_extent) {
    std::ostringstream message;
    message << file << ": extent: largest side " << extent << " m, expected between "
            << options.min_extent << " and " << options.max_extent
            << " m (wrong units? set the scale option)";
    throw InputError(message.str());
  }
}

void WriteObjectPly(const std::string& path, const TriangleMesh& mesh) {
  if (mesh.HasParts() && mesh.face_parts.size() != mesh.faces.size()) {
    throw std::invalid_argument(path + ": face_parts must have one entry per face");
  }
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment graspflow object mesh, metres\n";
  for (size_t i = 0; i < mesh.part_names.size(); ++i) {
    header << "comment part " << i << " " << mesh.part_names[i] << "\n";
  }
  header << "element vertex " << mesh.vertices.size() << "\n"
         << "property double x\nproperty double y\nproperty double z\n"
         << "element face " << mesh.faces.size() << "\n"
         << "property list uchar int vertex_indices\nproperty int part\nend_header\n";
  std::string body = header.str();
  body.reserve(body.size() + mesh.vertices.size() * 24 + mesh.faces.size() * 17);
  const auto put = [&body](const void* data, size_t size) {
    body.append(static_cast<const char*>(data), size);
  };
  for (const Eigen::Vector3d& v : mesh.vertices) put(v.data(), 24);
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const unsigned char three = 3;
    put(&three, 1);
    put(mesh.faces[i].data(), 12);
    const int32_t part = mesh.HasParts() ? mesh.face_parts[i] : -1;
    put(&part, 4);
  }
  WriteFileAtomically(path, body);
}

TriangleMesh ReadObjectPly(const std::string& path) {
  const std::string data = ReadFileToString(path);
  const size_t end = data.find("end_header\n");
  if (data.rfind("ply\nformat binary_little_endian 1.0\n", 0) != 0 || end == std::string::npos) {
    throw InputError(path + ": header: expected a binary little-endian GraspFlow object PLY");
  }
  std::istringstream header(data.substr(0, end));
  TriangleMesh mesh;
  size_t num_vertices = 0, num_faces = 0;
  std::string line;
  std::string properties;
  while (std::getline(header, line)) {
    std::istringstream words(line);
    std::string w0, w1;
    words >> w0 >> w1;
    if (w0 == "comment" && w1 == "part") {
      size_t index;
      std::string name;
      words >> index >> name;
      if (index != mesh.part_names.size()) {
        throw InputError(path + ": header: part names out of order at '" + line + "'");
      }
      mesh.part_names.push_back(name);
    } else if (w0 == "element" && w1 == "vertex") {
      words >> num_vertices;
    } else if (w0 == "element" && w1 == "face") {
      words >> num_faces;
    } else if (w0 == "property") {
      properties += line + "\n";
    }
  }
  if (properties !=
      "property double x\nproperty double y\nproperty double z\n"
      "property list uchar int vertex_indices\nproperty int part\n") {
    throw InputError(path + ": header: properties differ from the GraspFlow object PLY layout");
  }
  const size_t offset = end + std::strlen("end_header\n");
  if (data.size() != offset + num_vertices * 24 + num_faces * 17) {
    throw InputError(path + ": body: size does not match the " + std::to_string(num_vertices) +
                     " vertices and " + std::to_string(num_faces) + " faces in the header");
  }
  const char* cursor = data.data() + offset;
  mesh.vertices.resize(num_vertices);
  for (Eigen::Vector3d& v : mesh.vertices) {
    std::memcpy(v.data(), cursor, 24);
    cursor += 24;
  }
  mesh.faces.resize(num_faces);
  bool labelled = !mesh.part_names.empty();
  if (labelled) mesh.face_parts.resize(num_faces);
  for (size_t i = 0; i < num_faces; ++i) {
    if (*cursor != 3)
      throw InputError(path + ": faces: face " + std::to_string(i) + " is not a triangle");
    std::memcpy(mesh.faces[i].data(), cursor + 1, 12);
    int32_t part;
    std::memcpy(&part, cursor + 13, 4);
    cursor += 17;
    if (labelled) {
      if (part < 0 || part >= static_cast<int>(mesh.part_names.size())) {
        throw InputError(path + ": part: face " + std::to_string(i) + " has part " +
                         std::to_string(part) + ", expected 0.." +
                         std::to_string(mesh.part_names.size() - 1));
      }
      mesh.face_parts[i] = part;
    }
  }
  return mesh;
}

}  // namespace gf
