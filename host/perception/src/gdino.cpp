// GroundingDINO on libtorch. Everything model-independent (caption, masks, post-processing)
// is in gdino_text.cpp; this file only converts buffers to tensors and runs the module.
#include "grasp/perception/gdino.hpp"

#include <torch/cuda.h>
#include <torch/script.h>

#include <array>
#include <chrono>

namespace grasp::perception {
namespace {

constexpr std::array<const char*, 7> kInputNames = {
    "img", "img_mask", "input_ids", "attention_mask", "position_ids", "token_type_ids", "text_token_mask"};

double us_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

struct GdinoDetector::Impl {
  GdinoConfig config;
  WordPieceTokenizer tokenizer;
  torch::jit::script::Module module;
  torch::Device device{torch::kCPU};
  // One entry per frame of a batch (entry 0 alone for detect()); every caption has the same L
  // when batching (create() requires a fixed text_length).
  std::vector<EncodedCaption> captions = std::vector<EncodedCaption>(1);
  std::vector<GdinoImageInput> inputs = std::vector<GdinoImageInput>(1);
  struct Staged {  // entries 0..B-1 back to back, for a forward of B > 1
    std::vector<float> chw;
    std::vector<std::uint8_t> mask, attention, text_mask;
    std::vector<std::int64_t> ids, positions, types;
  } staged;
  std::vector<float> logits, boxes;  // [B, nq, logit_stride], [B, nq, 4]
  std::size_t logit_stride = 0, num_queries = 0;

  Impl(GdinoConfig c, WordPieceTokenizer t) : config(std::move(c)), tokenizer(std::move(t)) {}

  std::string where() const { return "GroundingDINO model " + config.model.string(); }

  void stage(std::size_t batch) {
    staged = {};
    for (std::size_t b = 0; b < batch; ++b) {
      const auto& c = captions[b];
      const auto& in = inputs[b];
      staged.chw.insert(staged.chw.end(), in.chw.begin(), in.chw.end());
      staged.mask.insert(staged.mask.end(), in.mask.begin(), in.mask.end());
      staged.ids.insert(staged.ids.end(), c.input_ids.begin(), c.input_ids.end());
      staged.attention.insert(staged.attention.end(), c.attention_mask.begin(), c.attention_mask.end());
      staged.positions.insert(staged.positions.end(), c.position_ids.begin(), c.position_ids.end());
      staged.types.insert(staged.types.end(), c.token_type_ids.begin(), c.token_type_ids.end());
      staged.text_mask.insert(staged.text_mask.end(), c.text_token_mask.begin(), c.text_token_mask.end());
    }
  }

  // Runs the module on entries 0..batch-1 of the prepared buffers and copies logits/boxes out,
  // checking shapes.
  Status forward(std::size_t batch) {
    const auto B = static_cast<std::int64_t>(batch);
    const auto L = static_cast<std::int64_t>(captions[0].length);
    const auto H = config.input_height;
    const auto W = config.input_width;
    auto i64 = torch::TensorOptions().dtype(torch::kInt64);
    auto u8 = torch::TensorOptions().dtype(torch::kUInt8);
    // One frame is read in place; a batch is first copied back to back.
    if (batch > 1) stage(batch);
    const bool one = batch == 1;
    EncodedCaption& c = captions[0];
    float* chw = one ? inputs[0].chw.data() : staged.chw.data();
    std::uint8_t* mask = one ? inputs[0].mask.data() : staged.mask.data();
    std::int64_t* ids = one ? c.input_ids.data() : staged.ids.data();
    std::uint8_t* attention = one ? c.attention_mask.data() : staged.attention.data();
    std::int64_t* positions = one ? c.position_ids.data() : staged.positions.data();
    std::int64_t* types = one ? c.token_type_ids.data() : staged.types.data();
    std::uint8_t* text_mask = one ? c.text_token_mask.data() : staged.text_mask.data();
    std::vector<torch::jit::IValue> in;
    in.reserve(kInputNames.size());
    in.emplace_back(torch::from_blob(chw, {B, 3, H, W}, torch::kFloat32).to(device));
    in.emplace_back(torch::from_blob(mask, {B, H, W}, u8).to(torch::kBool).to(device));
    in.emplace_back(torch::from_blob(ids, {B, L}, i64).to(device));
    in.emplace_back(torch::from_blob(attention, {B, L}, u8).to(torch::kBool).to(device));
    in.emplace_back(torch::from_blob(positions, {B, L}, i64).to(device));
    in.emplace_back(torch::from_blob(types, {B, L}, i64).to(device));
    in.emplace_back(torch::from_blob(text_mask, {B, L, L}, u8).to(torch::kBool).to(device));
    torch::jit::IValue outv;
    try {
      torch::NoGradGuard no_grad;
      outv = module.forward(in);
    } catch (const std::exception& e) {
      std::string msg = e.what();
      if (auto nl = msg.find('\n'); nl != std::string::npos) msg.resize(nl);
      return make_error(ErrorCode::kInternal, where() + ": forward failed: " + msg);
    }
    return read_outputs(outv, B, L);
  }

