// The tokenizer: word -> kind and canonical form, unknown words as open object words.
#include "lexicon.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <string_view>
#include <unordered_map>

namespace grasp::planner::lex {
namespace {

// Kinds whose words take plurals ("cups", "shelves", "ones", "others").
bool pluralizable(Kind k) {
  switch (k) {
    case Kind::kCategory:
    case Kind::kGeneric:
    case Kind::kOnes:
    case Kind::kShelf:
    case Kind::kUnit:
    case Kind::kOther:
    case Kind::kSide:
    case Kind::kCorner:
    case Kind::kHalf:
      return true;
    default:
      return false;
  }
}

using Map = std::unordered_map<std::string, Entry>;

const Map& base_map() {
  static const Map m = [] {
    Map out;
    for (const auto& w : word_table()) out.emplace(w.word, w.entry);
    out["knives"] = Entry{Kind::kCategory, "knife", 0};
    out["shelves"] = Entry{Kind::kShelf, "shelf", 0};
    return out;
  }();
  return m;
}

bool lookup(const std::string& w, const std::vector<std::string>& extra, Token& t) {
  const Map& m = base_map();
  auto found = [&](const std::string& key, bool plural) {
    auto it = m.find(key);
    if (it != m.end() && (!plural || pluralizable(it->second.kind))) {
      t.kind = it->second.kind;
      t.canon = it->second.canon ? it->second.canon : key;
      t.value = it->second.value;
      t.plural = plural || key == "shelves" || key == "halves";
      return true;
    }
    if (std::find(extra.begin(), extra.end(), key) != extra.end()) {
      t.kind = Kind::kCategory;
      t.canon = key;
      t.plural = plural;
      return true;
    }
    return false;
  };
  if (found(w, false)) {
    if (w == "knives") t.plural = true;
    return true;
  }
  const auto n = w.size();
  if (n > 3 && w.compare(n - 3, 3, "ies") == 0 && found(w.substr(0, n - 3) + "y", true)) return true;
  if (n > 3 && w.compare(n - 3, 3, "ves") == 0 && found(w.substr(0, n - 3) + "f", true)) return true;
  if (n > 2 && w.compare(n - 2, 2, "es") == 0 && found(w.substr(0, n - 2), true)) return true;
  if (n > 1 && w.back() == 's' && found(w.substr(0, n - 1), true)) return true;
  // Numerals: "2", "2nd", "3rd".
  if (n >= 1 && std::isdigit(static_cast<unsigned char>(w[0]))) {
    std::size_t digits = 0;
    int v = 0;
    while (digits < n && digits < 3 && std::isdigit(static_cast<unsigned char>(w[digits]))) {
      v = v * 10 + (w[digits] - '0');
      ++digits;
    }
    const std::string suffix = w.substr(digits);
    if (suffix.empty()) {
      t.kind = Kind::kNumber;
      t.value = v;
      t.canon = w;
      return true;
    }
    if (suffix == "st" || suffix == "nd" || suffix == "rd" || suffix == "th") {
      t.kind = Kind::kOrdinal;
      t.value = v;
      t.canon = w;
      return true;
    }
  }
  return false;
}

bool ends_with(const std::string& w, std::string_view end) {
  return w.size() > end.size() && w.compare(w.size() - end.size(), end.size(), end) == 0;
}

// Letters, acronyms and model names keep their capitals in the query ("letter T", "USB cable",
// "CDs");
// a capitalized first word of a sentence does not.
bool all_capitals(const std::string& w) {
  bool letter = false;
  const std::size_t n = w.size() > 2 && w.back() == 's' ? w.size() - 1 : w.size();  // "CDs", "LEDs"
  for (char ch : std::string_view(w).substr(0, n)) {
    const auto c = static_cast<unsigned char>(ch);
    if (std::islower(c)) return false;
    letter = letter || std::isupper(c);
  }
  return letter;
}

// An unknown word: an open object word, or a descriptor when it ends like an adjective
// ("striped", "colourless"; "squeaky" is not caught and stays a noun). Endings that many
// nouns share ("-ive": drive, "-able": vegetable, "-ish": radish) are left out.
void open_word(const std::string& w, Token& t) {
  static constexpr std::array<std::string_view, 4> kAdjectiveEndings = {"ed", "ful", "less", "ous"};
  t.kind = Kind::kOpen;
  for (auto end : kAdjectiveEndings) {
    if (w.size() > end.size() + 2 && ends_with(w, end)) t.kind = Kind::kDescriptor;
  }
  t.plural = t.kind == Kind::kOpen && looks_plural(w);
  t.canon = t.kind == Kind::kOpen ? singular(w) : w;
}

}  // namespace

bool looks_plural(const std::string& w) {
  if (w.size() < 3 || w.back() != 's') return false;
  return !(ends_with(w, "ss") || ends_with(w, "us") || ends_with(w, "is"));
}

std::string singular(const std::string& w) {
  if (!looks_plural(w)) return w;
  if (ends_with(w, "ies") && w.size() > 4) return w.substr(0, w.size() - 3) + "y";
  for (std::string_view end : {"ches", "shes", "xes", "zes", "sses"}) {
    if (ends_with(w, end)) return w.substr(0, w.size() - 2);
  }
  return w.substr(0, w.size() - 1);
}

namespace {

// "wind-up robots", "walkie-talkies", "T-shirt": a hyphenated compound with a word the lexicon
// does not know is one object word; one of known words ("bottom-left", "non-metal",
// "lime-green") stays its words.
void join_hyphenated(std::vector<Token>& tokens, const std::vector<bool>& after_hyphen) {
  std::vector<Token> out;
  for (std::size_t a = 0; a < tokens.size();) {
    std::size_t b = a + 1;
    while (b < tokens.size() && after_hyphen[b]) ++b;
    const bool unknown =
        std::any_of(tokens.begin() + static_cast<std::ptrdiff_t>(a), tokens.begin() + static_cast<std::ptrdiff_t>(b),
                    [](const Token& t) { return t.kind == Kind::kOpen || t.kind == Kind::kDescriptor; });
    if (b - a < 2 || !unknown) {
      for (; a < b; ++a) out.push_back(std::move(tokens[a]));
      continue;
    }
    Token joined;
    joined.kind = Kind::kOpen;
    for (std::size_t k = a; k < b; ++k) {
      const bool last = k + 1 == b;
      if (k > a) {
        joined.text += ' ';
        joined.surface += ' ';
        joined.canon += ' ';
      }
      joined.text += tokens[k].text;
      joined.surface += tokens[k].surface;
      joined.canon += last ? singular(tokens[k].text) : tokens[k].text;
      if (last) joined.plural = looks_plural(tokens[k].text);
    }
    out.push_back(std::move(joined));
    a = b;
  }
  tokens = std::move(out);
}

}  // namespace

std::vector<Token> tokenize(std::string_view text, const std::vector<std::string>& extra) {
  std::vector<Token> out;
  std::vector<bool> after_hyphen;  // per token: joined to the previous one by a hyphen
  std::string word;
  std::string as_typed;
  bool hyphen = false;  // the last character was a hyphen right after a word
  auto flush = [&] {
    if (word.empty()) return;
    if (word.size() > 2 && word.compare(word.size() - 2, 2, "'s") == 0) {
      word.resize(word.size() - 2);
      as_typed.resize(as_typed.size() - 2);
    }
    std::erase(word, '\'');
    std::erase(as_typed, '\'');
    if (!word.empty()) {
      Token t;
      t.text = word;
      if (!lookup(word, extra, t)) open_word(word, t);
      t.surface = all_capitals(as_typed) ? as_typed : word;
      out.push_back(std::move(t));
      after_hyphen.push_back(hyphen);
    }
    word.clear();
    as_typed.clear();
  };
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) || ch == '\'') {
      word.push_back(static_cast<char>(std::tolower(c)));
      as_typed.push_back(ch);
      continue;
    }
    const bool word_before = !word.empty();
    flush();
    hyphen = ch == '-' && word_before;
    if (ch == '&') {
      out.push_back(Token{"and", "and", Kind::kAnd, "and", 0, false});
      after_hyphen.push_back(false);
      continue;
    }
    Kind punct;
    switch (ch) {
      case ',':
        punct = Kind::kComma;
        break;
      case ';':
      case '.':
      case '!':
      case '?':
        punct = Kind::kStop;
        break;
      case ':':
        punct = Kind::kColon;
        break;
      default:
        continue;  // whitespace, hyphens, slashes, quotes, brackets separate words
    }
    hyphen = false;
    out.push_back(Token{std::string(1, ch), std::string(1, ch), punct, std::string(1, ch), 0, false});
    after_hyphen.push_back(false);
  }
  flush();
  join_hyphenated(out, after_hyphen);
  return out;
}

std::vector<std::string> words_of(Kind kind) {
  std::vector<std::string> out;
  for (const auto& w : word_table()) {
    if (w.entry.kind != kind) continue;
    std::string canon = w.entry.canon ? w.entry.canon : w.word;
    if (std::find(out.begin(), out.end(), canon) == out.end()) out.push_back(canon);
  }
  return out;
}

}  // namespace grasp::planner::lex
