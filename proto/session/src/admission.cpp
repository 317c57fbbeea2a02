#include "grasp/session/admission.hpp"

#include <algorithm>
#include <string>

namespace grasp::session {

Status validate(const AdmissionConfig& cfg) {
  if (cfg.max_pending < 1 || cfg.max_pending > 4096) {
    return make_error(ErrorCode::kInvalidArgument,
                      "link.max_pending: must be in [1, 4096], got " + std::to_string(cfg.max_pending));
  }
  if (cfg.max_pending_per_address < 1 || cfg.max_pending_per_address > cfg.max_pending) {
    return make_error(ErrorCode::kInvalidArgument, "link.max_pending_per_address: must be in [1, " +
                                                       std::to_string(cfg.max_pending) + "], got " +
                                                       std::to_string(cfg.max_pending_per_address));
  }
  return {};
}

Admission::Decision Admission::on_connect(std::uint64_t id, const std::string& address) {
  Decision d;
  if (by_id_.count(id) != 0) return d;
  const auto it = pending_by_address_.find(address);
  if (it != pending_by_address_.end() && it->second >= cfg_.max_pending_per_address) {
    auto victim = oldest_unverified(&address);
    if (victim == order_.end()) {
      d.admit = false;  // every pending connection of this address holds a verified Hello
      return d;
    }
    d.evict.push_back(victim->id);
    erase(victim);
  }
  if (order_.size() >= cfg_.max_pending) {
    auto victim = oldest_unverified_of_busiest();
    if (victim == order_.end()) {
      d.admit = false;
      return d;
    }
    d.evict.push_back(victim->id);
    erase(victim);
  }
  order_.push_back(Entry{id, address, false});
  by_id_[id] = std::prev(order_.end());
  ++unverified_by_address_[address];
  ++pending_by_address_[address];
  return d;
}

void Admission::on_verified(std::uint64_t id) {
  auto it = by_id_.find(id);
  if (it == by_id_.end() || it->second->verified) return;
  it->second->verified = true;
  auto u = unverified_by_address_.find(it->second->address);
  if (--u->second == 0) unverified_by_address_.erase(u);
}

void Admission::on_done(std::uint64_t id) {
  auto it = by_id_.find(id);
  if (it != by_id_.end()) erase(it->second);
}

std::size_t Admission::unverified() const noexcept {
  std::size_t n = 0;
  for (const auto& [address, count] : unverified_by_address_) n += count;
  return n;
}

std::size_t Admission::pending_from(const std::string& address) const {
  auto it = pending_by_address_.find(address);
  return it == pending_by_address_.end() ? 0 : it->second;
}

Admission::List::iterator Admission::oldest_unverified(const std::string* address) {
  for (auto it = order_.begin(); it != order_.end(); ++it) {
    if (!it->verified && (address == nullptr || it->address == *address)) return it;
  }
  return order_.end();
}

// The busiest address (most unverified pending; ties: the one whose oldest is oldest).
Admission::List::iterator Admission::oldest_unverified_of_busiest() {
  std::size_t most = 0;
  for (const auto& [address, count] : unverified_by_address_) most = std::max(most, count);
  if (most == 0) return order_.end();
  for (auto it = order_.begin(); it != order_.end(); ++it) {
    if (it->verified) continue;
    auto u = unverified_by_address_.find(it->address);
    if (u != unverified_by_address_.end() && u->second == most) return it;
  }
  return order_.end();
}

void Admission::erase(List::iterator it) {
  if (!it->verified) {
    auto u = unverified_by_address_.find(it->address);
    if (u != unverified_by_address_.end() && --u->second == 0) unverified_by_address_.erase(u);
  }
  auto p = pending_by_address_.find(it->address);
  if (p != pending_by_address_.end() && --p->second == 0) pending_by_address_.erase(p);
  by_id_.erase(it->id);
  order_.erase(it);
}

}  // namespace grasp::session