  Status read_outputs(const torch::jit::IValue& outv, std::int64_t B, std::int64_t L) {
    torch::Tensor lt, bt;
    if (outv.isTuple() && outv.toTupleRef().elements().size() >= 2 && outv.toTupleRef().elements()[0].isTensor() &&
        outv.toTupleRef().elements()[1].isTensor()) {
      lt = outv.toTupleRef().elements()[0].toTensor();
      bt = outv.toTupleRef().elements()[1].toTensor();
    } else if (outv.isGenericDict()) {
      auto d = outv.toGenericDict();
      for (auto [lk, bk] : {std::pair{"pred_logits", "pred_boxes"}, {"logits", "boxes"}}) {
        if (d.contains(lk) && d.contains(bk)) {
          lt = d.at(lk).toTensor();
          bt = d.at(bk).toTensor();
        }
      }
    }
    if (!lt.defined() || !bt.defined())
      return make_error(ErrorCode::kUnsupported,
                        where() + ": wrong signature: forward must return (logits, boxes) tensors");
    if (lt.dim() != 3 || lt.size(0) != B || lt.size(2) < L || bt.dim() != 3 || bt.size(0) != B || bt.size(2) != 4 ||
        bt.size(1) != lt.size(1)) {
      const std::string b = std::to_string(B);
      return make_error(ErrorCode::kUnsupported, where() + ": wrong signature: outputs are logits " + shape(lt) +
                                                     " and boxes " + shape(bt) + "; expected [" + b +
                                                     ",900,256] (at least L=" + std::to_string(L) +
                                                     " text columns) and [" + b + ",900,4]");
    }
    lt = lt.to(torch::kCPU, torch::kFloat32).contiguous();
    bt = bt.to(torch::kCPU, torch::kFloat32).contiguous();
    logits.assign(lt.data_ptr<float>(), lt.data_ptr<float>() + lt.numel());
    boxes.assign(bt.data_ptr<float>(), bt.data_ptr<float>() + bt.numel());
    logit_stride = static_cast<std::size_t>(lt.size(2));
    num_queries = static_cast<std::size_t>(bt.size(1));
    return {};
  }

  // A forward of `batch` blank canvases with the caption "object", to check the output shapes.
  Status dry_run(std::size_t batch) {
    const std::vector<std::string> probe = {"object"};
    CaptionOptions copt;
    copt.pad_to = config.text_length;
    const std::size_t plane = static_cast<std::size_t>(config.input_width) * config.input_height;
    captions.resize(std::max(captions.size(), batch));
    inputs.resize(std::max(inputs.size(), batch));
    for (std::size_t b = 0; b < batch; ++b) {
      if (auto st = encode_caption_into(tokenizer, probe, copt, captions[b]); !st) return st.error();
      inputs[b].chw.assign(plane * 3, 0.0F);
      inputs[b].mask.assign(plane, 0);
    }
    return forward(batch);
  }

