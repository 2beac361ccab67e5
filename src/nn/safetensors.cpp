#include "clps/nn/safetensors.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <type_traits>

#include "clps/runtime/error.hpp"
#include "clps/util/atomic_file.hpp"
#include "clps/util/paths.hpp"

// Tensor data is stored little-endian; clps copies it with memcpy, which is only right on a
// little-endian host (every platform clps targets).
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "safetensors I/O assumes a little-endian host");

namespace clps::nn {
namespace {

// The reference implementation refuses headers above 100 MB; so do we (a corrupt length field
// must not make us allocate gigabytes).
constexpr uint64_t kMaxHeaderBytes = 100'000'000;

size_t dtypeBytes(SafetensorsDType d) { return d == SafetensorsDType::F32 ? 4 : 8; }
const char* dtypeName(SafetensorsDType d) { return d == SafetensorsDType::F32 ? "F32" : "F64"; }

uint64_t product(const std::vector<int64_t>& shape) {
  uint64_t n = 1;
  for (int64_t d : shape) n *= static_cast<uint64_t>(d);
  return n;
}

}  // namespace

uint64_t SafetensorsTensorInfo::elementCount() const { return product(shape); }

std::string shapeToString(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

SafetensorsFile SafetensorsFile::read(const std::filesystem::path& path) {
  // A regular file only (a FIFO would block, a folder is no "truncated file: 0 bytes"); models are a
  // few MB, checkpoints a few times that: 16 GiB is far beyond any real one.
  SafetensorsFile f = parse(paths::readRegularFile(path, size_t{16} << 30), path.string());
  f.path_ = path;
  return f;
}

namespace {

// The parts of SafetensorsFile::parse; each throws clps::Error("<origin>: ...") on bad input.
struct Parser {
  const std::string& origin;
  [[noreturn]] void fail(const std::string& what) const { throw clps::Error(origin + ": " + what); }

  // The 8-byte header length and the JSON header after it; sets headerBytes.
  nlohmann::json header(const std::string& bytes, uint64_t& headerBytes) const {
    if (bytes.size() < 8)
      fail("truncated safetensors file: " + std::to_string(bytes.size()) +
           " bytes, fewer than the 8-byte header length");
    std::memcpy(&headerBytes, bytes.data(), 8);
    if (headerBytes > kMaxHeaderBytes) fail("bad safetensors header length " + std::to_string(headerBytes));
    if (headerBytes + 8 > bytes.size())
      fail("truncated safetensors file: the header says " + std::to_string(headerBytes) +
           " header bytes, the file has " + std::to_string(bytes.size() - 8) + " after the length field");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + static_cast<std::ptrdiff_t>(headerBytes));
    } catch (const nlohmann::json::exception& e) {
      fail(std::string("bad safetensors header (not JSON): ") + e.what());
    }
    if (!j.is_object()) fail("bad safetensors header: not a JSON object");
    return j;
  }

  // The "__metadata__" entry: string values only.
  std::map<std::string, std::string> metadata(const nlohmann::json& value) const {
    if (!value.is_object()) fail("bad safetensors header: __metadata__ is not an object");
    std::map<std::string, std::string> m;
    for (const auto& [k, v] : value.items()) {
      if (!v.is_string()) fail("bad safetensors header: metadata value of \"" + k + "\" is not a string");
      m[k] = v.get<std::string>();
    }
    return m;
  }

  // One tensor's header entry, its data within the dataBytes of the data buffer.
  SafetensorsTensorInfo tensor(const std::string& name, const nlohmann::json& value, uint64_t dataBytes) const {
    auto bad = [&](const std::string& what) { fail("tensor \"" + name + "\": " + what); };
    if (!value.is_object() || !value.contains("dtype") || !value.contains("shape") || !value.contains("data_offsets"))
      bad("bad header entry (needs dtype, shape, data_offsets)");
    SafetensorsTensorInfo t;
    t.name = name;
    const auto& dt = value["dtype"];
    if (!dt.is_string()) bad("dtype is not a string");
    if (dt == "F32") t.dtype = SafetensorsDType::F32;
    else if (dt == "F64") t.dtype = SafetensorsDType::F64;
    else bad("unsupported dtype " + dt.dump() + " (clps reads F32 and F64)");
    const auto& shape = value["shape"];
    if (!shape.is_array()) bad("shape is not an array");
    for (const auto& d : shape) {
      if (!d.is_number_integer() || d.get<int64_t>() < 0) bad("shape " + shape.dump() + " has a non-integer or negative extent");
      t.shape.push_back(d.get<int64_t>());
    }
    const auto& off = value["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      bad("data_offsets " + off.dump() + " is not a pair of non-negative integers");
    t.begin = off[0].get<uint64_t>();
    t.end = off[1].get<uint64_t>();
    if (t.end < t.begin) bad("data_offsets " + off.dump() + " end before begin");
    if (t.end > dataBytes)
      bad("data_offsets " + off.dump() + " out of range: the data buffer has " + std::to_string(dataBytes) +
          " bytes (truncated file?)");
    // Guard the product against overflow before comparing it with the byte count.
    long double elems = 1;
    for (int64_t d : t.shape) elems *= static_cast<long double>(d);
    if (elems * dtypeBytes(t.dtype) != static_cast<long double>(t.end - t.begin))
      bad("shape " + shapeToString(t.shape) + " of " + dtypeName(t.dtype) + " needs " +
          std::to_string(static_cast<unsigned long long>(elems * dtypeBytes(t.dtype))) + " bytes, data_offsets give " +
          std::to_string(t.end - t.begin));
    return t;
  }

  // The tensors' data tile the data buffer: no overlap, no hole, nothing left over.
  void coverage(const std::map<std::string, SafetensorsTensorInfo>& tensors, uint64_t dataBytes) const {
    std::vector<const SafetensorsTensorInfo*> byOffset;
    for (const auto& [name, t] : tensors) byOffset.push_back(&t);
    std::sort(byOffset.begin(), byOffset.end(),
              [](auto* a, auto* b) { return a->begin != b->begin ? a->begin < b->begin : a->end < b->end; });
    uint64_t covered = 0;
    for (const auto* t : byOffset) {
      if (t->begin < covered)
        fail("tensor \"" + t->name + "\": data_offsets [" + std::to_string(t->begin) + ", " + std::to_string(t->end) +
             "] overlap another tensor's data");
      if (t->begin > covered)
        fail("tensor \"" + t->name + "\": a hole in the data buffer before byte " + std::to_string(t->begin));
      covered = t->end;
    }
    if (covered != dataBytes)
      fail("the data buffer has " + std::to_string(dataBytes) + " bytes but the tensors cover " +
           std::to_string(covered));
  }
};

}  // namespace

SafetensorsFile SafetensorsFile::parse(std::string bytes, const std::string& origin) {
  const Parser p{origin};
  SafetensorsFile f;
  f.origin_ = origin;
  uint64_t headerBytes = 0;
  const nlohmann::json header = p.header(bytes, headerBytes);
  f.dataStart_ = 8 + headerBytes;
  const uint64_t dataBytes = bytes.size() - f.dataStart_;
  for (const auto& [name, value] : header.items()) {
    if (name == "__metadata__")
      f.metadata_ = p.metadata(value);
    else
      f.tensors_.emplace(name, p.tensor(name, value, dataBytes));
  }
  p.coverage(f.tensors_, dataBytes);
  f.bytes_ = std::move(bytes);
  return f;
}

const std::string& SafetensorsFile::metadata(const std::string& key) const {
  auto it = metadata_.find(key);
  if (it == metadata_.end()) throw clps::Error(origin_ + ": no metadata entry \"" + key + "\"");
  return it->second;
}

std::vector<std::string> SafetensorsFile::names() const {
  std::vector<std::string> out;
  for (const auto& [name, t] : tensors_) out.push_back(name);
  return out;
}

const SafetensorsTensorInfo& SafetensorsFile::info(const std::string& name) const {
  auto it = tensors_.find(name);
  if (it == tensors_.end()) throw clps::Error(origin_ + ": no tensor named \"" + name + "\"");
  return it->second;
}

void SafetensorsFile::checkShape(const SafetensorsTensorInfo& t, const std::vector<int64_t>& expected) const {
  if (t.shape != expected)
    throw clps::Error(origin_ + ": tensor \"" + t.name + "\" has shape " + shapeToString(t.shape) + ", expected " +
                      shapeToString(expected));
}

namespace {
// `count` values stored as `Stored` (little-endian, unaligned) at p, as `Out`.
template <class Out, class Stored>
std::vector<Out> valuesAs(const char* p, size_t count) {
  std::vector<Out> out(count);
  if constexpr (std::is_same_v<Out, Stored>) {
    if (count > 0) std::memcpy(out.data(), p, count * sizeof(Out));
  } else {
    for (size_t i = 0; i < count; ++i) {
      Stored v;
      std::memcpy(&v, p + sizeof(Stored) * i, sizeof(Stored));
      out[i] = static_cast<Out>(v);
    }
  }
  return out;
}
}  // namespace

std::vector<float> SafetensorsFile::floats(const std::string& name) const {
  const auto& t = info(name);
  const char* p = bytes_.data() + dataStart_ + t.begin;
  return t.dtype == SafetensorsDType::F32 ? valuesAs<float, float>(p, t.elementCount())
                                          : valuesAs<float, double>(p, t.elementCount());
}

std::vector<double> SafetensorsFile::doubles(const std::string& name) const {
  const auto& t = info(name);
  const char* p = bytes_.data() + dataStart_ + t.begin;
  return t.dtype == SafetensorsDType::F64 ? valuesAs<double, double>(p, t.elementCount())
                                          : valuesAs<double, float>(p, t.elementCount());
}

std::vector<float> SafetensorsFile::floats(const std::string& name, const std::vector<int64_t>& expectedShape) const {
  checkShape(info(name), expectedShape);
  return floats(name);
}

std::vector<double> SafetensorsFile::doubles(const std::string& name, const std::vector<int64_t>& expectedShape) const {
  checkShape(info(name), expectedShape);
  return doubles(name);
}

void SafetensorsWriter::checkNew(const std::string& name, const std::vector<int64_t>& shape, size_t count) const {
  if (name.empty() || name == "__metadata__") throw clps::Error("safetensors: reserved or empty tensor name \"" + name + "\"");
  for (const auto& e : entries_)
    if (e.name == name) throw clps::Error("safetensors: tensor \"" + name + "\" added twice");
  for (int64_t d : shape)
    if (d < 0) throw clps::Error("safetensors: tensor \"" + name + "\" has a negative extent in " + shapeToString(shape));
  if (product(shape) != count)
    throw clps::Error("safetensors: tensor \"" + name + "\" of shape " + shapeToString(shape) + " given " +
                      std::to_string(count) + " values");
}

void SafetensorsWriter::add(const std::string& name, const std::vector<int64_t>& shape, const float* values, size_t count) {
  checkNew(name, shape, count);
  Entry e{name, SafetensorsDType::F32, shape, std::string(count * 4, '\0')};
  if (count) std::memcpy(e.data.data(), values, count * 4);
  entries_.push_back(std::move(e));
}

void SafetensorsWriter::add(const std::string& name, const std::vector<int64_t>& shape, const std::vector<float>& values) {
  add(name, shape, values.data(), values.size());
}

void SafetensorsWriter::addF64(const std::string& name, const std::vector<int64_t>& shape, const std::vector<double>& values) {
  checkNew(name, shape, values.size());
  Entry e{name, SafetensorsDType::F64, shape, std::string(values.size() * 8, '\0')};
  if (!values.empty()) std::memcpy(e.data.data(), values.data(), values.size() * 8);
  entries_.push_back(std::move(e));
}

std::string SafetensorsWriter::serialize() const {
  // ordered_json keeps the tensors in insertion order, which is also their order in the buffer.
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!metadata_.empty()) header["__metadata__"] = metadata_;
  uint64_t offset = 0;
  for (const auto& e : entries_) {
    header[e.name] = {{"dtype", dtypeName(e.dtype)}, {"shape", e.shape}, {"data_offsets", {offset, offset + e.data.size()}}};
    offset += e.data.size();
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');  // data buffer 8-byte aligned
  const uint64_t n = text.size();
  std::string out(8, '\0');
  std::memcpy(out.data(), &n, 8);
  out += text;
  out.reserve(out.size() + offset);
  for (const auto& e : entries_) out += e.data;
  return out;
}

void SafetensorsWriter::write(const std::filesystem::path& path) const { writeFileAtomically(path, serialize()); }

}  // namespace clps::nn
