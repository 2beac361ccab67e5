#include "clps/render/pipeline.hpp"

#include <algorithm>
#include <cstring>

#include "clps/runtime/error.hpp"

namespace clps::render {

uint64_t sceneSeed(uint64_t seed, Stream stream, int64_t index) {
  return hashSeed(seed, static_cast<uint64_t>(stream), static_cast<uint64_t>(index));
}

uint64_t meshSceneSeed(uint64_t seed, Stream stream, int64_t index) {
  return hashSeed(seed, static_cast<uint64_t>(stream), 0x6d657368ull, static_cast<uint64_t>(index));
}

int PipelineConfig::meshSlotsPerBlock() const {
  if (!meshes || captured) return 0;
  return std::clamp(static_cast<int>(std::lround(meshShare * scenesPerBlock)), 0, scenesPerBlock);
}

std::unique_ptr<MeshScenePool> meshScenePoolFor(const PipelineConfig& config) {
  if (config.meshSlotsPerBlock() == 0) return nullptr;
  return std::make_unique<MeshScenePool>([config](int64_t scene) {
    return std::make_shared<const PooledMeshScene>(renderPooledScene(*config.meshes, config.meshScenes, config.scenes.minLights,
                                                                     config.scenes.maxLights, config.scenes.lightJitterDegrees,
                                                                     meshSceneSeed(config.seed, config.stream, scene)));
  });
}

PipelineConfig PipelineConfig::withMeshValidation(PipelineConfig validation, const PipelineConfig& training) {
  if (!training.validationMeshes || training.meshShare <= 0) return validation;
  validation.meshes = training.validationMeshes;
  validation.meshSources = training.validationMeshSources;
  validation.meshShare = training.meshShare;
  validation.meshScenes = training.meshScenes;
  validation.meshSamplesPerScene = 32;
  validation.meshLanes = 8;
  return validation;
}

PipelineConfig PipelineConfig::validation(uint64_t seed) {
  PipelineConfig c;
  c.seed = seed;
  c.stream = Stream::Validation;
  return c;
}


namespace {

// The samples of scene `scene` of a stream: sample `sub` has the seed hash(scene seed, sub) and
// is cut from the rendered scene, or from the captured objects when the config has them; in a
// mesh slot, it is mesh sample (slot ordinal x samplesPerScene + sub) of the stream, cut from its
// pooled mesh scene.
class SceneSamples {
 public:
  SceneSamples(const PipelineConfig& config, int64_t scene, MeshScenePool* pool)
      : config_(config), seed_(sceneSeed(config.seed, config.stream, scene)), pool_(pool) {
    const int meshSlots = config.meshSlotsPerBlock();
    const int64_t block = scene / config.scenesPerBlock, m = scene % config.scenesPerBlock;
    if (m < meshSlots)
      firstMeshSample_ = (block * meshSlots + m) * config.samplesPerScene;
    else if (!config.captured)
      rendered_ = std::make_unique<TrainingScene>(config.scenes, seed_);
  }
  void make(int sub, float* maps, float* normal) {
    if (firstMeshSample_ >= 0) {
      const MeshSampleSlot slot = meshSampleSlot(firstMeshSample_ + sub, config_.meshSamplesPerScene, config_.meshLanes);
      const uint64_t seed = hashSeed(meshSceneSeed(config_.seed, config_.stream, slot.scene), 0x5a3b1e, static_cast<uint64_t>(slot.sample));
      TrainingScene sample(config_.scenes, seed, pool_->get(slot.scene));
      sample.makeSample(hashSeed(seed, 0x5a3b1f), config_.maps, config_.augmentation, maps, normal);
      return;
    }
    const uint64_t sampleSeed = hashSeed(seed_, 0x5a3b1e, static_cast<uint64_t>(sub));
    if (rendered_)
      rendered_->makeSample(sampleSeed, config_.maps, config_.augmentation, maps, normal);
    else
      config_.captured->makeSample(sampleSeed, config_.maps, config_.augmentation, maps, normal);
  }
  bool meshSlot() const { return firstMeshSample_ >= 0; }
  // Renders, ahead of need, the scenes the mesh slot `slotsAhead` slots after this one starts on.
  void prefetch(int slotsAhead) const {
    if (!meshSlot()) return;
    const int64_t first = firstMeshSample_ + static_cast<int64_t>(slotsAhead) * config_.samplesPerScene;
    for (int lane = 0; lane < config_.meshLanes; ++lane)
      pool_->prefetch(meshSampleSlot(first + lane, config_.meshSamplesPerScene, config_.meshLanes).scene);
  }

