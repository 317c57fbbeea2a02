// The "kserve" detector over HTTP against tests/support/kserve_twin.py, a KServe v2 server that
// serves the tiny TorchScript GroundingDINO stand-in (make_tiny_gdino.py) from the Triton model
// repository tools/export_groundingdino.py writes for it. Triton itself does not install here.
// Each failure mode is provoked through the twin's /twin/control hook.
#include "grasp/kserve/kserve_detector.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "grasp/testing/child_process.hpp"
#include "grasp/testing/temp_dir.hpp"
#include "grasp/testing/wait.hpp"
#ifdef GRASP_HAVE_TORCH
#include "grasp/perception/gdino.hpp"
#endif

namespace grasp::kserve {
namespace {

namespace gp = grasp::perception;
using gp::kserve::Failure;
using gp::kserve::failure_of;
using nlohmann::json;

const std::filesystem::path kTinyDir = GRASP_TINY_GDINO_DIR;
constexpr const char* kToken = "s3cret-token";

image::RgbImage solid(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  image::RgbImage img;
  img.resize(w, h);
  for (std::size_t i = 0; i < img.pixels.size(); i += 3) {
    img.pixels[i] = r;
    img.pixels[i + 1] = g;
    img.pixels[i + 2] = b;
  }
  return img;
}

class Kserve : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new grasp::testing::TempDir();
    const auto port_file = dir_->path() / "port";
    std::ofstream(dir_->path() / "token") << kToken << '\n';
    twin_ = new grasp::testing::ChildProcess(
        {GRASP_SYSTEM_PYTHON, GRASP_KSERVE_TWIN, "--model-repository", (kTinyDir / "triton").string(), "--port-file",
         port_file.string(), "--token", kToken},
        dir_->path() / "twin.log");
    ASSERT_TRUE(twin_->started());
    // Loading torch takes seconds; the deadline only bounds a broken start.
    ASSERT_TRUE(grasp::testing::wait_until([&] { return std::filesystem::exists(port_file); }, 60000)) << twin_->log();
    int port = 0;
    std::ifstream(port_file) >> port;
    url_ = "http://127.0.0.1:" + std::to_string(port);
    TransportConfig tc;
    tc.base_url = url_;
    control_ = make_curl_transport(tc).release();
  }
  static void TearDownTestSuite() {
    delete control_;
    delete twin_;
    delete dir_;
  }
  // A request an earlier test gave up on (the timeout test) may still be sleeping in the twin.
  void SetUp() override {
    ASSERT_TRUE(grasp::testing::wait_until([] { return stats().value("concurrent", -1) == 0; }, 10000));
    control({{"reset", true}});
  }

  static void control(const json& update) {
    const std::string body = update.dump();
    auto r = control_->post("/twin/control", body, body.size());
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_EQ(r->status, 200);
  }
  static json stats() {
    auto r = control_->get("/twin/stats");
    EXPECT_TRUE(r.ok());
    return r.ok() ? json::parse(r->body) : json{};
  }

  static gp::KserveConfig config() {
    gp::KserveConfig c;
    c.url = url_;
    c.model = "tiny_gdino";
    c.vocab = kTinyDir / "vocab.txt";
    c.token_file = (dir_->path() / "token").string();
    c.resize_short_side = 48;
    c.resize_max_side = 80;
    c.timeout_ms = 10000;
    c.backoff_initial_ms = 5;
    return c;
  }

  static Result<std::unique_ptr<KserveDetector>> create(const gp::KserveConfig& c = config()) {
    return KserveDetector::create(c);
  }

  static grasp::testing::TempDir* dir_;
  static grasp::testing::ChildProcess* twin_;
  static Transport* control_;
  static std::string url_;
};
grasp::testing::TempDir* Kserve::dir_ = nullptr;
grasp::testing::ChildProcess* Kserve::twin_ = nullptr;
Transport* Kserve::control_ = nullptr;
std::string Kserve::url_;

void expect_same(const std::vector<Detection>& a, const std::vector<Detection>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].label, b[i].label) << i;
    EXPECT_NEAR(a[i].logit, b[i].logit, 1e-6) << i;
    EXPECT_NEAR(a[i].box.cx, b[i].box.cx, 1e-6) << i;
    EXPECT_NEAR(a[i].box.cy, b[i].box.cy, 1e-6) << i;
    EXPECT_NEAR(a[i].box.w, b[i].box.w, 1e-6) << i;
    EXPECT_NEAR(a[i].box.h, b[i].box.h, 1e-6) << i;
  }
}

