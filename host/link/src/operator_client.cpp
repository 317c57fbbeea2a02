#include "grasp/host_link/operator_client.hpp"

#include <array>
#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include <boost/asio.hpp>

#include "grasp/session/codecs.hpp"
#include "grasp/session/initiator.hpp"

namespace grasp::host_link {
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

constexpr std::uint8_t kOperatorLinkId = 2;

// One blocking conversation with a deadline: every step is an async operation run on a private
// io_context until it completes or the deadline passes (then the socket is closed).
class Conversation {
 public:
  // `deadline`: of the whole conversation. `codecs`: the PSK ones (handshake_codecs).
  Conversation(std::chrono::steady_clock::time_point deadline, session::Codecs codecs)
      : deadline_(deadline), encoder_(std::move(codecs.encoder)), decoder_(std::move(codecs.decoder)) {}

  Status connect(const std::string& host, std::uint16_t port) {
    boost::system::error_code ec;
    auto endpoints = resolver_.resolve(host, std::to_string(port), ec);
    if (ec) return make_error(ErrorCode::kIo, "resolve " + host + ": " + ec.message());
    bool done = false;
    asio::async_connect(socket_, endpoints, [&](boost::system::error_code e, const tcp::endpoint&) {
      ec = e;
      done = true;
    });
    if (!wait(done)) return timeout("connect to " + host + ":" + std::to_string(port));
    if (ec) return make_error(ErrorCode::kIo, "connect to " + host + ":" + std::to_string(port) + ": " + ec.message());
    return {};
  }

  Status send(const proto::Message& m) {
    auto bytes = proto::encode_message(encoder_, m);
    bool done = false;
    boost::system::error_code ec;
    asio::async_write(socket_, asio::buffer(bytes), [&](boost::system::error_code e, std::size_t) {
      ec = e;
      done = true;
    });
    if (!wait(done)) return timeout("send");
    if (ec) return make_error(ErrorCode::kIo, "send: " + ec.message());
    return {};
  }

  // The next message other than a Heartbeat.
  Result<proto::Message> receive() {
    for (;;) {
      while (auto r = decoder_.next()) {
        if (!r->ok()) return r->error();
        auto m = proto::parse_message(r->value());
        if (!m) return m.error();
        if (!std::holds_alternative<proto::HeartbeatMsg>(*m)) return m;
      }
      bool done = false;
      boost::system::error_code ec;
      std::size_t n = 0;
      socket_.async_read_some(asio::buffer(buf_), [&](boost::system::error_code e, std::size_t k) {
        ec = e;
        n = k;
        done = true;
      });
      if (!wait(done)) return timeout("waiting for the server");
      if (ec)
        return make_error(ErrorCode::kIo, ec == asio::error::eof ? "the server closed the connection" : ec.message());
      decoder_.feed(buf_.data(), n);
    }
  }

  // After the handshake: false when the server sent more than its HelloAck before our key
  // confirmation (nothing may be buffered under the old key).
  bool rekey(session::Codecs codecs) {
    if (decoder_.buffered() != 0) return false;
    encoder_ = std::move(codecs.encoder);
    decoder_ = std::move(codecs.decoder);
    return true;
  }

 private:
  bool wait(bool& done) {
    io_.restart();  // the previous step ran the context out of work, which stops it
    while (!done) {
      if (io_.run_one_until(deadline_) == 0 && !done) {
        boost::system::error_code ignore;
        socket_.close(ignore);
        io_.restart();
        io_.run();  // let the aborted handler run: it references this frame's locals
        return false;
      }
    }
    return true;
  }
  static Error timeout(const std::string& what) { return make_error(ErrorCode::kTimeout, what + ": timed out"); }

  asio::io_context io_;
  tcp::resolver resolver_{io_};
  tcp::socket socket_{io_};
  std::chrono::steady_clock::time_point deadline_;
  proto::Encoder encoder_;
  proto::Decoder decoder_;
  std::array<std::uint8_t, std::size_t{64} * 1024> buf_{};
};

}  // namespace

Status send_operator_task(const OperatorOptions& o, const proto::TaskMsg& task, proto::TagAlgorithm* negotiated) {
  if (o.robot.empty()) return make_error(ErrorCode::kInvalidArgument, "--robot: must name the robot");
  std::vector<std::string> caps = {std::string(session::kCapabilityOperator)};
  if (o.offer_poly1305) caps.emplace_back(session::kCapabilityTagPoly1305);
  session::Initiator initiator(
      session::InitiatorConfig{proto::Role::kHost, o.robot, std::move(caps), o.psk, o.timeout_ms});
  auto codecs = session::handshake_codecs(kOperatorLinkId, o.psk, proto::kDefaultMaxPayload);
  if (!codecs) return codecs.error();
  // The initiator's deadline bounds the whole conversation (connect, handshake and the answer);
  // its times count from `start`.
  const auto start = std::chrono::steady_clock::now();
  const proto::Hello hello = initiator.begin(/*now_us=*/0);
  Conversation c(start + std::chrono::microseconds(initiator.deadline_us()), std::move(*codecs));
  if (auto s = c.connect(o.host, o.port); !s) return s;
  if (auto s = c.send(hello); !s) return s;
  auto reply = c.receive();
  if (!reply) return make_error(reply.error().code, "handshake: " + reply.error().message);
  auto est = initiator.on_message(*reply);
  if (!est) return est.error();
  auto session_codecs = session::session_codecs(kOperatorLinkId, est->keys, proto::kDefaultMaxPayload);
  if (!session_codecs) return session_codecs.error();
  if (!c.rekey(std::move(*session_codecs))) {
    return make_error(ErrorCode::kInvalidArgument, "handshake: server sent data before the session key was confirmed");
  }
  if (negotiated != nullptr) *negotiated = est->keys.tag;
  if (auto s = c.send(session::Initiator::confirmation(0)); !s) return s;
  if (auto s = c.send(task); !s) return s;
  auto answer = c.receive();
  if (!answer) return answer.error();
  auto* err = std::get_if<proto::ErrorMsg>(&*answer);
  if (!err) return make_error(ErrorCode::kInvalidArgument, "expected the server's answer to the task");
  if (err->code != ErrorCode::kOk) return make_error(err->code, err->message);
  return {};
}

}  // namespace grasp::host_link
