#include "interpolation/onnx_check.hpp"

#include <cstdint>
#include <climits>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "util/error.hpp"

namespace interpslam {
namespace {

// Field numbers of onnx.proto (ONNX IR version 3 and later).
constexpr int kModelGraph = 7;
constexpr int kGraphNode = 1, kGraphInitializer = 5;
constexpr int kNodeAttribute = 5;
constexpr int kAttrInt = 3, kAttrTensor = 5, kAttrGraph = 6, kAttrInts = 8, kAttrTensors = 10, kAttrGraphs = 11;
constexpr int kTensorDims = 1, kTensorDataType = 2, kTensorFloatData = 4, kTensorInt32Data = 5,
              kTensorInt64Data = 7, kTensorRawData = 9, kTensorDoubleData = 10, kTensorUint64Data = 11,
              kTensorDataLocation = 14;
constexpr int kMaxGraphDepth = 16;

struct Malformed {
  std::string what;
};

// One length-delimited message of the wire format.
struct Span {
  const std::uint8_t* p;
  const std::uint8_t* end;
  bool empty() const { return p >= end; }
};

std::uint64_t readVarint(Span& s) {
  std::uint64_t v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    if (s.empty()) throw Malformed{"truncated varint"};
    const std::uint8_t b = *s.p++;
    v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
    if (!(b & 0x80)) return v;
  }
  throw Malformed{"varint longer than 10 bytes"};
}

struct Field {
  int number = 0;
  int wireType = 0;
  std::uint64_t value = 0;  // varint / fixed
  Span bytes{nullptr, nullptr};  // length-delimited
};

Field readField(Span& s) {
  Field f;
  const std::uint64_t key = readVarint(s);
  f.number = static_cast<int>(key >> 3);
  f.wireType = static_cast<int>(key & 7);
  if (f.number == 0) throw Malformed{"field number 0"};
  switch (f.wireType) {
    case 0: f.value = readVarint(s); break;
    case 1:
      if (s.end - s.p < 8) throw Malformed{"truncated 64-bit field"};
      s.p += 8;
      break;
    case 2: {
      const std::uint64_t n = readVarint(s);
      if (n > static_cast<std::uint64_t>(s.end - s.p)) throw Malformed{"a length-delimited field runs past its message"};
      f.bytes = {s.p, s.p + n};
      s.p += n;
      break;
    }
    case 5:
      if (s.end - s.p < 4) throw Malformed{"truncated 32-bit field"};
      s.p += 4;
      break;
    default: throw Malformed{"unsupported wire type " + std::to_string(f.wireType)};
  }
  return f;
}

// Bytes per element of a TensorProto.DataType in raw_data (0: not a fixed-size type).
std::uint64_t elementSize(std::uint64_t type) {
  switch (type) {
    case 1: return 4;   // FLOAT
    case 2: return 1;   // UINT8
    case 3: return 1;   // INT8
    case 4: return 2;   // UINT16
    case 5: return 2;   // INT16
    case 6: return 4;   // INT32
    case 7: return 8;   // INT64
    case 9: return 1;   // BOOL
    case 10: return 2;  // FLOAT16
    case 11: return 8;  // DOUBLE
    case 12: return 4;  // UINT32
    case 13: return 8;  // UINT64
    case 16: return 2;  // BFLOAT16
    default: return 0;
  }
}

// Elements of a repeated scalar field: packed (length-delimited) or one per occurrence.
std::uint64_t countRepeated(const Field& f, std::uint64_t fixedSize) {
  if (f.wireType != 2) return 1;
  if (fixedSize > 0) {
    const auto n = static_cast<std::uint64_t>(f.bytes.end - f.bytes.p);
    if (n % fixedSize) throw Malformed{"packed field of " + std::to_string(n) + " bytes"};
    return n / fixedSize;
  }
  Span s = f.bytes;
  std::uint64_t n = 0;
  while (!s.empty()) {
    readVarint(s);
    ++n;
  }
  return n;
}

// OpenCV's importer also sizes vectors by the integers of shape-like constants and attributes
// (a Constant of 6.6e12 feeding a Reshape asked for 26 TB; found by fuzzing): an integer beyond
// 2^24 that is not one of the "to the end" sentinels exporters write (INT32 / INT64 max, min) is
// no size, axis or count any model uses.
void checkInteger(std::int64_t v, const char* where) {
  constexpr std::int64_t kLimit = std::int64_t{1} << 24;
  constexpr std::int64_t i32max = INT32_MAX, i32min = INT32_MIN, i64max = INT64_MAX, i64min = INT64_MIN;
  if ((v >= -kLimit && v <= kLimit) || v == i32max || v == i32min || v == -i32max || v == i64max || v == i64min ||
      v == -i64max)
    return;
  throw Malformed{std::string("an integer ") + std::to_string(v) + " in " + where +
                  " (beyond 2^24 and not a sentinel: no size a model uses)"};
}

// The integers of a repeated int64 / int32 field (packed or not): varints, two's complement.
void checkIntegers(const Field& f, const char* where) {
  if (f.wireType == 0) return checkInteger(static_cast<std::int64_t>(f.value), where);
  if (f.wireType != 2) return;
  Span s = f.bytes;
  while (!s.empty()) checkInteger(static_cast<std::int64_t>(readVarint(s)), where);
}

// Integer tensors of at most this many elements are shape-like constants whose values are checked.
constexpr std::uint64_t kShapeLikeElements = 64;

void checkTensor(Span s) {
  std::vector<std::uint64_t> dims;
  std::vector<Field> values;  // raw_data and the int32 / int64 fields, for the integer check
  std::uint64_t type = 0, rawBytes = 0, typed = 0, typedField = 0;
  bool raw = false;
  while (!s.empty()) {
    const Field f = readField(s);
    switch (f.number) {
      case kTensorDims:
        if (f.wireType == 0) {
          dims.push_back(f.value);
        } else if (f.wireType == 2) {
          Span d = f.bytes;
          while (!d.empty()) dims.push_back(readVarint(d));
        }
        break;
      case kTensorDataType: type = f.value; break;
      case kTensorRawData:
        raw = true;
        rawBytes = static_cast<std::uint64_t>(f.bytes.end - f.bytes.p);
        values.push_back(f);
        break;
      case kTensorFloatData: typed += countRepeated(f, 4); typedField = f.number; break;
      case kTensorDoubleData: typed += countRepeated(f, 8); typedField = f.number; break;
      case kTensorInt32Data:
      case kTensorInt64Data:
        values.push_back(f);
        [[fallthrough]];
      case kTensorUint64Data: typed += countRepeated(f, 0); typedField = f.number; break;
      case kTensorDataLocation:
        if (f.value != 0) throw Malformed{"a tensor with external data (not supported)"};
        break;
      default: break;
    }
  }
  std::uint64_t elements = 1;
  for (std::uint64_t d : dims) {
    if (d > (1ull << 40) || (d && elements > (1ull << 40) / d)) throw Malformed{"a tensor with a huge shape"};
    elements *= d;
  }
  const std::string shape = std::to_string(elements) + " element(s)";
  if (raw) {
    const std::uint64_t size = elementSize(type);
    if (size == 0) throw Malformed{"a tensor of unsupported data type " + std::to_string(type)};
    if (rawBytes != elements * size)
      throw Malformed{"a tensor of " + shape + " holds " + std::to_string(rawBytes) + " bytes of raw data (" +
                      std::to_string(elements * size) + " expected)"};
  } else if (typedField != 0 || elements > 0) {
    if (typed != elements)
      throw Malformed{"a tensor of " + shape + " holds " + std::to_string(typed) + " typed value(s)"};
  }
  // the values of a small integer tensor (INT32 = 6, INT64 = 7)
  if ((type != 6 && type != 7) || elements > kShapeLikeElements) return;
  for (const Field& f : values) {
    if (f.number == kTensorRawData) {
      const std::uint64_t size = elementSize(type);
      for (const std::uint8_t* q = f.bytes.p; q + size <= f.bytes.end; q += size) {
        std::uint64_t u = 0;
        for (std::uint64_t b = 0; b < size; ++b) u |= static_cast<std::uint64_t>(q[b]) << (8 * b);
        const std::int64_t v = size == 4 ? static_cast<std::int64_t>(static_cast<std::int32_t>(u))
                                         : static_cast<std::int64_t>(u);
        checkInteger(v, "an integer tensor");
      }
    } else {  // int32_data / int64_data
      checkIntegers(f, "an integer tensor");
    }
  }
}

void checkGraph(Span s, int depth);

void checkAttribute(Span s, int depth) {
  while (!s.empty()) {
    const Field f = readField(s);
    if (f.number == kAttrInt || f.number == kAttrInts) checkIntegers(f, "a node attribute");
    if (f.wireType != 2) continue;
    if (f.number == kAttrTensor || f.number == kAttrTensors) checkTensor(f.bytes);
    if (f.number == kAttrGraph || f.number == kAttrGraphs) checkGraph(f.bytes, depth + 1);
  }
}

void checkNode(Span s, int depth) {
  while (!s.empty()) {
    const Field f = readField(s);
    if (f.number == kNodeAttribute && f.wireType == 2) checkAttribute(f.bytes, depth);
  }
}

void checkGraph(Span s, int depth) {
  if (depth > kMaxGraphDepth) throw Malformed{"graphs nested more than " + std::to_string(kMaxGraphDepth) + " deep"};
  while (!s.empty()) {
    const Field f = readField(s);
    if (f.wireType != 2) continue;
    if (f.number == kGraphInitializer) checkTensor(f.bytes);
    if (f.number == kGraphNode) checkNode(f.bytes, depth);
  }
}

}  // namespace

void checkOnnxTensors(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open the ONNX model");
  const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (bytes.empty()) throw Error(path, "not an ONNX model (empty file)");
  Span s{bytes.data(), bytes.data() + bytes.size()};
  bool graph = false;
  try {
    while (!s.empty()) {
      const Field f = readField(s);
      if (f.number == kModelGraph && f.wireType == 2) {
        checkGraph(f.bytes, 0);
        graph = true;
      }
    }
  } catch (const Malformed& m) {
    throw Error(path, "not a valid ONNX model: " + m.what);
  }
  if (!graph) throw Error(path, "not a valid ONNX model: no graph");
}

}  // namespace interpslam
