// Triangle meshes for the path-traced training scenes (docs/renderer.md, "Mesh scenes"): loading
// (OBJ, PLY, STL, OFF, ... through assimp), consistent face orientation and shading normals that
// are smooth except across creases.
//
// Coordinates are the file's own until a scene places the mesh (mesh_scene.hpp); loadMesh
// centres the mesh on its bounding-box centre and scales it to a unit bounding radius, since
// the files' units and orientations are arbitrary.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "clps/render/random.hpp"

namespace clps::render {

struct TriangleMesh {
  std::string name;                               // the file's stem, or a test's label
  std::vector<Vec3> positions;                    // vertices
  std::vector<std::array<uint32_t, 3>> triangles;  // counter-clockwise seen from outside where orientable
  std::vector<Vec3> cornerNormals;                // shading normals, 3 per triangle (corner k of triangle t at 3 t + k)

  size_t triangleCount() const { return triangles.size(); }
  Vec3 faceNormal(size_t t) const;  // unit geometric normal of triangle t (right-hand rule)
  double area() const;
};

struct MeshPreparation {
  // Faces meeting at an angle above this keep separate normals at their shared vertices (a
  // crease); below it the vertex normal is the angle-weighted mean of the faces around it.
  double creaseDegrees = 40;
};

// Orients every connected component's faces consistently (neighbours across a shared edge
// traverse it in opposite directions), then turns each closed component outward (positive signed
// volume). Non-manifold edges (three or more faces) do not propagate orientation.
void orientFaces(TriangleMesh& mesh);

// Per-corner shading normals: at each corner, the angle-weighted mean of the normals of the faces
// around that vertex that are within `creaseDegrees` of the corner's own face (so a crease
// stays sharp and a smooth region is smooth).
void computeCornerNormals(TriangleMesh& mesh, double creaseDegrees);

// Drops degenerate triangles (zero area, repeated vertices) and unused vertices; orients the
// faces, computes the corner normals. Throws clps::Error naming `what` when nothing is left.
void prepareMesh(TriangleMesh& mesh, const MeshPreparation& prep, const std::string& what);

// Reads a mesh file with assimp (every format it reads; polygons triangulated), refusing with a
// clps::Error that names the file: missing or not a regular file, unreadable or not a mesh, no
// triangles, a non-finite coordinate, every triangle degenerate. The mesh is then prepared
// (prepareMesh), centred and scaled to a unit bounding radius (bounding box centre, farthest
// vertex at distance 1).
TriangleMesh loadMesh(const std::filesystem::path& file, const MeshPreparation& prep = {});

// The mesh files of a folder (extensions assimp reads, case-insensitive; sorted by name), or the
// file itself. Throws clps::Error naming the folder when it holds none.
std::vector<std::filesystem::path> meshFilesIn(const std::filesystem::path& folderOrFile);

// Writes an ASCII PLY with per-corner normals (each triangle's three corners as their own
// vertices), for Blender and for looking at a mesh; atomically.
void writePly(const TriangleMesh& mesh, const std::filesystem::path& file);

}  // namespace clps::render