  // Entry `i` of the next forward: its caption and its canvas.
  Status prepare(std::size_t i, const image::RgbImage& image, std::span<const std::string> queries) {
    if (!image.valid()) return make_error(ErrorCode::kInvalidArgument, "gdino: image is not valid RGB8");
    if (captions.size() <= i) captions.resize(i + 1);
    if (inputs.size() <= i) inputs.resize(i + 1);
    CaptionOptions copt;
    copt.pad_to = config.text_length;
    if (auto st = encode_caption_into(tokenizer, queries, copt, captions[i]); !st) return st.error();
    const auto layout =
        gdino_input_layout({static_cast<int>(image.width), static_cast<int>(image.height)},
                           {config.input_width, config.input_height}, config.resize_short_side, config.resize_max_side);
    if (!layout) return layout.error();
    return gdino_fill_input(image, *layout, inputs[i]);
  }

  // The detections of entry `i` of the last forward.
  std::vector<Detection> detections(std::size_t i, std::span<const std::string> queries) const {
    const std::size_t nl = num_queries * logit_stride;
    const std::span<const float> l(logits.data() + i * nl, nl);
    const std::span<const float> bx(boxes.data() + i * num_queries * 4, num_queries * 4);
    return postprocess(l, logit_stride, bx, num_queries, captions[i], queries, config.post);
  }

