#pragma once
// Admission control for connections still in the handshake (pure: ids, addresses and times in,
// decisions out; the server closes what it is told to).
//
// A connection is *pending* from its accept until its session is up or it is closed. Pending
// connections are capped apart from sessions (a flood of them never uses up link.max_sessions)
// in total (max_pending) and per source address (max_pending_per_address). While it has not yet
// presented a Hello signed with a known key, a pending connection is *unverified* and may be
// evicted; once its Hello verified it is only bounded by the handshake deadline.
//
// The rule when a new connection arrives and a cap is reached: evict the OLDEST unverified
// pending connection (of the new connection's own address when that address is at its cap;
// otherwise of the address holding the most unverified pending connections), and admit the new
// one. Why evict instead of refusing the newest: with refuse-newest, a peer without the key that
// keeps the slots full (re-opening each one as it times out) refuses every robot for as long as
// it likes. With evict-oldest, no slot can be held: a new connection always gets in, and a robot
// sends its Hello at once, so it is exposed only until that Hello has been read (about one round
// trip), after which it is verified and no unverified peer can touch it. A flood from one address
// evicts only its own connections (its own per-address cap, and it holds the most). Only when every
// pending connection is verified (real key holders) is the newest one refused.

#include <cstddef>
#include <cstdint>
#include <list>
#include <map>
#include <string>
#include <vector>

#include "grasp/proto/result.hpp"

namespace grasp::session {

struct AdmissionConfig {
  std::size_t max_pending = 32;
  std::size_t max_pending_per_address = 4;
};

// "link.max_pending: must be in [1, 4096], got 0"; per address <= max_pending.
Status validate(const AdmissionConfig& cfg);

class Admission {
 public:
  struct Decision {
    bool admit = true;
    std::vector<std::uint64_t> evict;  // pending connections to close now (oldest first)
  };

  explicit Admission(const AdmissionConfig& cfg) : cfg_(cfg) {}

  // A new connection `id` from `address` (no port). When admitted it is pending and unverified.
  Decision on_connect(std::uint64_t id, const std::string& address);
  // Its Hello verified under a known key: it can no longer be evicted.
  void on_verified(std::uint64_t id);
  // Up or closed: no longer pending. Unknown ids are ignored.
  void on_done(std::uint64_t id);

  [[nodiscard]] std::size_t pending() const noexcept { return order_.size(); }
  [[nodiscard]] std::size_t unverified() const noexcept;
  [[nodiscard]] std::size_t pending_from(const std::string& address) const;
  [[nodiscard]] const AdmissionConfig& config() const noexcept { return cfg_; }

 private:
  struct Entry {
    std::uint64_t id;
    std::string address;
    bool verified = false;
  };
  using List = std::list<Entry>;
  List::iterator oldest_unverified(const std::string* address);
  List::iterator oldest_unverified_of_busiest();
  void erase(List::iterator it);

  AdmissionConfig cfg_;
  List order_;  // oldest first
  std::map<std::uint64_t, List::iterator> by_id_;
  std::map<std::string, std::size_t> unverified_by_address_;
  std::map<std::string, std::size_t> pending_by_address_;
};

}  // namespace grasp::session
