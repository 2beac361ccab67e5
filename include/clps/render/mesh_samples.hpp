// Training samples from path-traced mesh scenes (docs/samples.md, "Mesh scenes"): random scenes
// of meshes (sampleMeshScene), each rendered once under all of its ~1,000-1,300 lights into a
// pooled scene, from which many samples are cut. Each sample draws its own light intensities,
// calibration error, ambient level, exposure and sensor, then its patch centre, rotation and
// light subset as every training sample does (TrainingScene over a PooledMeshScene).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "clps/render/brdf.hpp"
#include "clps/render/geometry.hpp"
#include "clps/render/mesh.hpp"
#include "clps/render/mesh_scene.hpp"

namespace clps::render {

// The meshes scenes are drawn from, loaded once (loadMesh: centred, unit bounding radius).
struct MeshLibrary {
  std::vector<std::shared_ptr<const TriangleMesh>> meshes;
  std::vector<std::string> names;  // the files' names, as the model file records them
  // Every file of `sources` (each a mesh file or a folder of them, meshFilesIn), in order.
  static MeshLibrary load(const std::vector<std::filesystem::path>& sources, const MeshPreparation& prep = {});
};

struct MeshSceneSampling {
  int gridSize = 64;
  int minObjects = 1, maxObjects = 3;
  // An object's bounding radius, as a fraction of the grid side, log-uniform: from a small
  // object in the view to a crop of a large one.
  double minRadius = 0.2, maxRadius = 0.9;
  double backdropChance = 0.3;  // a plane behind the objects, facing the camera within 40 degrees
  double floorChance = 0.25;    // else a plane the objects stand on, seen at 50-80 degrees
  // Materials: Voronoi cells on the surface, mean cell side log-uniform in [min, max] pixels, at
  // most maxSites per scene; one material for a whole surface with uniformMaterialChance.
  double minCellPixels = 4, maxCellPixels = 40;
  int maxSites = 5000;
  double uniformMaterialChance = 0.2;
  MaterialFamily family = MaterialFamily::Mixed;
  BaseColourRange baseColour{0.02, 0.3};
  double patternChance = 0.25;
  // Small-scale normal detail per surface.
  double wavesChance = 0.4, bumpsChance = 0.3, groovesChance = 0.25;
  PathTracing tracing{};
};

// One random scene of `library`'s meshes.
MeshScene sampleMeshScene(Rng& rng, const MeshLibrary& library, const MeshSceneSampling& sampling);

// A mesh scene rendered under all of its lights: what samples are cut from.
struct PooledMeshScene {
  MeshRender render;                 // grey values per unit light intensity, [H][W][L]
  std::vector<Vec3> lights;          // the rendered (true) directions
  std::vector<std::array<int, 2>> candidates;  // pixels a sample may be centred on
  double seconds = 0;                // the render's wall time (the bench's figure)
};

// The scene of `sceneSeed`: drawn (again, deterministically, while it shows fewer than 16
// candidate pixels), its lights drawn as SceneGenerator's (count, jitter), and rendered.
PooledMeshScene renderPooledScene(const MeshLibrary& library, const MeshSceneSampling& sampling, int minLights,
                                  int maxLights, double jitterDegrees, uint64_t sceneSeed);

// Where the mesh samples of a stream come from. The m-th mesh sample of the stream (counting
// only mesh samples) belongs to lane m mod P; lane l's q-th sample is sample (q + l S / P) mod S
// of scene (floor((q + l S / P) / S) P + l), S = samplesPerScene, P = lanes. So consecutive
// samples cycle through P scenes, and the lanes move to their next scene at staggered times.
struct MeshSampleSlot {
  int64_t scene = 0;
  int sample = 0;
};
MeshSampleSlot meshSampleSlot(int64_t meshSample, int samplesPerScene, int lanes);
int64_t lastMeshSampleOf(int64_t scene, int samplesPerScene, int lanes);  // the scene's last mesh sample

// The pooled scenes a pipeline holds: rendered on first use by the thread that needs them (or
// prefetched), shared by all threads, released when the stream has moved past them.
class MeshScenePool {
 public:
  using Render = std::function<std::shared_ptr<const PooledMeshScene>(int64_t scene)>;
  explicit MeshScenePool(Render render) : render_(std::move(render)) {}
  std::shared_ptr<const PooledMeshScene> get(int64_t scene);
  // Renders `scene` now unless it is there or on its way (returns at once then).
  void prefetch(int64_t scene);
  // Drops the scenes whose last mesh sample is before `meshSample`.
  void releaseBefore(int64_t meshSample, int samplesPerScene, int lanes);
  size_t size() const;

 private:
  struct Entry {
    bool ready = false;
    std::shared_ptr<const PooledMeshScene> scene;
    std::exception_ptr error;
  };
  std::shared_ptr<const PooledMeshScene> fill(int64_t scene, const std::shared_ptr<Entry>& entry);
  Render render_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::map<int64_t, std::shared_ptr<Entry>> entries_;
};

}  // namespace clps::render