TEST_F(Kserve, TheServedModelsShapesComeFromItsMetadata) {
  auto d = create();
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ((*d)->served_model().canvas, (gp::ImageSize{80, 48}));
  EXPECT_EQ((*d)->served_model().text_length, 16U);
  EXPECT_EQ((*d)->served_model().logits_name, "logits__0");
  EXPECT_EQ((*d)->name(), "kserve");
}

// The tiny model: slot k of phrase "bright ball" has logit 0.9, cx = 0.05 + 0.1 * position id,
// cy = vh / (vh + vw) of the unpadded frame (640x480 -> 64x48), h = sigmoid(normalized red).
TEST_F(Kserve, DetectionsFollowTheModelsOutputsThroughTheSamePostprocessing) {
  auto d = create();
  ASSERT_TRUE(d.ok()) << d.error().message;
  const std::vector<std::string> q = {"dim cube", "bright ball"};
  auto r = (*d)->detect(solid(640, 480, 255, 10, 128), q);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 6U);
  EXPECT_EQ((*r)[0].label, "dim cube");
  EXPECT_EQ((*r)[3].label, "bright ball");
  EXPECT_NEAR((*r)[3].logit, 0.9, 1e-6);
  EXPECT_NEAR((*r)[4].box.cx, 0.15, 1e-6);
  EXPECT_NEAR((*r)[4].box.cy, 48.0 / (48.0 + 64.0), 1e-6);
  EXPECT_NEAR((*r)[4].box.h, 1.0 / (1.0 + std::exp(-(1.0 - 0.485) / 0.229)), 1e-5);
  EXPECT_EQ((*d)->last_timings().attempts, 1);
}

#ifdef GRASP_HAVE_TORCH
TEST_F(Kserve, DetectionsEqualTheInProcessBackendOnTheSameModelAndFrames) {
  gp::GdinoConfig g;
  g.model = kTinyDir / "tiny_gdino.pt";
  g.vocab = kTinyDir / "vocab.txt";
  g.input_width = 80;
  g.input_height = 48;
  g.resize_short_side = 48;
  g.resize_max_side = 80;
  g.text_length = 16;  // the repository's fixed L
  auto local = gp::GdinoDetector::create(g);
  ASSERT_TRUE(local.ok()) << local.error().message;
  auto remote = create();
  ASSERT_TRUE(remote.ok()) << remote.error().message;
  const std::vector<std::vector<std::string>> queries = {
      {"dim cube", "bright ball"}, {"faint cube", "bright ball"}, {"red cube"}, {"pink bottle", "dim objects"}};
  const std::vector<image::RgbImage> frames = {solid(640, 480, 255, 10, 128), solid(96, 48, 0, 0, 0),
                                               solid(48, 64, 30, 200, 90), solid(1920, 1080, 128, 128, 128)};
  for (const auto& f : frames) {
    for (const auto& q : queries) {
      auto a = (*local)->detect(f, q);
      auto b = (*remote)->detect(f, q);
      ASSERT_TRUE(a.ok()) << a.error().message;
      ASSERT_TRUE(b.ok()) << b.error().message;
      expect_same(*b, *a);
    }
  }
}
#endif

TEST_F(Kserve, ABatchOfFramesInOneRequestEqualsOneRequestPerFrame) {
  auto d = create();
  ASSERT_TRUE(d.ok()) << d.error().message;
  const std::vector<std::string> q = {"bright ball"};
  const auto a = solid(640, 480, 255, 10, 128);
  const auto b = solid(96, 48, 0, 90, 0);
  const image::RgbImage* both[] = {&a, &b};
  const int before = stats()["infer_requests"];
  auto batch = (*d)->detect_frames(both, q);
  ASSERT_TRUE(batch.ok()) << batch.error().message;
  EXPECT_EQ(stats()["infer_requests"].get<int>(), before + 1);
  ASSERT_EQ(batch->size(), 2U);
  auto one = (*d)->detect(a, q);
  auto two = (*d)->detect(b, q);
  ASSERT_TRUE(one.ok() && two.ok());
  expect_same((*batch)[0], *one);
  expect_same((*batch)[1], *two);
  EXPECT_NE((*batch)[0].front().box.cy, (*batch)[1].front().box.cy);  // the frames really differ
}

