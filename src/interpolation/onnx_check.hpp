#pragma once
// A check of an ONNX file's tensors before OpenCV's importer reads it. OpenCV 4.6's
// readNetFromONNX trusts a tensor's shape: a tensor whose raw_data is shorter than its dims say
// makes it copy past the end of the buffer (heap-buffer-overflow; found by fuzzing the --model
// path, tests/fuzz). This walks the protobuf wire format of ModelProto -> GraphProto ->
// initializers and node attributes (sub-graphs too) and requires that every tensor holds exactly
// the elements its dims give, in raw_data or in the typed field of its data type, and that the
// file is well-formed protobuf. The importer also sizes vectors by the integers of small integer
// tensors (Constant shapes) and of node attributes: those must be within 2^24 or be one of the
// INT32 / INT64 max / min sentinels exporters write for "to the end". It does not check the graph
// itself.
#include <string>

namespace interpslam {

// Throws Error naming the file and the first problem found (malformed protobuf, a tensor whose
// data does not match its shape, external tensor data, an unknown data type).
void checkOnnxTensors(const std::string& path);

}  // namespace interpslam
