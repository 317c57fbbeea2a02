#include "grasp/perception/kserve_protocol.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

namespace grasp::perception::kserve {
namespace {

using nlohmann::json;

constexpr std::array<std::pair<Failure, std::string_view>, 6> kFailureNames = {{
    {Failure::kServerDown, "server down"},
    {Failure::kModelNotReady, "model not ready"},
    {Failure::kWrongShape, "wrong shape"},
    {Failure::kTimeout, "timeout"},
    {Failure::kMalformedBody, "malformed body"},
    {Failure::kRejected, "request rejected"},
}};

std::string shape_text(std::span<const std::int64_t> shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += ',';
    s += std::to_string(shape[i]);
  }
  return s + "]";
}

// Element count of a fixed shape; nullopt on a negative dimension or an overflow.
std::optional<std::size_t> element_count(std::span<const std::int64_t> shape) {
  std::size_t n = 1;
  for (const auto d : shape) {
    if (d < 0) return std::nullopt;
    const auto u = static_cast<std::size_t>(d);
    if (u != 0 && n > std::numeric_limits<std::size_t>::max() / u) return std::nullopt;
    n *= u;
  }
  return n;
}

Error malformed(const std::string& detail) { return make_failure(Failure::kMalformedBody, detail); }

Result<std::vector<std::int64_t>> read_shape(const json& t, const std::string& where) {
  const auto it = t.find("shape");
  if (it == t.end() || !it->is_array()) return malformed(where + ": no \"shape\" array");
  std::vector<std::int64_t> shape;
  for (const auto& d : *it) {
    if (!d.is_number_integer()) return malformed(where + ": \"shape\" holds a non-integer");
    shape.push_back(d.get<std::int64_t>());
  }
  return shape;
}

// JSON "data" may be flat or nested (row-major); both flatten to the same values.
bool flatten_numbers(const json& j, std::vector<float>& out) {
  if (j.is_array()) {
    for (const auto& e : j)
      if (!flatten_numbers(e, out)) return false;
    return true;
  }
  if (!j.is_number()) return false;
  out.push_back(j.get<float>());
  return true;
}

Result<std::size_t> binary_size_of(const json& t) {
  const auto p = t.find("parameters");
  if (p == t.end() || !p->is_object()) return std::size_t{0};
  const auto b = p->find("binary_data_size");
  if (b == p->end()) return std::size_t{0};
  if (!b->is_number_unsigned()) return malformed("parameters.binary_data_size is not a non-negative integer");
  return b->get<std::size_t>();
}

Result<OutputTensor> read_output(const json& t, std::string_view binary, std::size_t& offset) {
  if (!t.is_object() || !t.contains("name") || !t["name"].is_string()) return malformed("an output without a \"name\"");
  OutputTensor out;
  out.name = t["name"].get<std::string>();
  const std::string where = "output \"" + out.name + "\"";
  auto shape = read_shape(t, where);
  if (!shape) return shape.error();
  out.shape = std::move(*shape);
  const auto n = element_count(out.shape);
  if (!n) return malformed(where + ": shape " + shape_text(out.shape) + " is not a tensor size");
  const std::string dt = t.value("datatype", std::string());
  if (dt != "FP32") return make_failure(Failure::kWrongShape, where + " is " + dt + "; expected FP32");
  auto bin = binary_size_of(t);
  if (!bin) return bin.error();
  if (*bin > 0 || (t.contains("parameters") && t["parameters"].contains("binary_data_size"))) {
    if (*bin != *n * sizeof(float))
      return malformed(where + ": binary_data_size " + std::to_string(*bin) + " but shape " + shape_text(out.shape) +
                       " FP32 is " + std::to_string(*n * sizeof(float)) + " bytes");
    if (binary.size() - offset < *bin) return malformed(where + ": the body ends before its binary data");
    out.values.resize(*n);
    std::memcpy(out.values.data(), binary.data() + offset, *bin);
    offset += *bin;
    return out;
  }
  const auto d = t.find("data");
  if (d == t.end()) return malformed(where + ": neither binary_data_size nor \"data\"");
  out.values.reserve(*n);
  if (!flatten_numbers(*d, out.values)) return malformed(where + ": \"data\" holds a non-number");
  if (out.values.size() != *n)
    return malformed(where + ": " + std::to_string(out.values.size()) + " values for shape " + shape_text(out.shape));
  return out;
}

Result<std::vector<DeclaredTensor>> read_declared(const json& md, const char* key) {
  const auto it = md.find(key);
  if (it == md.end() || !it->is_array()) return malformed(std::string("model metadata: no \"") + key + "\" array");
  std::vector<DeclaredTensor> out;
  for (const auto& t : *it) {
    if (!t.is_object() || !t.contains("name") || !t["name"].is_string() || !t.contains("datatype") ||
        !t["datatype"].is_string())
      return malformed(std::string("model metadata: an entry of \"") + key + "\" lacks name or datatype");
    DeclaredTensor d;
    d.name = t["name"].get<std::string>();
    d.datatype = t["datatype"].get<std::string>();
    auto shape = read_shape(t, "model metadata " + d.name);
    if (!shape) return shape.error();
    d.shape = std::move(*shape);
    out.push_back(std::move(d));
  }
  return out;
}

// Triton's PyTorch backend names tensors "<name>__<index>" when the model's own names are not used.
bool has_index_suffix(const std::string& name, std::size_t index) {
  return name.ends_with("__" + std::to_string(index));
}

}  // namespace