TEST_F(Kserve, TheServicesBatchSendsFramesWithTheSameQueriesInOneRequest) {
  auto d = create();
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_GT((*d)->max_batch(), 1U);
  const std::vector<std::string> q1 = {"bright ball"}, q2 = {"green block"};
  const auto a = solid(640, 480, 255, 10, 128);
  const auto b = solid(640, 480, 0, 90, 0);
  const auto c = solid(640, 480, 20, 200, 40);
  const image::RgbImage* frames[] = {&a, &b, &c};
  const std::span<const std::string> queries[] = {q1, q2, q1};  // a and c share theirs
  const int before = stats()["infer_requests"];
  auto batch = (*d)->detect_batch(frames, queries);
  EXPECT_EQ(stats()["infer_requests"].get<int>(), before + 2);  // {a, c} and {b}
  ASSERT_EQ(batch.size(), 3U);
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_TRUE(batch[i].ok()) << batch[i].error().message;
    auto one = (*d)->detect(*frames[i], queries[i]);
    ASSERT_TRUE(one.ok()) << one.error().message;
    expect_same(*batch[i], *one);
  }
}

TEST_F(Kserve, JsonOutputsGiveTheSameDetectionsAsBinaryOnes) {
  auto d = create();
  ASSERT_TRUE(d.ok()) << d.error().message;
  const std::vector<std::string> q = {"dim cube", "bright ball"};
  const auto img = solid(640, 480, 255, 10, 128);
  auto binary = (*d)->detect(img, q);
  control({{"json_outputs", true}});
  auto as_json = (*d)->detect(img, q);
  ASSERT_TRUE(binary.ok() && as_json.ok());
  expect_same(*as_json, *binary);
}

TEST_F(Kserve, TheBearerTokenFromTheTokenFileIsSent) {
  auto d = create();
  ASSERT_TRUE(d.ok()) << d.error().message;
  ASSERT_TRUE((*d)->detect(solid(64, 48, 0, 0, 0), std::vector<std::string>{"red cube"}).ok());
  EXPECT_EQ(stats()["last_authorization"], std::string("Bearer ") + kToken);
}

TEST_F(Kserve, TheTokenMayComeFromTheEnvironment) {
  auto c = config();
  c.token_file.clear();
  c.token_env = "KSERVE_TEST_TOKEN";
  KserveOptions o;
  o.getenv = [](const char* name) -> const char* {
    return std::string_view(name) == "KSERVE_TEST_TOKEN" ? kToken : nullptr;
  };
  auto d = KserveDetector::create(c, o);
  ASSERT_TRUE(d.ok()) << d.error().message;
}

TEST_F(Kserve, AMissingTokenIsARejectedRequestThatSaysSo) {
  auto c = config();
  c.token_file.clear();
  c.token_env.clear();
  auto d = create(c);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(failure_of(d.error()), Failure::kRejected) << d.error().message;
  EXPECT_NE(d.error().message.find("bearer token was refused"), std::string::npos) << d.error().message;
}

TEST_F(Kserve, AnUnreadableTokenFileIsNamed) {
  auto c = config();
  c.token_file = "/nonexistent/token";
  auto d = create(c);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("kserve.token_file: cannot read \"/nonexistent/token\""), std::string::npos);
}

TEST_F(Kserve, NoServerIsServerDown) {
  auto c = config();
  c.url = "http://127.0.0.1:1";
  auto d = create(c);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(failure_of(d.error()), Failure::kServerDown) << d.error().message;
}

TEST_F(Kserve, AServerThatIsNotReadyIsServerDown) {
  control({{"health_ready", false}});
  auto d = create();
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(failure_of(d.error()), Failure::kServerDown) << d.error().message;
  EXPECT_NE(d.error().message.find("HTTP 503"), std::string::npos) << d.error().message;
}