 private:
  const PipelineConfig& config_;
  uint64_t seed_;
  MeshScenePool* pool_;
  int64_t firstMeshSample_ = -1;
  std::unique_ptr<TrainingScene> rendered_;
};

}  // namespace

void BatchPipeline::sampleAt(const PipelineConfig& config, int64_t sampleIndex, float* maps, float* normal,
                             MeshScenePool* pool) {
  const int64_t perBlock = static_cast<int64_t>(config.scenesPerBlock) * config.samplesPerScene;
  const int64_t block = sampleIndex / perBlock, j = sampleIndex % perBlock;
  const int64_t scene = block * config.scenesPerBlock + j % config.scenesPerBlock, sub = j / config.scenesPerBlock;
  std::unique_ptr<MeshScenePool> own;
  if (!pool) own = meshScenePoolFor(config), pool = own.get();
  SceneSamples(config, scene, pool).make(static_cast<int>(sub), maps, normal);
}

BatchPipeline::BatchPipeline(PipelineConfig config, int64_t startBatch) : config_(std::move(config)), nextBatch_(startBatch) {
  if (config_.batchSize < 1 || config_.scenesPerBlock < 1 || config_.samplesPerScene < 1 || config_.threads < 1 ||
      config_.blocksAhead < 1)
    throw clps::Error("pipeline: batch size, scenes per block, samples per scene, threads and blocks ahead must be >= 1");
  if (config_.maps.b % 2 == 0 || config_.maps.b < 1 || config_.maps.w < 2)
    throw clps::Error("pipeline: the patch side b must be odd and the map side w >= 2");
  if (!config_.captured && config_.scenes.gridSize < SceneGenerator::kMinGridSize)
    throw clps::Error("pipeline: the scene grid must be at least " + std::to_string(SceneGenerator::kMinGridSize) +
                      " pixels a side (samples keep " + std::to_string(SceneGenerator::kMargin) +
                      " from its border), got " + std::to_string(config_.scenes.gridSize));
  if (config_.meshSlotsPerBlock() > 0 && (config_.meshSamplesPerScene < 1 || config_.meshLanes < 1 ||
                                          config_.meshSamplesPerScene % config_.meshLanes != 0))
    throw clps::Error("pipeline: mesh samples per scene must be a positive multiple of the mesh lanes");
  if (config_.sliceBegin < 0 || config_.sliceSize < 0 || config_.sliceBegin + sliceSize() > config_.batchSize)
    throw clps::Error("pipeline: the slice [" + std::to_string(config_.sliceBegin) + ", " +
                      std::to_string(config_.sliceBegin + sliceSize()) + ") is not inside the batch of " +
                      std::to_string(config_.batchSize));
  const int64_t firstSample = startBatch * config_.batchSize;
  consumedBlock_ = firstSample / samplesPerBlock();
  nextScene_ = consumedBlock_ * config_.scenesPerBlock;
  meshPool_ = meshScenePoolFor(config_);
  for (int t = 0; t < config_.threads; ++t) workers_.emplace_back([this] { worker(); });
}

BatchPipeline::~BatchPipeline() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  space_.notify_all();
  ready_.notify_all();
  for (auto& t : workers_) t.join();
}

std::shared_ptr<BatchPipeline::Block> BatchPipeline::blockFor(int64_t block) {
  auto& b = blocks_[block];
  if (!b) {
    b = std::make_shared<Block>();
    b->maps.resize(static_cast<size_t>(samplesPerBlock()) * config_.maps.patchFloats());
    b->normals.resize(static_cast<size_t>(samplesPerBlock()) * 3);
  }
  return b;
}

