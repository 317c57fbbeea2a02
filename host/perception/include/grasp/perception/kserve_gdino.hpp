#pragma once
// GroundingDINO served by a KServe v2 server (Triton, KServe, MLServer, OpenVINO Model Server):
// the "kserve" config section, the check of the served model's metadata, the infer request with
// exactly the tensors the in-process backend (gdino.hpp) feeds its module, and the detections
// from the reply through the same postprocess(). Pure: the HTTP edge is grasp_kserve.
//
// Tensors (B frames per request, B = 1 unless the caller batches; text tensors repeat per frame):
//   img FP32 [B,3,H,W]  img_mask BOOL [B,H,W]  input_ids INT64 [B,L]  attention_mask BOOL [B,L]
//   position_ids INT64 [B,L]  token_type_ids INT64 [B,L]  text_token_mask BOOL [B,L,L]
//   -> logits FP32 [B,900,256], boxes FP32 [B,900,4]
// The canvas H x W and the text length L come from the metadata when the server declares them
// fixed (a traced export does), else from the config (input_width/input_height, text_length).

#include <array>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "grasp/perception/gdino_image.hpp"
#include "grasp/perception/gdino_text.hpp"
#include "grasp/perception/kserve_protocol.hpp"

namespace grasp::perception {

struct KserveConfig {
  std::string url;                      // http(s)://host:port of the server, e.g. http://127.0.0.1:8000
  std::string model = "groundingdino";  // the model's name in the server's repository
  std::string version;                  // empty: the server's default version
  int timeout_ms = 5000;                // per HTTP request (and the longest wait for a free request slot)
  int connect_timeout_ms = 2000;
  int max_in_flight = 4;  // requests in flight at once, shared by every kserve detector of the process
  int max_retries = 3;    // on 503 (server busy), with exponential backoff
  int backoff_initial_ms = 50;
  int backoff_max_ms = 1000;
  std::string token;                             // bearer token inline (prefer token_file or token_env)
  std::string token_file;                        // a file holding the token (first line)
  std::string token_env = "GRASP_KSERVE_TOKEN";  // an environment variable holding the token
  std::string ca_file;                           // CA bundle for https (default: the system store)
  std::filesystem::path vocab;                   // bert-base-uncased vocab.txt (the tokenizer runs here)
  int input_width = 1333;                        // canvas, when the metadata leaves it variable
  int input_height = 800;
  int resize_short_side = kGdinoShortSide;
  int resize_max_side = kGdinoMaxSide;
  std::size_t text_length = 0;  // L when the metadata leaves it variable (0: the caption's length)
  PostprocessOptions post;
};

// Parses the "kserve" object of the host config; errors name the key and the allowed range.
// Required: url (http:// or https://), vocab. Refuses an inline token with a plain-http URL to a
// host that is not loopback, as the LLM client does.
Result<KserveConfig> kserve_config_from_json(const nlohmann::json& j);

// "/v2/models/{model}" or "/v2/models/{model}/versions/{version}".
std::string kserve_model_path(const KserveConfig& c);

// True for localhost, *.localhost, ::1 and 127.x.y.z.
bool kserve_is_loopback_host(std::string_view host);
// The host part of an http(s) URL: "http://user@[::1]:8080/v2" -> "::1".
std::string kserve_url_host(std::string_view url);
// kInvalidArgument when a token would travel in clear text (http:// to a non-loopback host).
Status kserve_check_token_transport(std::string_view url, bool has_token);

inline constexpr std::array<const char*, 7> kGdinoInputNames = {
    "img", "img_mask", "input_ids", "attention_mask", "position_ids", "token_type_ids", "text_token_mask"};

// What the server says it serves, checked against what the detector sends and reads.
struct KserveGdinoModel {
  ImageSize canvas;
  std::size_t text_length = 0;             // 0: variable (the caption's length is sent)
  std::int64_t batch = -1;                 // the declared batch dimension (-1: variable)
  std::array<std::string, 7> input_names;  // as the server names them (kGdinoInputNames order)
  std::string logits_name = "logits";
  std::string boxes_name = "boxes";
};

// kWrongShape names the tensor, what is declared and what is expected.
Result<KserveGdinoModel> check_gdino_metadata(const kserve::ModelMetadata& metadata, const KserveConfig& config);

// The infer request for `frames` (one element per batch entry) with one caption.
Result<kserve::InferRequest> encode_gdino_request(const KserveGdinoModel& model, const EncodedCaption& caption,
                                                  std::span<const GdinoImageInput* const> frames,
                                                  std::string_view request_id);

// The reply's logits and boxes, checked ([B,Q,>=L] and [B,Q,4]) and post-processed per frame.
Result<std::vector<std::vector<Detection>>> gdino_detections_from_outputs(
    const KserveGdinoModel& model, const std::vector<kserve::OutputTensor>& outputs, std::size_t batch,
    const EncodedCaption& caption, std::span<const std::string> queries, const PostprocessOptions& post);

}  // namespace grasp::perception