TEST_F(Kserve, AModelThatIsNotReadyOrUnknownIsModelNotReady) {
  control({{"model_ready", false}});
  auto d = create();
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(failure_of(d.error()), Failure::kModelNotReady) << d.error().message;
  control({{"reset", true}});
  auto c = config();
  c.model = "no_such_model";
  d = create(c);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(failure_of(d.error()), Failure::kModelNotReady) << d.error().message;
  EXPECT_NE(d.error().message.find("no_such_model"), std::string::npos);
}

TEST_F(Kserve, MetadataOfAnotherShapeIsAWrongShapeAtCreate) {
  control({{"metadata_img_channels", 1}});
  auto d = create();
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(failure_of(d.error()), Failure::kWrongShape) << d.error().message;
  EXPECT_NE(d.error().message.find("input \"img\""), std::string::npos) << d.error().message;
}

TEST_F(Kserve, OutputsOfAnotherShapeAreAWrongShapeAtDetect) {
  auto d = create();
  ASSERT_TRUE(d.ok()) << d.error().message;
  control({{"wrong_output_shape", true}});
  auto r = (*d)->detect(solid(64, 48, 0, 0, 0), std::vector<std::string>{"red cube"});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(failure_of(r.error()), Failure::kWrongShape) << r.error().message;
}

TEST_F(Kserve, AReplyThatDoesNotParseIsAMalformedBody) {
  auto d = create();
  ASSERT_TRUE(d.ok()) << d.error().message;
  control({{"malformed", true}});
  auto r = (*d)->detect(solid(64, 48, 0, 0, 0), std::vector<std::string>{"red cube"});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(failure_of(r.error()), Failure::kMalformedBody) << r.error().message;
}

TEST_F(Kserve, ASlowReplyIsATimeout) {
  auto c = config();
  c.timeout_ms = 200;
  auto d = create(c);
  ASSERT_TRUE(d.ok()) << d.error().message;
  control({{"delay_ms", 1500}});
  auto r = (*d)->detect(solid(64, 48, 0, 0, 0), std::vector<std::string>{"red cube"});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(failure_of(r.error()), Failure::kTimeout) << r.error().message;
  EXPECT_EQ(r.error().code, ErrorCode::kTimeout);
}

TEST_F(Kserve, A503IsRetriedWithExponentialBackoff) {
  std::vector<std::chrono::milliseconds> waits;
  KserveOptions o;
  o.sleep_for = [&](std::chrono::milliseconds d) { waits.push_back(d); };
  auto c = config();
  c.backoff_initial_ms = 40;
  c.backoff_max_ms = 100;
  c.max_retries = 3;
  auto d = KserveDetector::create(c, o);
  ASSERT_TRUE(d.ok()) << d.error().message;
  control({{"fail_503", 3}});
  auto r = (*d)->detect(solid(64, 48, 0, 0, 0), std::vector<std::string>{"bright ball"});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->empty());
  EXPECT_EQ((*d)->last_timings().attempts, 4);
  EXPECT_EQ(waits, (std::vector<std::chrono::milliseconds>{std::chrono::milliseconds(40), std::chrono::milliseconds(80),
                                                           std::chrono::milliseconds(100)}));
}

TEST_F(Kserve, A503PastTheRetriesIsARejectedRequest) {
  KserveOptions o;
  o.sleep_for = [](std::chrono::milliseconds) {};
  auto c = config();
  c.max_retries = 1;
  auto d = KserveDetector::create(c, o);
  ASSERT_TRUE(d.ok()) << d.error().message;
  control({{"fail_503", 5}});
  auto r = (*d)->detect(solid(64, 48, 0, 0, 0), std::vector<std::string>{"bright ball"});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(failure_of(r.error()), Failure::kRejected) << r.error().message;
  EXPECT_NE(r.error().message.find("still 503"), std::string::npos) << r.error().message;
}

