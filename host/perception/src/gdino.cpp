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
  EncodedCaption caption;
  GdinoImageInput image_input;
  std::vector<float> logits, boxes;
  std::size_t logit_stride = 0;

  Impl(GdinoConfig c, WordPieceTokenizer t) : config(std::move(c)), tokenizer(std::move(t)) {}

  std::string where() const { return "GroundingDINO model " + config.model.string(); }

  // Runs the module on the prepared buffers and copies logits/boxes out, checking shapes.
  Status forward() {
    const auto L = static_cast<std::int64_t>(caption.length);
    const auto H = config.input_height;
    const auto W = config.input_width;
    auto i64 = torch::TensorOptions().dtype(torch::kInt64);
    auto u8 = torch::TensorOptions().dtype(torch::kUInt8);
    std::vector<torch::jit::IValue> in;
    in.reserve(kInputNames.size());
    in.emplace_back(torch::from_blob(image_input.chw.data(), {1, 3, H, W}, torch::kFloat32).to(device));
    in.emplace_back(torch::from_blob(image_input.mask.data(), {1, H, W}, u8).to(torch::kBool).to(device));
    in.emplace_back(torch::from_blob(caption.input_ids.data(), {1, L}, i64).to(device));
    in.emplace_back(torch::from_blob(caption.attention_mask.data(), {1, L}, u8).to(torch::kBool).to(device));
    in.emplace_back(torch::from_blob(caption.position_ids.data(), {1, L}, i64).to(device));
    in.emplace_back(torch::from_blob(caption.token_type_ids.data(), {1, L}, i64).to(device));
    in.emplace_back(torch::from_blob(caption.text_token_mask.data(), {1, L, L}, u8).to(torch::kBool).to(device));
    torch::jit::IValue outv;
    try {
      torch::NoGradGuard no_grad;
      outv = module.forward(in);
    } catch (const std::exception& e) {
      std::string msg = e.what();
      if (auto nl = msg.find('\n'); nl != std::string::npos) msg.resize(nl);
      return make_error(ErrorCode::kInternal, where() + ": forward failed: " + msg);
    }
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
    if (lt.dim() != 3 || lt.size(0) != 1 || lt.size(2) < L || bt.dim() != 3 || bt.size(0) != 1 || bt.size(2) != 4 ||
        bt.size(1) != lt.size(1))
      return make_error(ErrorCode::kUnsupported,
                        where() + ": wrong signature: outputs are logits " + shape(lt) + " and boxes " + shape(bt) +
                            "; expected [1,900,256] (at least L=" + std::to_string(L) + " text columns) and [1,900,4]");
    lt = lt.to(torch::kCPU, torch::kFloat32).contiguous();
    bt = bt.to(torch::kCPU, torch::kFloat32).contiguous();
    logits.assign(lt.data_ptr<float>(), lt.data_ptr<float>() + lt.numel());
    boxes.assign(bt.data_ptr<float>(), bt.data_ptr<float>() + bt.numel());
    logit_stride = static_cast<std::size_t>(lt.size(2));
    return {};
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
    const std::vector<std::string> probe = {"object"};
    CaptionOptions copt;
    copt.pad_to = config.text_length;
    if (auto st = encode_caption_into(impl->tokenizer, probe, copt, impl->caption); !st) return st.error();
    const std::size_t plane = static_cast<std::size_t>(config.input_width) * config.input_height;
    impl->image_input.chw.assign(plane * 3, 0.0F);
    impl->image_input.mask.assign(plane, 0);
    if (auto st = impl->forward(); !st) return st.error();
  }
  return std::unique_ptr<GdinoDetector>(new GdinoDetector(std::move(impl)));
}

Result<std::vector<Detection>> GdinoDetector::detect(const image::RgbImage& image,
                                                     std::span<const std::string> queries) {
  if (!image.valid()) return make_error(ErrorCode::kInvalidArgument, "gdino: image is not valid RGB8");
  Impl& m = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  CaptionOptions copt;
  copt.pad_to = m.config.text_length;
  if (auto st = encode_caption_into(m.tokenizer, queries, copt, m.caption); !st) return st.error();
  const auto layout = gdino_input_layout({static_cast<int>(image.width), static_cast<int>(image.height)},
                                         {m.config.input_width, m.config.input_height}, m.config.resize_short_side,
                                         m.config.resize_max_side);
  if (!layout) return layout.error();
  if (auto st = gdino_fill_input(image, *layout, m.image_input); !st) return st.error();
  timings_.preprocess_us = us_since(t0);
  const auto t1 = std::chrono::steady_clock::now();
  if (auto st = m.forward(); !st) return st.error();
  timings_.forward_us = us_since(t1);
  const auto t2 = std::chrono::steady_clock::now();
  const std::size_t nq = m.boxes.size() / 4;
  auto dets = postprocess(m.logits, m.logit_stride, m.boxes, nq, m.caption, queries, m.config.post);
  timings_.postprocess_us = us_since(t2);
  return dets;
}

}  // namespace grasp::perception
