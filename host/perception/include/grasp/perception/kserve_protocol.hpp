#pragma once
// The KServe v2 ("Open Inference") protocol as values: request bodies, response parsing and the
// model-metadata check, with no I/O, so every rule is unit-tested without a server. The HTTP
// edge that sends these bodies is grasp_kserve (host/perception/kserve/).
//
// Protocol (REST): GET /v2/health/ready, GET /v2/models/{m}[/versions/{v}]/ready,
// GET /v2/models/{m}[/versions/{v}] (metadata: inputs/outputs with name, datatype, shape, -1 for
// a variable dimension), POST /v2/models/{m}[/versions/{v}]/infer.
// Binary tensor extension: the body is the JSON header, then the raw little-endian tensor bytes
// in the order the header lists them; the header length goes in the HTTP header
// Inference-Header-Content-Length. Each binary input carries parameters.binary_data_size;
// outputs[].parameters.binary_data: true asks for binary outputs, which the reply lists in the
// same way (an output without binary_data_size has its values as JSON "data" instead).
//
// Failures are named (`failure_name`) so an operator can tell them apart in a log line:
// "kserve server down: ...", "kserve model not ready: ...", "kserve wrong shape: ...",
// "kserve timeout: ...", "kserve malformed body: ...".

#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "grasp/proto/result.hpp"

namespace grasp::perception::kserve {

static_assert(std::endian::native == std::endian::little, "the binary tensor extension is little-endian");

inline constexpr std::string_view kHeaderLengthHeader = "Inference-Header-Content-Length";

enum class Failure {
  kServerDown,     // no connection, or /v2/health/ready is not 200
  kModelNotReady,  // the model's ready endpoint is not 200 (unknown model, still loading)
  kWrongShape,     // metadata or outputs disagree with what the detector sends and reads
  kTimeout,        // no reply within timeout_ms, or no free request slot in time
  kMalformedBody,  // a reply that does not parse as the protocol says
  kRejected,       // any other non-200 reply (400 bad request, 401/403 token, 503 after the retries)
};

std::string_view failure_name(Failure f) noexcept;  // "server down", ...
// Error{code, "kserve <name>: <detail>"}; the code is the closest ErrorCode (kIo, kUnsupported,
// kTimeout, kBadJson, kInvalidArgument).
Error make_failure(Failure f, const std::string& detail);
// The failure an error names, if it is one of ours.
std::optional<Failure> failure_of(const Error& e);

enum class Datatype { kBool, kUint8, kInt32, kInt64, kFp32 };
std::string_view datatype_name(Datatype t) noexcept;  // "BOOL", "UINT8", "INT32", "INT64", "FP32"
std::optional<Datatype> datatype_from_name(std::string_view name);
std::size_t element_size(Datatype t) noexcept;

// One input, its bytes borrowed from the caller in pieces that are sent back to back (a batch of
// frames is one piece per frame). BOOL is one byte per element, 0 or 1.
struct InputView {
  std::string name;
  Datatype datatype = Datatype::kFp32;
  std::vector<std::int64_t> shape;
  std::vector<std::span<const std::uint8_t>> pieces;
};

template <typename T>
std::span<const std::uint8_t> bytes_of(const std::vector<T>& v) {
  return {reinterpret_cast<const std::uint8_t*>(v.data()), v.size() * sizeof(T)};
}

struct InferRequest {
  std::string body;               // JSON header followed by the tensor bytes
  std::size_t header_length = 0;  // the value of Inference-Header-Content-Length
};

// Every input binary, every output asked for as binary. Fails (kInternal) when an input's bytes
// do not match its shape and datatype: that is our bug, never sent to a server.
Result<InferRequest> encode_infer_request(std::span<const InputView> inputs, std::span<const std::string> outputs,
                                          std::string_view request_id);

struct OutputTensor {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> values;  // FP32 outputs only: that is all the detector reads
};

// The reply to an infer request. header_length: the reply's Inference-Header-Content-Length, or
// nullopt when it has none (then the whole body is JSON). Malformed-body failures name what is
// wrong: not JSON, no "outputs", a size that does not match the shape, bytes missing or left over.
Result<std::vector<OutputTensor>> parse_infer_response(std::string_view body, std::optional<std::size_t> header_length);

// A tensor the model's metadata must declare; -1 in `shape` matches any size there.
struct TensorSpec {
  std::string name;
  Datatype datatype = Datatype::kFp32;
  std::vector<std::int64_t> shape;
};

// The shapes a server reports for a tensor (name -> datatype, shape).
struct DeclaredTensor {
  std::string name;
  std::string datatype;
  std::vector<std::int64_t> shape;
};
struct ModelMetadata {
  std::string name;
  std::vector<DeclaredTensor> inputs;
  std::vector<DeclaredTensor> outputs;
};

// Parses GET /v2/models/{m}'s body (kMalformedBody on a missing key or a wrong type).
Result<ModelMetadata> parse_model_metadata(std::string_view body);

// The declared tensor named `spec.name` (or, when no tensor has that name, the one Triton's
// PyTorch backend names "<anything>__<index>" at `index`), checked against the spec: same
// datatype, same rank, every fixed dimension equal where both are fixed. kWrongShape names the
// tensor, what the server declares and what we expected.
Result<DeclaredTensor> match_tensor(std::span<const DeclaredTensor> declared, const TensorSpec& spec, std::size_t index,
                                    std::string_view what);

}  // namespace grasp::perception::kserve
