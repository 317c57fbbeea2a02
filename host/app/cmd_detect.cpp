// grasp-host detect IMAGE --query Q [--query ...] [--detector embedded|gdino|kserve]
//                        [gdino: --model FILE --vocab FILE --device cpu|cuda --gdino-config FILE]
//                        [kserve: --url URL --vocab FILE --kserve-model NAME --kserve-version V
//                                 --timeout-ms MS --token-file FILE] [--json] [--png OUT]
// Runs one detector on one image. With --json, stdout is exactly
// {"detections":[{"label":...,"box":[cx,cy,w,h],"logit":...}]} and nothing else; warnings and
// errors go to stderr.
#include <CLI/CLI.hpp>

#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "detector_setup.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/perception/scene_state.hpp"
#include "grasp/render/render.hpp"
#include "grasp/render/report.hpp"

namespace grasp::host {
namespace {

namespace gp = grasp::perception;

struct DetectArgs {
  std::string image;
  std::vector<std::string> queries;
  std::string detector;  // "", "embedded", "gdino" or "kserve"
  std::string model;
  std::string vocab;
  std::string device;  // empty: from gdino.json, else cpu
  std::string gdino_json;
  std::optional<double> box_threshold;   // unset: gdino.json's, else 0.35
  std::optional<double> text_threshold;  // unset: gdino.json's, else 0.25
  std::optional<double> nms_iou;
  std::string url;  // kserve
  std::string kserve_model = "groundingdino";
  std::string kserve_version;
  int timeout_ms = 5000;
  std::string token_file;
  bool json = false;
  std::string png;
};

// JPEG goes through the hardened libjpeg-turbo path; other formats through OpenCV.
Result<image::RgbImage> load_image(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::kNotFound, path + ": cannot open");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  image::RgbImage img;
  if (bytes.size() >= 2 && bytes[0] == 0xFF && bytes[1] == 0xD8) {
    image::DecodeLimits lim;
    lim.allow_progressive = true;  // a local file, not a network frame
    auto dec = image::JpegDecoder::create(lim);
    if (!dec) return dec.error();
    if (auto st = dec->decode(bytes, img); !st) return make_error(st.error().code, path + ": " + st.error().message);
    return img;
  }
  auto bgr = render::read_image(path);
  if (!bgr) return bgr.error();
  cv::Mat rgb;
  cv::cvtColor(*bgr, rgb, cv::COLOR_BGR2RGB);
  img.resize(static_cast<std::uint32_t>(rgb.cols), static_cast<std::uint32_t>(rgb.rows));
  for (int y = 0; y < rgb.rows; ++y)
    std::memcpy(img.pixels.data() + static_cast<std::size_t>(y) * rgb.cols * 3, rgb.ptr(y),
                static_cast<std::size_t>(rgb.cols) * 3);
  return img;
}

Status write_annotated(const image::RgbImage& img, const std::vector<Detection>& dets,
                       const std::vector<std::string>& queries, const std::string& path) {
  cv::Mat bgr = render::bgr_from_rgb(img);
  std::vector<render::LabeledBox> boxes;
  for (const auto& d : dets) {
    const auto qi = static_cast<std::size_t>(std::find(queries.begin(), queries.end(), d.label) - queries.begin());
    boxes.push_back({d.box, d.label, render::group_colour(qi), d.logit});
  }
  render::draw_boxes(bgr, boxes);
  return render::write_png(bgr, path);
}

Result<gp::GdinoConfig> gdino_from_args(const DetectArgs& a) {
  if (a.model.empty()) return make_error(ErrorCode::kInvalidArgument, "--detector gdino needs --model FILE");
  gp::GdinoConfig cfg;
  // The export writes gdino.json (fixed input size and text length) next to the model.
  const auto json_path = a.gdino_json.empty() ? std::filesystem::path(a.model).parent_path() / "gdino.json"
                                              : std::filesystem::path(a.gdino_json);
  if (std::ifstream in(json_path); in) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      return make_error(ErrorCode::kBadJson, json_path.string() + ": " + e.what());
    }
    auto parsed = gp::gdino_config_from_json(j.contains("gdino") ? j["gdino"] : j);
    if (!parsed) return make_error(parsed.error().code, json_path.string() + ": " + parsed.error().message);
    cfg = std::move(parsed).value();
  } else if (!a.gdino_json.empty()) {
    return make_error(ErrorCode::kNotFound, json_path.string() + ": cannot open");
  }
  cfg.model = a.model;
  if (!a.vocab.empty())
    cfg.vocab = a.vocab;
  else if (cfg.vocab.empty())
    cfg.vocab = std::filesystem::path(a.model).parent_path() / "vocab.txt";
  if (!a.device.empty()) cfg.device = a.device;
  if (a.box_threshold) cfg.post.box_threshold = *a.box_threshold;
  if (a.text_threshold) cfg.post.text_threshold = *a.text_threshold;
  if (a.nms_iou) cfg.post.nms_iou = *a.nms_iou;
  cfg.dry_run_on_load = false;  // one image: the real forward checks the output shapes anyway
  return cfg;
}

