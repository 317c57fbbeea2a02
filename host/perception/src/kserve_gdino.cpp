// GroundingDINO over KServe v2: config, metadata check, request tensors and reply post-processing.
#include "grasp/perception/kserve_gdino.hpp"

#include <algorithm>
#include <cctype>
#include <nlohmann/json.hpp>

#include "grasp/session/json_reader.hpp"

namespace grasp::perception {
namespace {

using kserve::Datatype;
using kserve::Failure;
using kserve::make_failure;

// The metadata specs: every dimension the detector does not depend on is -1.
const std::array<kserve::TensorSpec, 7>& input_specs() {
  static const std::array<kserve::TensorSpec, 7> specs = {{
      {"img", Datatype::kFp32, {-1, 3, -1, -1}},
      {"img_mask", Datatype::kBool, {-1, -1, -1}},
      {"input_ids", Datatype::kInt64, {-1, -1}},
      {"attention_mask", Datatype::kBool, {-1, -1}},
      {"position_ids", Datatype::kInt64, {-1, -1}},
      {"token_type_ids", Datatype::kInt64, {-1, -1}},
      {"text_token_mask", Datatype::kBool, {-1, -1, -1}},
  }};
  return specs;
}

// Two declared sizes agree when either is variable or both are equal.
bool agree(std::int64_t a, std::int64_t b) { return a < 0 || b < 0 || a == b; }

std::string dims(std::span<const std::int64_t> shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? "," : "") + std::to_string(shape[i]);
  return s + "]";
}

// The canvas and text length the declared inputs imply, and that they agree with each other.
Status check_input_consistency(const std::array<kserve::DeclaredTensor, 7>& in, KserveGdinoModel& m,
                               const KserveConfig& c) {
  const auto& img = in[0].shape;
  const auto& mask = in[1].shape;
  if (!agree(img[2], mask[1]) || !agree(img[3], mask[2]))
    return make_failure(Failure::kWrongShape,
                        "img " + dims(img) + " and img_mask " + dims(mask) + " disagree on the canvas size");
  const std::int64_t h = img[2] >= 0 ? img[2] : mask[1];
  const std::int64_t w = img[3] >= 0 ? img[3] : mask[2];
  m.canvas = {w >= 0 ? static_cast<int>(w) : c.input_width, h >= 0 ? static_cast<int>(h) : c.input_height};
  std::int64_t len = -1, batch = -1;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const auto& s = in[i].shape;
    if (!agree(batch, s[0]))
      return make_failure(Failure::kWrongShape,
                          "the inputs declare different batch sizes (" + in[i].name + " " + dims(s) + ")");
    if (s[0] >= 0) batch = s[0];
    if (i < 2) continue;
    for (std::size_t d = 1; d < s.size(); ++d) {
      if (!agree(len, s[d]))
        return make_failure(Failure::kWrongShape,
                            "the text inputs declare different lengths (" + in[i].name + " " + dims(s) + ")");
      if (s[d] >= 0) len = s[d];
    }
  }
  m.batch = batch;
  m.text_length = len >= 0 ? static_cast<std::size_t>(len) : c.text_length;
  if (m.text_length > kGdinoMaxTextLen)
    return make_failure(Failure::kWrongShape, "the model's text length " + std::to_string(m.text_length) + " exceeds " +
                                                  std::to_string(kGdinoMaxTextLen));
  return {};
}

const kserve::OutputTensor* find_output(const std::vector<kserve::OutputTensor>& outs, const std::string& name) {
  const auto it = std::find_if(outs.begin(), outs.end(), [&](const auto& o) { return o.name == name; });
  return it == outs.end() ? nullptr : &*it;
}

}  // namespace

