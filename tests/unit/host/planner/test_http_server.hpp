#pragma once
// A scripted HTTP/1.1 server on 127.0.0.1 for the LLM client tests (Boost.Asio, blocking,
// one thread). It records every request and answers each with the next scripted reply;
// a kHang reply reads the request and then never answers (the client must time out).
// The destructor stops it, so every test ends by itself.

#include <atomic>
#include <boost/asio.hpp>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace grasp::testing {

struct RecordedRequest {
  std::string method;
  std::string target;
  std::vector<std::pair<std::string, std::string>> headers;  // names lowercased
  std::string body;
  [[nodiscard]] std::string header(const std::string& name) const {
    for (const auto& [k, v] : headers) {
      if (k == name) return v;
    }
    return {};
  }
};

struct ScriptedReply {
  enum class Kind { kRespond, kHang } kind = Kind::kRespond;
  int status = 200;
  std::vector<std::pair<std::string, std::string>> headers;
  std::string body;
};

class TestHttpServer {
 public:
  TestHttpServer() : acceptor_(io_, {boost::asio::ip::make_address("127.0.0.1"), 0}) {
    port_ = acceptor_.local_endpoint().port();
    thread_ = std::thread([this] { serve(); });
  }
  ~TestHttpServer() { stop(); }
  TestHttpServer(const TestHttpServer&) = delete;
  TestHttpServer& operator=(const TestHttpServer&) = delete;

  void script(ScriptedReply r) {
    std::lock_guard lock(mu_);
    script_.push_back(std::move(r));
  }
  [[nodiscard]] std::uint16_t port() const { return port_; }
  [[nodiscard]] std::string base_url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  [[nodiscard]] std::vector<RecordedRequest> requests() const {
    std::lock_guard lock(mu_);
    return requests_;
  }

  void stop() {
    if (stopping_.exchange(true)) return;
    // Wake the blocking accept() with a throwaway connection.
    try {
      boost::asio::io_context io;
      boost::asio::ip::tcp::socket s(io);
      s.connect({boost::asio::ip::make_address("127.0.0.1"), port_});
    } catch (...) {
    }
    if (thread_.joinable()) thread_.join();
  }

 private:
  void serve() {
    while (!stopping_) {
      boost::asio::ip::tcp::socket sock(io_);
      boost::system::error_code ec;
      acceptor_.accept(sock, ec);
      if (ec || stopping_) break;
      handle(sock);
    }
  }

  static std::string lower(std::string s) {
    for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  }

  void handle(boost::asio::ip::tcp::socket& sock) {
    boost::system::error_code ec;
    boost::asio::streambuf buf;
    boost::asio::read_until(sock, buf, "\r\n\r\n", ec);
    if (ec) return;
    std::string head(boost::asio::buffers_begin(buf.data()), boost::asio::buffers_end(buf.data()));
    const auto end = head.find("\r\n\r\n");
    std::string rest = head.substr(end + 4);
    head.resize(end);
    RecordedRequest req;
    std::size_t pos = head.find("\r\n");
    const std::string request_line = head.substr(0, pos);
    req.method = request_line.substr(0, request_line.find(' '));
    req.target = request_line.substr(req.method.size() + 1, request_line.rfind(' ') - req.method.size() - 1);
    std::size_t content_length = 0;
    while (pos != std::string::npos && pos < head.size()) {
      const std::size_t next = head.find("\r\n", pos + 2);
      const std::string line = head.substr(pos + 2, next == std::string::npos ? std::string::npos : next - pos - 2);
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        std::string key = lower(line.substr(0, colon));
        std::string value = line.substr(colon + 1);
        while (!value.empty() && value.front() == ' ') value.erase(0, 1);
        if (key == "content-length") content_length = std::stoul(value);
        req.headers.emplace_back(std::move(key), std::move(value));
      }
      pos = next;
    }
    if (rest.size() < content_length) {
      std::string more(content_length - rest.size(), '\0');
      boost::asio::read(sock, boost::asio::buffer(more), ec);
      rest += more;
    }
    req.body = rest.substr(0, content_length);
    ScriptedReply reply;
    {
      std::lock_guard lock(mu_);
      requests_.push_back(req);
      if (script_.empty()) {
        reply.status = 500;
        reply.body = "{\"error\":\"no scripted reply left\"}";
      } else {
        reply = script_.front();
        script_.erase(script_.begin());
      }
    }
    if (reply.kind == ScriptedReply::Kind::kHang) {
      // Never answer; return when the client gives up and closes (or on stop()).
      char c;
      sock.read_some(boost::asio::buffer(&c, 1), ec);
      return;
    }
    std::string out = "HTTP/1.1 " + std::to_string(reply.status) + " Scripted\r\n";
    out += "Content-Type: application/json\r\nConnection: close\r\n";
    for (const auto& [k, v] : reply.headers) out.append(k).append(": ").append(v).append("\r\n");
    out += "Content-Length: " + std::to_string(reply.body.size()) + "\r\n\r\n" + reply.body;
    boost::asio::write(sock, boost::asio::buffer(out), ec);
    sock.shutdown(boost::asio::ip::tcp::socket::shutdown_both, ec);
  }

  boost::asio::io_context io_;
  boost::asio::ip::tcp::acceptor acceptor_;
  std::uint16_t port_ = 0;
  std::atomic<bool> stopping_{false};
  mutable std::mutex mu_;
  std::vector<ScriptedReply> script_;
  std::vector<RecordedRequest> requests_;
  std::thread thread_;
};

// A loopback port nobody listens on (bound, then released).
inline std::uint16_t unused_port() {
  boost::asio::io_context io;
  boost::asio::ip::tcp::acceptor a(io, {boost::asio::ip::make_address("127.0.0.1"), 0});
  const auto p = a.local_endpoint().port();
  a.close();
  return p;
}

}  // namespace grasp::testing