std::string_view failure_name(Failure f) noexcept {
  for (const auto& [k, v] : kFailureNames)
    if (k == f) return v;
  return "error";
}

Error make_failure(Failure f, const std::string& detail) {
  ErrorCode code = ErrorCode::kInvalidArgument;
  switch (f) {
    case Failure::kServerDown:
      code = ErrorCode::kIo;
      break;
    case Failure::kModelNotReady:
    case Failure::kWrongShape:
      code = ErrorCode::kUnsupported;
      break;
    case Failure::kTimeout:
      code = ErrorCode::kTimeout;
      break;
    case Failure::kMalformedBody:
      code = ErrorCode::kBadJson;
      break;
    case Failure::kRejected:
      code = ErrorCode::kInvalidArgument;
      break;
  }
  return make_error(code, "kserve " + std::string(failure_name(f)) + ": " + detail);
}

std::optional<Failure> failure_of(const Error& e) {
  for (const auto& [k, v] : kFailureNames)
    if (e.message.starts_with("kserve " + std::string(v) + ":")) return k;
  return std::nullopt;
}

std::string_view datatype_name(Datatype t) noexcept {
  switch (t) {
    case Datatype::kBool:
      return "BOOL";
    case Datatype::kUint8:
      return "UINT8";
    case Datatype::kInt32:
      return "INT32";
    case Datatype::kInt64:
      return "INT64";
    case Datatype::kFp32:
      return "FP32";
  }
  return "?";
}

std::optional<Datatype> datatype_from_name(std::string_view name) {
  for (const auto t : {Datatype::kBool, Datatype::kUint8, Datatype::kInt32, Datatype::kInt64, Datatype::kFp32})
    if (datatype_name(t) == name) return t;
  return std::nullopt;
}

std::size_t element_size(Datatype t) noexcept {
  switch (t) {
    case Datatype::kBool:
    case Datatype::kUint8:
      return 1;
    case Datatype::kInt32:
    case Datatype::kFp32:
      return 4;
    case Datatype::kInt64:
      return 8;
  }
  return 1;
}