Result<KserveConfig> kserve_config_from_json(const nlohmann::json& j) {
  KserveConfig c;
  std::string vocab;
  session::JsonSection s(j, "kserve",
                         {"url",
                          "model",
                          "version",
                          "timeout_ms",
                          "connect_timeout_ms",
                          "max_in_flight",
                          "max_retries",
                          "backoff_initial_ms",
                          "backoff_max_ms",
                          "token",
                          "token_file",
                          "token_env",
                          "ca_file",
                          "vocab",
                          "input_width",
                          "input_height",
                          "resize_short_side",
                          "resize_max_side",
                          "text_length",
                          "box_threshold",
                          "text_threshold",
                          "nms_iou",
                          "max_detections"});
  constexpr std::size_t kMaxText = 4096;
  s.required("url").string("url", kMaxText, c.url, session::Empty::kRejected);
  s.required("vocab").string("vocab", kMaxText, vocab, session::Empty::kRejected);
  s.string("model", 256, c.model, session::Empty::kRejected)
      .string("version", 64, c.version)
      .string("token", kMaxText, c.token)
      .string("token_file", kMaxText, c.token_file)
      .string("token_env", 256, c.token_env)
      .string("ca_file", kMaxText, c.ca_file)
      .integer("timeout_ms", 1, 600000, c.timeout_ms)
      .integer("connect_timeout_ms", 1, 60000, c.connect_timeout_ms)
      .integer("max_in_flight", 1, 1024, c.max_in_flight)
      .integer("max_retries", 0, 10, c.max_retries)
      .integer("backoff_initial_ms", 0, 60000, c.backoff_initial_ms)
      .integer("backoff_max_ms", 0, 600000, c.backoff_max_ms)
      .integer("input_width", 32, 4096, c.input_width)
      .integer("input_height", 32, 4096, c.input_height)
      .integer("resize_short_side", 16, 4096, c.resize_short_side)
      .integer("resize_max_side", 16, 8192, c.resize_max_side)
      .integer("text_length", 0, kGdinoMaxTextLen, c.text_length)
      .integer("max_detections", 1, 900, c.post.max_detections)
      .number("box_threshold", 0.0, 1.0, c.post.box_threshold)
      .number("text_threshold", 0.0, 1.0, c.post.text_threshold)
      .number("nms_iou", 0.0, 1.0, c.post.nms_iou);
  if (s.ok() && !c.url.starts_with("http://") && !c.url.starts_with("https://"))
    s.fail("url", "must start with http:// or https://, got \"" + c.url + "\"");
  if (s.ok() && c.resize_max_side < c.resize_short_side) s.fail("resize_max_side", "must be >= resize_short_side");
  if (s.ok() && !c.token.empty() && !c.token_file.empty()) s.fail("token", "give token or token_file, not both");
  if (s.ok()) {
    if (auto st = kserve_check_token_transport(c.url, !c.token.empty()); !st) s.fail("token", st.error().message);
  }
  if (auto st = s.status(); !st) return st.error();
  c.vocab = vocab;
  return c;
}

std::string kserve_model_path(const KserveConfig& c) {
  std::string p = "/v2/models/" + c.model;
  if (!c.version.empty()) p += "/versions/" + c.version;
  return p;
}

bool kserve_is_loopback_host(std::string_view host) {
  std::string h(host);
  for (auto& ch : h) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (h == "localhost" || h.ends_with(".localhost") || h == "::1") return true;
  if (!h.starts_with("127.") || std::count(h.begin(), h.end(), '.') != 3) return false;
  return std::all_of(h.begin(), h.end(), [](char ch) { return ch == '.' || (ch >= '0' && ch <= '9'); });
}

std::string kserve_url_host(std::string_view url) {
  const auto scheme = url.find("://");
  if (scheme != std::string_view::npos) url.remove_prefix(scheme + 3);
  url = url.substr(0, url.find_first_of("/?#"));
  if (const auto at = url.rfind('@'); at != std::string_view::npos) url.remove_prefix(at + 1);
  if (url.starts_with('[')) return std::string(url.substr(1, url.find(']') - 1));
  return std::string(url.substr(0, url.find(':')));
}

Status kserve_check_token_transport(std::string_view url, bool has_token) {
  if (!has_token || !url.starts_with("http://")) return {};
  const std::string host = kserve_url_host(url);
  if (kserve_is_loopback_host(host)) return {};
  return make_error(ErrorCode::kInvalidArgument, "refusing to send the bearer token in clear text to " + host +
                                                     " over http://: use https:// or a loopback server");
}

Result<KserveGdinoModel> check_gdino_metadata(const kserve::ModelMetadata& md, const KserveConfig& config) {
  KserveGdinoModel m;
  std::array<kserve::DeclaredTensor, 7> in;
  for (std::size_t i = 0; i < in.size(); ++i) {
    auto t = kserve::match_tensor(md.inputs, input_specs()[i], i, "input");
    if (!t) return t.error();
    in[i] = std::move(*t);
    m.input_names[i] = in[i].name;
  }
  if (auto st = check_input_consistency(in, m, config); !st) return st.error();
  auto logits = kserve::match_tensor(md.outputs, {"logits", Datatype::kFp32, {-1, -1, -1}}, 0, "output");
  if (!logits) return logits.error();
  auto boxes = kserve::match_tensor(md.outputs, {"boxes", Datatype::kFp32, {-1, -1, 4}}, 1, "output");
  if (!boxes) return boxes.error();
  const auto& ls = logits->shape;
  const auto& bs = boxes->shape;
  if (!agree(ls[1], bs[1]) || !agree(ls[0], bs[0]))
    return make_failure(Failure::kWrongShape, "logits " + dims(ls) + " and boxes " + dims(bs) + " disagree");
  if (ls[2] >= 0 && m.text_length > 0 && static_cast<std::size_t>(ls[2]) < m.text_length)
    return make_failure(Failure::kWrongShape,
                        "logits " + dims(ls) + " have fewer than L=" + std::to_string(m.text_length) + " text columns");
  m.logits_name = logits->name;
  m.boxes_name = boxes->name;
  return m;
}

