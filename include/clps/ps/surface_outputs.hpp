// Files of an integrated surface (docs/integration.md, "Outputs"), built in memory and written in
// one step with a tool's other outputs (writeOutputFiles):
//   depth.npy          float32 [H][W], camera z (toward the camera), NaN outside the surface
//   depth16.png        16-bit grey: 0 outside, value v in [1, 65535] inside with z = offset + scale v
//   depth_shaded.png   8-bit grey: the mesh drawn with a depth buffer, lit from the upper left by its
//                      own face normals (the shape the depth gives), from the camera or turned
//   depth.json         what writeSurfaceFiles records (below)
//   mesh.ply           binary little-endian PLY: a vertex per surface pixel (x, y, z, the given
//                      normal, optionally an RGB colour), two triangles per 2 x 2 block of surface
//                      pixels, counter-clockwise as the camera sees them
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clps/ps/integration.hpp"
#include "clps/util/atomic_file.hpp"

namespace clps::ps {

// The bytes of each file.
std::string encodeDepthNpy(const Surface& surface);

struct DepthPngScale {
  double scale = 1, offset = 0;  // z = offset + scale * value
};
std::string encodeDepthPng16(const Surface& surface, DepthPngScale& scale);

// yawDegrees: the view turned about the vertical axis (0: the camera's own view; 60: from the
// right of the object).
std::string encodeShadedDepthPng(const Surface& surface, double yawDegrees = 0);

// The mesh of a surface: a vertex per surface pixel (row-major), two triangles per 2 x 2 block of
// surface pixels, counter-clockwise as the camera sees them (what mesh.ply holds).
struct Mesh {
  std::vector<float> vertices;     // [V][3] camera coordinates (Surface::point)
  std::vector<float> normals;      // [V][3] the given normals at those pixels
  std::vector<uint8_t> grey;       // [V] albedo colour (255 at the 99th percentile), empty without albedo
  std::vector<int32_t> faces;      // [F][3] vertex indices
  std::vector<int32_t> pixel;      // [V] the pixel (row * width + col) of each vertex
};
// normals [H][W][3] (the vertex normals); albedo [H][W] grey or empty (no colours).
Mesh buildMesh(const Surface& surface, const std::vector<float>& normals, const std::vector<float>& albedo = {});

struct MeshCounts {
  size_t vertices = 0, faces = 0;
};
// normals [H][W][3] (the vertex normals); albedo [H][W] grey (vertex colours: 255 at the 99th
// percentile of the surface's albedo) or empty (no colours).
std::string encodePlyMesh(const Surface& surface, const std::vector<float>& normals, const std::vector<float>& albedo,
                          MeshCounts& counts);

// The tools' outputs of a surface: depth.npy, depth16.png, depth_shaded.png, mesh.ply when
// `withMesh`, and depth.json (method, camera, components, iterations, time, the PNG's scale and
// offset, the mesh's counts), whose content is also `record`.
struct SurfaceFiles {
  std::vector<OutputFile> files;
  nlohmann::json record;
};
SurfaceFiles encodeSurfaceFiles(const Surface& surface, const IntegrationOptions& options, const std::vector<float>& normals,
                                const std::vector<float>& albedo, bool withMesh, double shadedYawDegrees = 0);
// encodeSurfaceFiles written into `folder` in one step (writeOutputFiles); returns the record.
nlohmann::json writeSurfaceFiles(const std::filesystem::path& folder, const Surface& surface, const IntegrationOptions& options,
                                 const std::vector<float>& normals, const std::vector<float>& albedo, bool withMesh,
                                 double shadedYawDegrees = 0);

}  // namespace clps::ps
