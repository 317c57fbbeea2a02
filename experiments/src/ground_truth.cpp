#include "grasp/experiments/ground_truth.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <set>

namespace grasp::experiments {
namespace {

std::string normalize(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '&') {
      out += " and ";
    } else if (std::isalnum(c) != 0) {
      out += static_cast<char>(std::tolower(c));
    } else if (ch == '\'' || ch == '"') {
      // letter 'T' -> letter T: quotes vanish, they separate nothing.
    } else {
      out += ' ';
    }
  }
  std::string collapsed;
  bool space = true;
  for (char ch : out) {
    if (ch == ' ') {
      if (!space) collapsed += ' ';
      space = true;
    } else {
      collapsed += ch;
      space = false;
    }
  }
  while (!collapsed.empty() && collapsed.back() == ' ') collapsed.pop_back();
  return collapsed;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> words;
  std::string w;
  for (char ch : s) {
    if (ch == ' ') {
      if (!w.empty()) words.push_back(w);
      w.clear();
    } else {
      w += ch;
    }
  }
  if (!w.empty()) words.push_back(w);
  return words;
}

std::string singular(std::string w) {
  if (w.size() > 4 && w.ends_with("ies")) return w.substr(0, w.size() - 3) + "y";
  if (w == "scissors" || w == "glasses") return w;
  if (w.size() > 4 && (w.ends_with("ches") || w.ends_with("shes") || w.ends_with("xes") || w.ends_with("sses"))) {
    return w.substr(0, w.size() - 2);
  }
  if (w.size() > 3 && w.back() == 's' && !w.ends_with("ss")) return w.substr(0, w.size() - 1);
  return w;
}

constexpr std::array<std::string_view, 20> kFiller = {
    "the",   "a",     "an",   "all",   "every", "each", "any",  "objects", "object",   "things",
    "thing", "items", "item", "stuff", "and",   "of",   "ones", "one",     "coloured", "colored"};

bool is_filler(const std::string& w) { return std::find(kFiller.begin(), kFiller.end(), w) != kFiller.end(); }

std::set<std::string> object_words(const sim::ObjectSpec& spec) {
  std::set<std::string> words;
  auto add_phrase = [&](std::string_view phrase) {
    for (auto& w : split(normalize(phrase))) words.insert(singular(w));
  };
  add_phrase(spec.name);
  for (const auto& a : spec.aliases) add_phrase(a);
  for (const auto& c : spec.colours) add_phrase(c);
  for (const auto& m : spec.materials) add_phrase(m);
  add_phrase(spec.shape);
  add_phrase(spec.category);
  add_phrase(sim::to_string(spec.size));
  return words;
}

}  // namespace

std::vector<std::string> query_words(std::string_view query) {
  std::vector<std::string> out;
  for (auto& w : split(normalize(query))) {
    if (is_filler(w)) continue;
    out.push_back(singular(w));
  }
  return out;
}

bool object_matches(const sim::ObjectSpec& spec, std::string_view query) {
  const std::string q = normalize(query);
  if (q == normalize(spec.name)) return true;
  for (const auto& a : spec.aliases) {
    if (q == normalize(a)) return true;
  }
  const auto words = object_words(spec);
  for (const auto& w : query_words(query)) {
    if (words.count(w) == 0) return false;
  }
  return true;
}

bool object_matches_group(const sim::ObjectSpec& spec, std::string_view query,
                          const std::vector<std::string>& exclude) {
  if (!object_matches(spec, query)) return false;
  return std::none_of(exclude.begin(), exclude.end(), [&](const std::string& e) { return object_matches(spec, e); });
}

}  // namespace grasp::experiments