void BatchPipeline::worker() {
  const size_t patch = config_.maps.patchFloats();
  for (;;) {
    int64_t scene;
    std::shared_ptr<Block> block;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      space_.wait(lock, [&] {
        return stop_ || nextScene_ / config_.scenesPerBlock < consumedBlock_ + 1 + config_.blocksAhead;
      });
      if (stop_) return;
      scene = nextScene_++;
      block = blockFor(scene / config_.scenesPerBlock);
    }
    try {
      const int m = static_cast<int>(scene % config_.scenesPerBlock);
      const int64_t blockStart = scene / config_.scenesPerBlock * samplesPerBlock();
      auto sampleIndex = [&](int sub) { return static_cast<size_t>(sub) * config_.scenesPerBlock + m; };
      bool needed = false;  // a scene none of whose samples are in this slice is not rendered
      for (int sub = 0; sub < config_.samplesPerScene && !needed; ++sub)
        needed = inSlice(blockStart + static_cast<int64_t>(sampleIndex(sub)));
      std::unique_ptr<SceneSamples> samples;
      if (needed) samples = std::make_unique<SceneSamples>(config_, scene, meshPool_.get());
      // Mesh scenes take seconds to render: the ones a few blocks ahead are rendered now, so
      // that the slots which need them do not wait.
      if (needed) samples->prefetch(config_.meshSlotsPerBlock() * (config_.blocksAhead + 2));
      for (int sub = 0; sub < config_.samplesPerScene && needed; ++sub) {
        const size_t j = sampleIndex(sub);
        if (!inSlice(blockStart + static_cast<int64_t>(j))) continue;  // another rank's sample
        samples->make(sub, block->maps.data() + j * patch, block->normals.data() + 3 * j);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++block->scenesDone;
    }
    ready_.notify_all();
  }
}

Batch BatchPipeline::next() {
  Batch b;
  next(b);
  return b;
}

void BatchPipeline::next(Batch& out) {
  const size_t patch = config_.maps.patchFloats();
  const int size = sliceSize();
  out.index = nextBatch_;
  out.size = size;
  out.maps.resize(static_cast<size_t>(size) * patch);
  out.normals.resize(static_cast<size_t>(size) * 3);
  const int64_t first = nextBatch_ * config_.batchSize + config_.sliceBegin, perBlock = samplesPerBlock();
  {  // blocks wholly before this slice are not needed any more (with a slice, the end of a block
     // may fall in another rank's part of a batch)
    std::lock_guard<std::mutex> lock(mutex_);
    const int64_t firstBlock = first / perBlock;
    for (auto it = blocks_.begin(); it != blocks_.end() && it->first < firstBlock;) it = blocks_.erase(it);
    if (meshPool_) meshPool_->releaseBefore(firstMeshSampleOfBlock(std::min(firstBlock, consumedBlock_)), config_.meshSamplesPerScene, config_.meshLanes);
    if (firstBlock > consumedBlock_) {
      consumedBlock_ = firstBlock;
      space_.notify_all();
    }
  }
  int64_t s = first;
  while (s < first + size) {
    const int64_t blockIndex = s / perBlock;
    std::shared_ptr<Block> block;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      block = blockFor(blockIndex);
      ready_.wait(lock, [&] { return error_ || block->scenesDone == config_.scenesPerBlock; });
      if (error_) std::rethrow_exception(error_);
    }
    const int64_t end = std::min(first + size, (blockIndex + 1) * perBlock);
    const size_t from = static_cast<size_t>(s - blockIndex * perBlock), count = static_cast<size_t>(end - s);
    std::memcpy(out.maps.data() + (s - first) * patch, block->maps.data() + from * patch, count * patch * sizeof(float));
    std::memcpy(out.normals.data() + (s - first) * 3, block->normals.data() + from * 3, count * 3 * sizeof(float));
    s = end;
    if (s % perBlock == 0) {  // the block is used up: release it and let the workers move on
      std::lock_guard<std::mutex> lock(mutex_);
      blocks_.erase(blockIndex);
      consumedBlock_ = std::max(consumedBlock_, blockIndex + 1);
      space_.notify_all();
    }
  }
  ++nextBatch_;
}

}  // namespace clps::render