// Four robots, each with its own detector, all slowed down by the server: the process-wide
// limiter keeps the server's concurrency at max_in_flight.
TEST_F(Kserve, RequestsInFlightNeverExceedMaxInFlightAcrossDetectors) {
  auto c = config();
  c.max_in_flight = 2;
  std::vector<std::unique_ptr<KserveDetector>> dets;
  for (int i = 0; i < 4; ++i) {
    auto d = create(c);
    ASSERT_TRUE(d.ok()) << d.error().message;
    dets.push_back(std::move(d).value());
  }
  control({{"delay_ms", 150}});
  std::atomic<int> ok{0};
  std::vector<std::thread> robots;
  robots.reserve(dets.size());
  for (auto& d : dets) {
    robots.emplace_back([&ok, det = d.get()] {
      const auto img = solid(64, 48, 0, 0, 0);
      for (int k = 0; k < 2; ++k)
        if (det->detect(img, std::vector<std::string>{"bright ball"}).ok()) ++ok;
    });
  }
  for (auto& t : robots) t.join();
  EXPECT_EQ(ok.load(), 8);
  EXPECT_EQ(stats()["max_concurrent"].get<int>(), 2);
  EXPECT_LE(InFlightLimiter::process().peak(), 4);  // earlier tests ran with the default of 4
}

// https with the configured CA bundle; the same server without it is not trusted (server down).
TEST(KserveTls, HttpsWorksWithTheConfiguredCaFileAndAnUnknownCaIsRefused) {
  grasp::testing::TempDir dir;
  const auto cert = dir.path() / "cert.pem";
  const auto key = dir.path() / "key.pem";
  const auto made = grasp::testing::run_process(
      {"/usr/bin/openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", key.string(), "-out",
       cert.string(), "-days", "1", "-subj", "/CN=localhost", "-addext", "subjectAltName=DNS:localhost,IP:127.0.0.1"},
      dir.path() / "openssl.log", 60000);
  ASSERT_EQ(made.exit_code, 0) << made.output;
  const auto port_file = dir.path() / "port";
  grasp::testing::ChildProcess twin(
      {GRASP_SYSTEM_PYTHON, GRASP_KSERVE_TWIN, "--model-repository", (kTinyDir / "triton").string(), "--port-file",
       port_file.string(), "--tls-cert", cert.string(), "--tls-key", key.string()},
      dir.path() / "twin.log");
  ASSERT_TRUE(grasp::testing::wait_until([&] { return std::filesystem::exists(port_file); }, 60000)) << twin.log();
  int port = 0;
  std::ifstream(port_file) >> port;
  gp::KserveConfig c;
  c.url = "https://localhost:" + std::to_string(port);
  c.model = "tiny_gdino";
  c.vocab = kTinyDir / "vocab.txt";
  c.token = "over-tls";  // allowed: https
  c.ca_file = cert.string();
  auto d = KserveDetector::create(c);
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_TRUE((*d)->detect(solid(64, 48, 0, 0, 0), std::vector<std::string>{"bright ball"}).ok());
  c.ca_file = (dir.path() / "missing-ca.pem").string();
  auto untrusted = KserveDetector::create(c);
  ASSERT_FALSE(untrusted.ok());
  EXPECT_EQ(failure_of(untrusted.error()), Failure::kServerDown) << untrusted.error().message;
}

TEST(KserveLimiter, AcquireWaitsForAFreeSlotAndTimesOut) {
  InFlightLimiter l(1);
  ASSERT_TRUE(l.acquire(std::chrono::milliseconds(0)));
  EXPECT_FALSE(l.acquire(std::chrono::milliseconds(1)));
  l.set_capacity(2);
  EXPECT_TRUE(l.acquire(std::chrono::milliseconds(0)));
  EXPECT_EQ(l.in_flight(), 2);
  l.release();
  l.release();
  EXPECT_EQ(l.peak(), 2);
}

// The twin checks what the protocol asks of a client, so a client that breaks it fails here.
TEST_F(Kserve, TheTwinRefusesABodyWhoseHeaderLengthOrSizesAreWrong) {
  TransportConfig tc;
  tc.base_url = url_;
  tc.token = kToken;
  auto t = make_curl_transport(tc);
  const json header = {{"inputs",
                        {{{"name", "input_ids"},
                          {"datatype", "INT64"},
                          {"shape", {1, 16}},
                          {"parameters", {{"binary_data_size", 64}}}}}}};
  const std::string head = header.dump();
  auto r = t->post("/v2/models/tiny_gdino/infer", head + std::string(128, '\0'), head.size());
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(r->body.find("binary_data_size 64 but INT64 [1, 16] is 128 bytes"), std::string::npos) << r->body;
  r = t->post("/v2/models/tiny_gdino/infer", head + std::string(64, '\0'), head.size() + 5);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, 400);
}

}  // namespace
}  // namespace grasp::kserve
