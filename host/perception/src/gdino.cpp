// GroundingDINO on libtorch. Everything model-independent (caption, masks, post-processing)
// is in gdino_text.cpp; this file only converts buffers to tensors and runs the module.
#include "grasp/perception/gdino.hpp"

#include <torch/cuda.h>
#include <torch/script.h>

#include <array>
#include <chrono>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace grasp::perception {
namespace {

constexpr std::array<const char*, 6> kInputNames = {"img",          "input_ids",      "attention_mask",
                                                    "position_ids", "token_type_ids", "text_token_mask"};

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
  cv::Mat resized;
  std::vector<float> img_chw;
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
    in.reserve(6);
    in.emplace_back(torch::from_blob(img_chw.data(), {1, 3, H, W}, torch::kFloat32).to(device));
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

  // RGB8 -> resized float CHW with ImageNet mean/std.
  void preprocess(const image::RgbImage& image) {
    const int W = config.input_width;
    const int H = config.input_height;
    const cv::Mat src(static_cast<int>(image.height), static_cast<int>(image.width), CV_8UC3,
                      const_cast<std::uint8_t*>(image.pixels.data()));
    // Never alias `resized` to the caller's pixels: a later resize into a same-sized header
    // would write into memory the caller has since freed.
    const cv::Mat* in = &src;
    if (static_cast<int>(image.width) != W || static_cast<int>(image.height) != H) {
      cv::resize(src, resized, {W, H}, 0, 0, cv::INTER_LINEAR);
      in = &resized;
    }
    static constexpr float kMean[3] = {0.485F, 0.456F, 0.406F};
    static constexpr float kStd[3] = {0.229F, 0.224F, 0.225F};
    const std::size_t plane = static_cast<std::size_t>(W) * H;
    img_chw.resize(plane * 3);
    float scale[3], offset[3];
    for (int c = 0; c < 3; ++c) {
      scale[c] = 1.0F / (255.0F * kStd[c]);
      offset[c] = -kMean[c] / kStd[c];
    }
    float* r = img_chw.data();
    float* g = r + plane;
    float* b = g + plane;
    for (int y = 0; y < H; ++y) {
      const std::uint8_t* px = in->ptr<std::uint8_t>(y);
      const std::size_t row = static_cast<std::size_t>(y) * W;
      for (int x = 0; x < W; ++x) {
        const std::uint8_t* p = px + 3 * static_cast<std::ptrdiff_t>(x);
        r[row + x] = p[0] * scale[0] + offset[0];
        g[row + x] = p[1] * scale[1] + offset[1];
        b[row + x] = p[2] * scale[2] + offset[2];
      }
    }
  }
};

GdinoDetector::GdinoDetector(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GdinoDetector::~GdinoDetector() = default;

Result<std::unique_ptr<GdinoDetector>> GdinoDetector::create(const GdinoConfig& config) {
  if (config.input_width < 32 || config.input_height < 32)
    return make_error(ErrorCode::kInvalidArgument, "gdino.input_width/input_height: must be >= 32");
  auto tok = WordPieceTokenizer::from_file(config.vocab);
  if (!tok) return tok.error();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(config.model, ec))
    return make_error(ErrorCode::kNotFound, "GroundingDINO model " + config.model.string() + ": no such file");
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
            "); expected (img, input_ids, attention_mask, position_ids, token_type_ids, text_token_mask)");
  if (config.dry_run_on_load) {
    const std::vector<std::string> probe = {"object"};
    CaptionOptions copt;
    copt.pad_to = config.text_length;
    if (auto st = encode_caption_into(impl->tokenizer, probe, copt, impl->caption); !st) return st.error();
    impl->img_chw.assign(static_cast<std::size_t>(config.input_width) * config.input_height * 3, 0.0F);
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
  m.preprocess(image);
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