  static std::string shape(const torch::Tensor& t) {
    std::string s = "[";
    for (std::int64_t i = 0; i < t.dim(); ++i) {
      if (i > 0) s += ',';
      s += std::to_string(t.size(i));
    }
    s += ']';
    return s;
  }
};

GdinoDetector::GdinoDetector(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GdinoDetector::~GdinoDetector() = default;

Result<std::unique_ptr<GdinoDetector>> GdinoDetector::create(const GdinoConfig& config) {
  if (config.max_batch < 1 || config.max_batch > kGdinoMaxBatch)
    return make_error(ErrorCode::kInvalidArgument,
                      "gdino.max_batch: must be in [1, " + std::to_string(kGdinoMaxBatch) + "]");
  if (config.max_batch > 1 && config.text_length == 0)
    return make_error(ErrorCode::kInvalidArgument,
                      "gdino.max_batch: batching needs a fixed gdino.text_length (every caption padded to one L)");
  if (config.input_width < 32 || config.input_height < 32)
    return make_error(ErrorCode::kInvalidArgument, "gdino.input_width/input_height: must be >= 32");
  if (config.resize_short_side < 16 || config.resize_max_side < config.resize_short_side)
    return make_error(ErrorCode::kInvalidArgument,
                      "gdino.resize_short_side/resize_max_side: need 16 <= short side <= max side");
  // The model first: a missing model is the error to report, not the vocab that was looked for
  // next to it.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(config.model, ec))
    return make_error(ErrorCode::kNotFound, "GroundingDINO model " + config.model.string() + ": no such file");
  auto tok = WordPieceTokenizer::from_file(config.vocab);
  if (!tok) return tok.error();
  auto impl = std::make_unique<Impl>(config, std::move(tok).value());
  if (config.device == "cpu") {
    impl->device = torch::Device(torch::kCPU);
  } else {
    try {
      impl->device = torch::Device(config.device);
    } catch (const std::exception&) {
      return make_error(ErrorCode::kInvalidArgument, "gdino.device: \"" + config.device + "\" is not a torch device");
    }
    if (impl->device.is_cuda() && !torch::cuda::is_available())
      return make_error(ErrorCode::kUnsupported, "gdino.device: \"" + config.device +
                                                     "\" requested but this libtorch has no usable CUDA device");
  }
  try {
    impl->module = torch::jit::load(config.model.string(), impl->device);
    impl->module.eval();
  } catch (const std::exception& e) {
    std::string msg = e.what();
    if (auto nl = msg.find('\n'); nl != std::string::npos) msg.resize(nl);
    return make_error(ErrorCode::kInvalidArgument, "GroundingDINO model " + config.model.string() +
                                                       ": not a loadable TorchScript file (" + msg + ")");
  }
  // The schema tells input count and names without running anything.
  auto method = impl->module.find_method("forward");
  if (!method) return make_error(ErrorCode::kUnsupported, impl->where() + ": wrong signature: no forward method");
  const auto& args = method->function().getSchema().arguments();
  std::string got;
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (i > 1) got += ", ";
    got += args[i].name();
  }
  bool names_ok = args.size() == kInputNames.size() + 1;
  for (std::size_t i = 0; names_ok && i < kInputNames.size(); ++i) names_ok = args[i + 1].name() == kInputNames[i];
  if (!names_ok)
    return make_error(
        ErrorCode::kUnsupported,
        impl->where() + ": wrong signature: forward takes (" + got +
            "); expected (img, img_mask, input_ids, attention_mask, position_ids, token_type_ids, "
            "text_token_mask): an export from before the padded canvas? re-run tools/export_groundingdino.py");
  if (config.dry_run_on_load) {
    if (auto st = impl->dry_run(1); !st) return st.error();
    if (config.max_batch > 1) {
      if (auto st = impl->dry_run(config.max_batch); !st)
        return make_error(ErrorCode::kUnsupported, "gdino.max_batch: " + impl->where() + " does not take a batch of " +
                                                       std::to_string(config.max_batch) + " (" + st.error().message +
                                                       "); export it with a batch dimension or set max_batch to 1");
    }
  }
  return std::unique_ptr<GdinoDetector>(new GdinoDetector(std::move(impl)));
}

Result<std::vector<Detection>> GdinoDetector::detect(const image::RgbImage& image,
                                                     std::span<const std::string> queries) {
  Impl& m = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  if (auto st = m.prepare(0, image, queries); !st) return st.error();
  timings_.preprocess_us = us_since(t0);
  const auto t1 = std::chrono::steady_clock::now();
  if (auto st = m.forward(1); !st) return st.error();
  timings_.forward_us = us_since(t1);
  const auto t2 = std::chrono::steady_clock::now();
  auto dets = m.detections(0, queries);
  timings_.postprocess_us = us_since(t2);
  return dets;
}

std::size_t GdinoDetector::max_batch() const noexcept { return impl_->config.max_batch; }

// Up to max_batch frames per forward; a frame that cannot be prepared gets its own error and
// leaves the others in the batch; a failed forward is every frame's error.
std::vector<Result<std::vector<Detection>>> GdinoDetector::detect_batch(
    std::span<const image::RgbImage* const> images, std::span<const std::span<const std::string>> queries) {
  Impl& m = *impl_;
  if (m.config.max_batch <= 1 || images.size() <= 1 || images.size() != queries.size())
    return Detector::detect_batch(images, queries);
  std::vector<Result<std::vector<Detection>>> out(images.size(),
                                                  Result<std::vector<Detection>>(std::vector<Detection>{}));
  timings_ = {};
  std::vector<std::size_t> entry_of;  // entry -> frame index
  for (std::size_t first = 0; first < images.size(); first += m.config.max_batch) {
    const std::size_t end = std::min(images.size(), first + m.config.max_batch);
    const auto t0 = std::chrono::steady_clock::now();
    entry_of.clear();
    for (std::size_t i = first; i < end; ++i) {
      const Status st = images[i] == nullptr ? Status(make_error(ErrorCode::kInvalidArgument, "gdino: no image"))
                                             : m.prepare(entry_of.size(), *images[i], queries[i]);
      if (st) {
        entry_of.push_back(i);
      } else {
        out[i] = st.error();
      }
    }
    timings_.preprocess_us += us_since(t0);
    if (entry_of.empty()) continue;
    const auto t1 = std::chrono::steady_clock::now();
    const Status fwd = m.forward(entry_of.size());
    timings_.forward_us += us_since(t1);
    const auto t2 = std::chrono::steady_clock::now();
    for (std::size_t e = 0; e < entry_of.size(); ++e) {
      const std::size_t i = entry_of[e];
      out[i] = fwd ? Result<std::vector<Detection>>(m.detections(e, queries[i])) : fwd.error();
    }
    timings_.postprocess_us += us_since(t2);
  }
  return out;
}

}  // namespace grasp::perception
