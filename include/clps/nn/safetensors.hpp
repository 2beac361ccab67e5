// The safetensors file layout (https://huggingface.co/docs/safetensors), which numpy and PyTorch
// read and write. clps uses it for model weights, checkpoints and test fixtures:
//
//   8 bytes   N, the header length, unsigned 64-bit little-endian
//   N bytes   JSON header: {"<tensor name>": {"dtype": "F32", "shape": [d0, d1, ...],
//                                             "data_offsets": [begin, end]}, ...,
//                           "__metadata__": {"<key>": "<string value>", ...}}  (optional)
//   rest      the data buffer: raw little-endian tensor data, C order; offsets are relative to
//             its start, every byte belongs to exactly one tensor (no holes, no overlaps)
//
// Reading accepts F32 and F64 tensors; values are handed out as float (F64 converted) or as
// double (F32 widened), whichever the caller asks for. Writing produces F32 (or F64 on request),
// pads the header with spaces to a multiple of 8 bytes (as the reference implementation does)
// and writes atomically. Every problem is a clps::Error naming the file and, where one is
// involved, the tensor.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace clps::nn {

enum class SafetensorsDType { F32, F64 };

struct SafetensorsTensorInfo {
  std::string name;
  SafetensorsDType dtype = SafetensorsDType::F32;
  std::vector<int64_t> shape;
  uint64_t begin = 0, end = 0;  // byte offsets into the data buffer
  uint64_t elementCount() const;
};

std::string shapeToString(const std::vector<int64_t>& shape);  // "[3, 3, 1, 16]"

class SafetensorsFile {
 public:
  // Reads and validates the whole file. Throws clps::Error on: a missing/unreadable file, a file
  // shorter than its header length says (truncated), a header that is not a JSON object of the
  // form above, an unsupported dtype, offsets that are out of range, overlap, leave holes or
  // disagree with dtype x shape.
  static SafetensorsFile read(const std::filesystem::path& path);
  // The same, from bytes in memory (`origin` names them in error messages).
  static SafetensorsFile parse(std::string bytes, const std::string& origin);

  const std::filesystem::path& path() const { return path_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  // Throws when the key is absent.
  const std::string& metadata(const std::string& key) const;
  std::vector<std::string> names() const;  // sorted
  bool contains(const std::string& name) const { return tensors_.count(name) != 0; }
  // Throws clps::Error naming the file and the tensor when it is absent.
  const SafetensorsTensorInfo& info(const std::string& name) const;

  // The tensor's values; with `expectedShape`, throws when the stored shape differs.
  std::vector<float> floats(const std::string& name) const;
  std::vector<float> floats(const std::string& name, const std::vector<int64_t>& expectedShape) const;
  std::vector<double> doubles(const std::string& name) const;
  std::vector<double> doubles(const std::string& name, const std::vector<int64_t>& expectedShape) const;

 private:
  std::string origin_;  // file name for messages
  std::filesystem::path path_;
  std::string bytes_;   // whole file
  uint64_t dataStart_ = 0;
  std::map<std::string, SafetensorsTensorInfo> tensors_;
  std::map<std::string, std::string> metadata_;
  void checkShape(const SafetensorsTensorInfo& t, const std::vector<int64_t>& expected) const;
};

class SafetensorsWriter {
 public:
  void setMetadata(const std::string& key, const std::string& value) { metadata_[key] = value; }
  // Adds a tensor (its values are copied). Throws on a duplicate name, a reserved name
  // ("__metadata__") or a value count that does not match the shape.
  void add(const std::string& name, const std::vector<int64_t>& shape, const std::vector<float>& values);
  void add(const std::string& name, const std::vector<int64_t>& shape, const float* values, size_t count);
  void addF64(const std::string& name, const std::vector<int64_t>& shape, const std::vector<double>& values);
  // The file's bytes, tensors in the order they were added.
  std::string serialize() const;
  // serialize() written through clps::writeFileAtomically.
  void write(const std::filesystem::path& path) const;

 private:
  struct Entry {
    std::string name;
    SafetensorsDType dtype;
    std::vector<int64_t> shape;
    std::string data;  // little-endian bytes
  };
  std::vector<Entry> entries_;
  std::map<std::string, std::string> metadata_;
  void checkNew(const std::string& name, const std::vector<int64_t>& shape, size_t count) const;
};

}  // namespace clps::nn