// The flags as a "kserve" section, so they are checked by the same parser as the config's.
Result<gp::KserveConfig> kserve_from_args(const DetectArgs& a) {
  if (a.url.empty()) return make_error(ErrorCode::kInvalidArgument, "--detector kserve needs --url URL");
  if (a.vocab.empty()) return make_error(ErrorCode::kInvalidArgument, "--detector kserve needs --vocab FILE");
  nlohmann::json j = {{"url", a.url}, {"vocab", a.vocab}, {"model", a.kserve_model}, {"timeout_ms", a.timeout_ms}};
  if (!a.kserve_version.empty()) j["version"] = a.kserve_version;
  if (!a.token_file.empty()) j["token_file"] = a.token_file;
  if (a.box_threshold) j["box_threshold"] = *a.box_threshold;
  if (a.text_threshold) j["text_threshold"] = *a.text_threshold;
  if (a.nms_iou) j["nms_iou"] = *a.nms_iou;
  return gp::kserve_config_from_json(j);
}

Result<DetectorSpec> spec_from_args(const DetectArgs& a) {
  DetectorSpec spec;
  spec.kind = a.detector.empty() ? (a.model.empty() ? "embedded" : "gdino") : a.detector;
  spec.on_warning = [](std::string_view msg) { std::cerr << "warning: " << msg << '\n'; };
  if (spec.kind == "gdino") {
    auto g = gdino_from_args(a);
    if (!g) return g.error();
    spec.gdino = std::move(*g);
  } else if (spec.kind == "kserve") {
    auto k = kserve_from_args(a);
    if (!k) return k.error();
    spec.kserve = std::move(*k);
  }
  return spec;
}

int run_detect(const DetectArgs& a) {
  auto spec = spec_from_args(a);
  if (!spec) {
    std::cerr << "grasp-host detect: " << spec.error().message << '\n';
    return kExitUsage;
  }
  auto det = make_detector(*spec);
  if (!det) {
    std::cerr << "grasp-host detect: " << det.error().message << '\n';
    // A server that answers badly is a runtime failure, not a usage error.
    const bool usage = !gp::kserve::failure_of(det.error()) &&
                       (det.error().code == ErrorCode::kInvalidArgument || det.error().code == ErrorCode::kUnsupported);
    return usage ? kExitUsage : kExitError;
  }
  auto img = load_image(a.image);
  if (!img) {
    std::cerr << "grasp-host detect: " << img.error().message << '\n';
    return kExitError;
  }
  auto dets = (*det)->detect(*img, a.queries);
  if (!dets) {
    std::cerr << "grasp-host detect: " << dets.error().message << '\n';
    return kExitError;
  }
  if (a.json) {
    std::cout << gp::detections_to_json(*dets).dump() << '\n';
  } else {
    std::cout << (*det)->name() << " detector, " << img->width << "x" << img->height << ", " << dets->size()
              << " detection(s)\n";
    for (const auto& d : *dets) {
      std::cout << "  " << d.label << "  logit " << d.logit << "  box [" << d.box.cx << ", " << d.box.cy << ", "
                << d.box.w << ", " << d.box.h << "]\n";
    }
  }
  if (!a.png.empty()) {
    if (auto st = write_annotated(*img, *dets, a.queries, a.png); !st) {
      std::cerr << "grasp-host detect: " << st.error().message << '\n';
      return kExitError;
    }
  }
  return kExitOk;
}

}  // namespace

CommandRunner add_detect_command(CLI::App& app) {
  auto args = std::make_shared<DetectArgs>();
  auto* sub = app.add_subcommand("detect", "Detect the queried objects in one image (JPEG, PNG, ...)");
  sub->add_option("image", args->image, "Image file")->required();
  sub->add_option("-q,--query", args->queries, "A query phrase, e.g. \"pink bottle\" (repeatable)")->required();
  sub->add_option("--detector", args->detector, "embedded (default without --model), gdino or kserve")
      ->check(CLI::IsMember({"embedded", "gdino", "kserve"}));
  sub->add_option("--model", args->model, "GroundingDINO TorchScript file (implies --detector gdino)");
  sub->add_option("--vocab", args->vocab, "bert-base-uncased vocab.txt (gdino default: next to the model)");
  sub->add_option("--url", args->url, "kserve: the KServe v2 / Triton server, e.g. http://127.0.0.1:8000");
  sub->add_option("--kserve-model", args->kserve_model, "kserve: the model's name on the server (groundingdino)");
  sub->add_option("--kserve-version", args->kserve_version, "kserve: the model version (default: the server's)");
  sub->add_option("--timeout-ms", args->timeout_ms, "kserve: per-request timeout")->check(CLI::Range(1, 600000));
  sub->add_option("--token-file", args->token_file,
                  "kserve: file holding the bearer token (or env GRASP_KSERVE_TOKEN)");
  sub->add_option("--device", args->device, "cpu or cuda (default: gdino.json's, else cpu)")
      ->check(CLI::IsMember({"cpu", "cuda"}));
  sub->add_option("--gdino-config", args->gdino_json,
                  "gdino.json from tools/export_groundingdino.py (default: next to the model)");
  sub->add_option("--box-threshold", args->box_threshold, "GroundingDINO box threshold")->check(CLI::Range(0.0, 1.0));
  sub->add_option("--text-threshold", args->text_threshold, "GroundingDINO text threshold")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--nms", args->nms_iou, "Per-label NMS IoU (0 = off)")->check(CLI::Range(0.0, 1.0));
  sub->add_flag("--json", args->json, "Print {\"detections\":[...]} only");
  sub->add_option("--png", args->png, "Write the image with labelled boxes to this PNG");
  return [args] { return run_detect(*args); };
}

}  // namespace grasp::host
