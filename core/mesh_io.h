// Reading meshes in any format assimp knows, checking them, and the toolchain's own object PLY.
#pragma once

#include "core/mesh.h"

#include <string>

namespace gf {

struct MeshLoadOptions {
  // Multiplies every coordinate after loading (e.g. 0.001 for files in millimetres).
  double scale = 1.0;
  // Label each face with the name of the sub-mesh it came from ("part_<i>" when unnamed).
  bool parts_from_submeshes = false;
  // assimp reads in a child process (core/child_process.h), stopped after this long: some corrupt
  // files make it loop forever. The slowest good file measured (gf-bench-import) took 7 s.
  double reader_timeout_seconds = 300.0;
  void Check() const;
};

// Loads any file assimp reads (OBJ, STL, PLY, OFF, glTF, DAE, 3DS, ...), triangulated, with every
// sub-mesh merged into one mesh in the file's root frame (node transforms applied) and then scaled.
// Points and lines are dropped. Throws InputError naming the file when assimp cannot read it,
// crashes or hangs on it (it runs in a child process), or the file holds no triangles.
TriangleMesh LoadMesh(const std::string& path, const MeshLoadOptions& options = {});

// True for file extensions assimp can import ("obj", "STL", ...; case-insensitive).
bool IsMeshFileExtension(const std::string& path);

struct MeshValidationOptions {
  double min_extent = 0.005;    // m, the largest bounding-box side must be at least this
  double max_extent = 2.0;      // m, ... and at most this (a table-top object, not a building)
  int64_t max_faces = 2000000;  // more faces than this is almost certainly a scan to be simplified
  void Check() const;
};

// Rejects what no repair can fix: no faces, non-finite coordinates, indices out of range, all faces
// degenerate, an absurd size or face count. Throws InputError "file: field: what was expected".
void ValidateMesh(const TriangleMesh& mesh,
                  const std::string& file,
                  const MeshValidationOptions& options = {});

// The toolchain's object mesh file: binary little-endian PLY with double vertices, one int `part`
// per face and the part names in `comment part <index> <name>` header lines (format in
// docs/formats.md). Other tools (MeshLab, assimp, trimesh) read it as an ordinary PLY. Written
// atomically.
void WriteObjectPly(const std::string& path, const TriangleMesh& mesh);
// Reads a file written by WriteObjectPly; throws InputError for anything else.
TriangleMesh ReadObjectPly(const std::string& path);

}  // namespace gf
