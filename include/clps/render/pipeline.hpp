// The training-data pipeline: batches of rendered samples produced on host threads while the
// consumer (training) works, deterministic for a seed and resumable at any batch.
//
// Batch layout (docs/kernels.md): maps [N][b][b][w][w][1] float, normals [N][3] float (unit,
// camera coordinates).
//
// The stream. Samples are numbered 0, 1, 2, ... and grouped in blocks of scenesPerBlock x
// samplesPerScene samples; sample j of block B comes from scene B * scenesPerBlock +
// (j mod scenesPerBlock) (so consecutive samples, and every batch, mix scenes), as that scene's
// sample j / scenesPerBlock. A scene's content is a pure function of hash(seed, stream, scene
// index), a sample's of hash(scene seed, sample index): batch k is the same bytes whatever the
// number of threads or their timing, and a pipeline started at batch k produces exactly what an
// uninterrupted one produces from batch k on. Training and validation use disjoint streams.
//
// Ranks (data-parallel training, docs/training.md): a pipeline may produce only a slice of every
// batch, samples [sliceBegin, sliceBegin + sliceSize) of it; its workers render only those
// samples, so N ranks with N slices together produce exactly the batches of one pipeline.
//
// Threads: each worker takes the next scene (in order), renders its samples into the block's
// buffer; at most `blocksAhead` blocks are in flight beyond the one being consumed (the bounded
// queue); next() waits for the block it needs and copies the batch out.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "clps/ps/observation_map.hpp"
#include "clps/render/captured.hpp"
#include "clps/render/mesh_samples.hpp"
#include "clps/render/samples.hpp"

namespace clps::render {

enum class Stream : uint64_t { Training = 0x7261696e, Validation = 0x76616c69 };

struct PipelineConfig {
  uint64_t seed = 1;
  Stream stream = Stream::Training;
  int batchSize = 32;       // the global batch: what the stream is numbered by
  int sliceBegin = 0;       // this pipeline's part of every batch; sliceSize 0: all of it
  int sliceSize = 0;
  ps::MapGeometry maps{};  // w = 48, b = 5
  int threads = 2;
  int blocksAhead = 2;
  int scenesPerBlock = 8;
  int samplesPerScene = 32;
  SceneGenerator scenes;
  Augmentation augmentation;
  // When set, samples are cut from these objects on disk instead of rendered scenes (the
  // stream's numbering, seeds and determinism are the same; `scenes` is then unused).
  std::shared_ptr<const CapturedObjects> captured;
  // Mesh scenes (mesh_samples.hpp), when `meshes` is set: the first round(meshShare x
  // scenesPerBlock) scenes of every block are mesh slots, whose samples are cut from pooled mesh
  // scenes (the m-th mesh slot's sample j is the stream's mesh sample m x samplesPerScene + j,
  // placed by meshSampleSlot over meshLanes scenes of meshSamplesPerScene samples each); the
  // others are height-field scenes as above.
  std::shared_ptr<const MeshLibrary> meshes;
  std::vector<std::string> meshSources;  // what `meshes` was loaded from (files or folders), as given
  // Held-out meshes for the validation set's mesh scenes (never trained on); see
  // withMeshValidation.
  std::shared_ptr<const MeshLibrary> validationMeshes;
  std::vector<std::string> validationMeshSources;
  double meshShare = 0.5;
  MeshSceneSampling meshScenes;
  int meshSamplesPerScene = 1000;
  int meshLanes = 8;
  int meshSlotsPerBlock() const;

  // The validation set's configuration: the validation stream of `seed`, with the training
  // recipe's scenes and light sets (sparse, one-sided and clustered ones included), so that the
  // set ranks models on the inputs they meet. Augmentation::useAllLights() gives the paper's
  // setting (every light below 90 degrees).
  static PipelineConfig validation(uint64_t seed);
  // `validation` with mesh scenes of `training`'s validation meshes at `training`'s share and
  // scene recipe, 32 samples per scene (so that a few hundred samples see a dozen scenes).
  static PipelineConfig withMeshValidation(PipelineConfig validation, const PipelineConfig& training);
};

struct Batch {
  int64_t index = 0;
  int size = 0;                // the slice's size (the batch's without a slice)
  std::vector<float> maps;     // [size][b][b][w][w][1]
  std::vector<float> normals;  // [size][3]
};

class BatchPipeline {
 public:
  // Starts the workers; the first next() returns batch `startBatch`.
  explicit BatchPipeline(PipelineConfig config, int64_t startBatch = 0);
  ~BatchPipeline();
  BatchPipeline(const BatchPipeline&) = delete;
  BatchPipeline& operator=(const BatchPipeline&) = delete;

  // The next batch in stream order (blocks until it is ready). Rethrows a worker's exception.
  Batch next();
  // Fills `out` in place (its buffers are reused): the allocation-free form of next().
  void next(Batch& out);
  int64_t nextBatchIndex() const { return nextBatch_; }
  const PipelineConfig& config() const { return config_; }

  // One sample of the stream computed directly, without the threads (tests, tools). Mesh
  // samples take their pooled scene from `pool` (meshScenePoolFor(config), shared by the calls
  // of a set of samples: a pooled scene takes about a second), or render it for this call.
  static void sampleAt(const PipelineConfig& config, int64_t sampleIndex, float* maps, float* normal,
                       MeshScenePool* pool = nullptr);

 private:
  struct Block {
    std::vector<float> maps, normals;
    int scenesDone = 0;
  };
  void worker();
  int sliceSize() const { return config_.sliceSize > 0 ? config_.sliceSize : config_.batchSize; }
  bool inSlice(int64_t sample) const {
    const int64_t at = sample % config_.batchSize;
    return at >= config_.sliceBegin && at < config_.sliceBegin + sliceSize();
  }
  int64_t samplesPerBlock() const { return static_cast<int64_t>(config_.scenesPerBlock) * config_.samplesPerScene; }
  std::shared_ptr<Block> blockFor(int64_t block);  // under mutex_
  int64_t firstMeshSampleOfBlock(int64_t block) const {
    return block * config_.meshSlotsPerBlock() * config_.samplesPerScene;
  }

  PipelineConfig config_;
  int64_t nextBatch_;
  std::mutex mutex_;
  std::condition_variable ready_, space_;
  std::map<int64_t, std::shared_ptr<Block>> blocks_;
  int64_t nextScene_ = 0;     // next scene a worker takes
  int64_t consumedBlock_ = 0;  // lowest block still needed
  bool stop_ = false;
  std::exception_ptr error_;
  std::unique_ptr<MeshScenePool> meshPool_;
  std::vector<std::thread> workers_;
};

// Seed of scene `index` of a stream, and of mesh scene `index` (a domain of its own).
uint64_t sceneSeed(uint64_t seed, Stream stream, int64_t index);
uint64_t meshSceneSeed(uint64_t seed, Stream stream, int64_t index);
// The pool of a pipeline's mesh scenes, rendering them with `config`'s recipe.
std::unique_ptr<MeshScenePool> meshScenePoolFor(const PipelineConfig& config);

}  // namespace clps::render