Result<kserve::InferRequest> encode_gdino_request(const KserveGdinoModel& model, const EncodedCaption& caption,
                                                  std::span<const GdinoImageInput* const> frames,
                                                  std::string_view request_id) {
  const auto B = static_cast<std::int64_t>(frames.size());
  if (B == 0) return make_error(ErrorCode::kInvalidArgument, "kserve: no frames to send");
  if (model.batch >= 0 && model.batch != B)
    return make_failure(Failure::kWrongShape,
                        "the model takes a batch of " + std::to_string(model.batch) + ", not " + std::to_string(B));
  const std::int64_t H = model.canvas.height, W = model.canvas.width;
  const auto L = static_cast<std::int64_t>(caption.length);
  std::vector<kserve::InputView> in(7);
  const std::array<std::vector<std::int64_t>, 7> shapes = {
      {{B, 3, H, W}, {B, H, W}, {B, L}, {B, L}, {B, L}, {B, L}, {B, L, L}}};
  const std::array<Datatype, 7> types = {Datatype::kFp32,  Datatype::kBool,  Datatype::kInt64, Datatype::kBool,
                                         Datatype::kInt64, Datatype::kInt64, Datatype::kBool};
  for (std::size_t i = 0; i < in.size(); ++i) {
    in[i].name = model.input_names[i].empty() ? kGdinoInputNames[i] : model.input_names[i];
    in[i].datatype = types[i];
    in[i].shape = shapes[i];
  }
  for (const GdinoImageInput* f : frames) {
    in[0].pieces.push_back(kserve::bytes_of(f->chw));
    in[1].pieces.push_back(kserve::bytes_of(f->mask));
    in[2].pieces.push_back(kserve::bytes_of(caption.input_ids));
    in[3].pieces.push_back(kserve::bytes_of(caption.attention_mask));
    in[4].pieces.push_back(kserve::bytes_of(caption.position_ids));
    in[5].pieces.push_back(kserve::bytes_of(caption.token_type_ids));
    in[6].pieces.push_back(kserve::bytes_of(caption.text_token_mask));
  }
  const std::array<std::string, 2> outputs = {model.logits_name, model.boxes_name};
  return kserve::encode_infer_request(in, outputs, request_id);
}

Result<std::vector<std::vector<Detection>>> gdino_detections_from_outputs(
    const KserveGdinoModel& model, const std::vector<kserve::OutputTensor>& outputs, std::size_t batch,
    const EncodedCaption& caption, std::span<const std::string> queries, const PostprocessOptions& post) {
  const auto* lt = find_output(outputs, model.logits_name);
  const auto* bt = find_output(outputs, model.boxes_name);
  if (!lt || !bt)
    return make_failure(Failure::kMalformedBody,
                        "the reply lacks output \"" + (lt ? model.boxes_name : model.logits_name) + "\"");
  const auto B = static_cast<std::int64_t>(batch);
  const auto& ls = lt->shape;
  const auto& bs = bt->shape;
  if (ls.size() != 3 || bs.size() != 3 || ls[0] != B || bs[0] != B || bs[2] != 4 || ls[1] != bs[1] ||
      ls[2] < static_cast<std::int64_t>(caption.length))
    return make_failure(Failure::kWrongShape, "outputs are logits " + dims(ls) + " and boxes " + dims(bs) +
                                                  "; expected [" + std::to_string(B) +
                                                  ",900,256] (at least L=" + std::to_string(caption.length) +
                                                  " text columns) and [" + std::to_string(B) + ",900,4]");
  const auto nq = static_cast<std::size_t>(ls[1]);
  const auto stride = static_cast<std::size_t>(ls[2]);
  std::vector<std::vector<Detection>> result;
  result.reserve(batch);
  for (std::size_t b = 0; b < batch; ++b) {
    const std::span<const float> logits(lt->values.data() + b * nq * stride, nq * stride);
    const std::span<const float> boxes(bt->values.data() + b * nq * 4, nq * 4);
    result.push_back(postprocess(logits, stride, boxes, nq, caption, queries, post));
  }
  return result;
}

}  // namespace grasp::perception