Result<InferRequest> encode_infer_request(std::span<const InputView> inputs, std::span<const std::string> outputs,
                                          std::string_view request_id) {
  json header = {{"id", std::string(request_id)}, {"inputs", json::array()}, {"outputs", json::array()}};
  std::size_t total = 0;
  for (const auto& in : inputs) {
    const auto n = element_count(in.shape);
    std::size_t bytes = 0;
    for (const auto& p : in.pieces) bytes += p.size();
    if (!n || *n * element_size(in.datatype) != bytes)
      return make_error(ErrorCode::kInternal, "kserve request: input " + in.name + " has " + std::to_string(bytes) +
                                                  " bytes for " + std::string(datatype_name(in.datatype)) + " " +
                                                  shape_text(in.shape));
    header["inputs"].push_back({{"name", in.name},
                                {"datatype", std::string(datatype_name(in.datatype))},
                                {"shape", in.shape},
                                {"parameters", {{"binary_data_size", bytes}}}});
    total += bytes;
  }
  for (const auto& o : outputs) header["outputs"].push_back({{"name", o}, {"parameters", {{"binary_data", true}}}});
  InferRequest r;
  r.body = header.dump();
  r.header_length = r.body.size();
  r.body.reserve(r.header_length + total);
  for (const auto& in : inputs)
    for (const auto& p : in.pieces) r.body.append(reinterpret_cast<const char*>(p.data()), p.size());
  return r;
}

Result<std::vector<OutputTensor>> parse_infer_response(std::string_view body,
                                                       std::optional<std::size_t> header_length) {
  const std::size_t hlen = header_length.value_or(body.size());
  if (hlen > body.size())
    return malformed("Inference-Header-Content-Length " + std::to_string(hlen) + " exceeds the body's " +
                     std::to_string(body.size()) + " bytes");
  const json header = json::parse(body.substr(0, hlen), nullptr, false);
  if (header.is_discarded() || !header.is_object()) return malformed("the reply header is not a JSON object");
  if (header.contains("error") && header["error"].is_string())
    return make_failure(Failure::kRejected, "server error: " + header["error"].get<std::string>());
  const auto outs = header.find("outputs");
  if (outs == header.end() || !outs->is_array()) return malformed("the reply has no \"outputs\" array");
  const std::string_view binary = body.substr(hlen);
  std::size_t offset = 0;
  std::vector<OutputTensor> result;
  for (const auto& t : *outs) {
    auto o = read_output(t, binary, offset);
    if (!o) return o.error();
    result.push_back(std::move(*o));
  }
  if (offset != binary.size())
    return malformed(std::to_string(binary.size() - offset) + " bytes after the last binary output");
  return result;
}

Result<ModelMetadata> parse_model_metadata(std::string_view body) {
  const json md = json::parse(body, nullptr, false);
  if (md.is_discarded() || !md.is_object()) return malformed("model metadata is not a JSON object");
  ModelMetadata m;
  m.name = md.value("name", std::string());
  auto in = read_declared(md, "inputs");
  if (!in) return in.error();
  auto out = read_declared(md, "outputs");
  if (!out) return out.error();
  m.inputs = std::move(*in);
  m.outputs = std::move(*out);
  return m;
}

Result<DeclaredTensor> match_tensor(std::span<const DeclaredTensor> declared, const TensorSpec& spec, std::size_t index,
                                    std::string_view what) {
  auto it =
      std::find_if(declared.begin(), declared.end(), [&](const DeclaredTensor& d) { return d.name == spec.name; });
  if (it == declared.end())
    it = std::find_if(declared.begin(), declared.end(),
                      [&](const DeclaredTensor& d) { return has_index_suffix(d.name, index); });
  if (it == declared.end()) {
    std::string names;
    for (const auto& d : declared) names += (names.empty() ? "" : ", ") + d.name;
    return make_failure(Failure::kWrongShape, "the model has no " + std::string(what) + " \"" + spec.name +
                                                  "\" (nor one named *__" + std::to_string(index) +
                                                  "); it has: " + names);
  }
  const std::string expected = std::string(datatype_name(spec.datatype)) + " " + shape_text(spec.shape);
  bool ok = it->datatype == datatype_name(spec.datatype) && it->shape.size() == spec.shape.size();
  for (std::size_t i = 0; ok && i < spec.shape.size(); ++i)
    ok = spec.shape[i] < 0 || it->shape[i] < 0 || spec.shape[i] == it->shape[i];
  if (!ok)
    return make_failure(Failure::kWrongShape, std::string(what) + " \"" + it->name + "\" is " + it->datatype + " " +
                                                  shape_text(it->shape) + "; expected " + expected);
  return *it;
}

}  // namespace grasp::perception::kserve
