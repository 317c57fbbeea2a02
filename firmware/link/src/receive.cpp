// Client::Impl: the read loop and the dispatch of what the host sends into the RT loop's
// mailboxes (detections per camera, tasks). All on the link thread.
#include <spdlog/spdlog.h>

#include <string>
#include <variant>

#include "client_impl.hpp"

namespace grasp::link {
namespace asio = boost::asio;

void Client::Impl::read() {
  const std::uint64_t g = gen;
  socket.async_read_some(asio::buffer(rx_buf), [this, g](boost::system::error_code ec, std::size_t n) {
    if (g != gen) return;
    if (ec) return drop(ec == asio::error::eof ? std::string("host closed the connection") : "read: " + ec.message());
    st.add(&ClientStats::bytes_received, n);
    std::size_t off = 0;
    while (off < n) {
      off += decoder.feed(rx_buf.data() + off, n - off);
      if (!drain(g)) return;
    }
    read();
  });
}

bool Client::Impl::drain(std::uint64_t g) {
  while (auto r = decoder.next()) {
    if (!r->ok()) {
      st.add(&ClientStats::decode_errors);
      spdlog::warn("link: bad data from host: {}", r->error().describe());
      on_bad_input("too many bad frames from the host");
      if (g != gen) return false;
      continue;
    }
    handle(r->value());
    if (g != gen) return false;
  }
  return true;
}

// A frame or message that failed: fatal during the handshake, else after too many.
void Client::Impl::on_bad_input(const std::string& what) {
  if (state == State::kHandshake || ++errors_this_connection >= cfg.max_errors_per_connection) drop(what);
}

void Client::Impl::handle(const proto::RawMessage& raw) {
  auto parsed = proto::parse_message(raw);
  if (!parsed) {
    st.add(&ClientStats::decode_errors);
    spdlog::warn("link: bad {} from host: {}", proto::to_string(raw.header.type), parsed.error().describe());
    return on_bad_input("too many bad messages from the host");
  }
  if (state == State::kHandshake) return on_handshake_message(*parsed, raw.header.type);
  dispatch(*parsed, raw.header.type);
}

void Client::Impl::dispatch(proto::Message& m, proto::MessageType type) {
  const std::int64_t t = now();
  watchdog.on_receive(t);
  last_rx_us.store(t, std::memory_order_relaxed);
  if (auto* det = std::get_if<proto::DetectionsMsg>(&m)) {
    st.add(&ClientStats::detections_received);
    auto& box = det_boxes[detail::cam_index(det->camera)];
    DetectionUpdate& u = box.back();
    u.capture_us = tx.capture_of(det->frame_sequence);
    u.received_us = t;
    u.msg = std::move(*det);
    if (hooks.on_detections) hooks.on_detections(u);
    box.publish();
  } else if (auto* task = std::get_if<proto::TaskMsg>(&m)) {
    st.add(&ClientStats::tasks_received);
    spdlog::info("link: task {} received ({} groups): \"{}\"", task->task_id, task->goal.groups.size(),
                 task->goal.instruction);
    TaskUpdate& u = task_box.back();
    u.generation = ++task_generation;
    u.task = std::move(*task);
    if (hooks.on_task) hooks.on_task(u);
    task_box.publish();
  } else if (std::holds_alternative<proto::HeartbeatMsg>(m)) {
    st.add(&ClientStats::heartbeats_received);
  } else if (auto* err = std::get_if<proto::ErrorMsg>(&m)) {
    st.add(&ClientStats::errors_received);
    spdlog::warn("link: host reported {}: {}", to_string(err->code), err->message);
  } else {
    st.add(&ClientStats::decode_errors);
    spdlog::warn("link: unexpected {} from host", proto::to_string(type));
  }
}

}  // namespace grasp::link
