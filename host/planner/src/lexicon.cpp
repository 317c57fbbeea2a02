#include "lexicon.hpp"

#include <algorithm>
#include <cctype>
#include <unordered_map>

namespace grasp::planner::lex {
namespace {

struct Entry {
  Kind kind;
  const char* canon;  // nullptr: the word itself
  int value;
};

struct Word {
  const char* word;
  Entry entry;
};

// clang-format off
constexpr Word kWords[] = {
  // colours
  {"red", {Kind::kColour, nullptr, 0}}, {"blue", {Kind::kColour, nullptr, 0}},
  {"green", {Kind::kColour, nullptr, 0}}, {"yellow", {Kind::kColour, nullptr, 0}},
  {"orange", {Kind::kColour, nullptr, 0}}, {"purple", {Kind::kColour, nullptr, 0}},
  {"violet", {Kind::kColour, "purple", 0}}, {"pink", {Kind::kColour, nullptr, 0}},
  {"black", {Kind::kColour, nullptr, 0}}, {"white", {Kind::kColour, nullptr, 0}},
  {"grey", {Kind::kColour, nullptr, 0}}, {"gray", {Kind::kColour, "grey", 0}},
  {"brown", {Kind::kColour, nullptr, 0}}, {"beige", {Kind::kColour, nullptr, 0}},
  {"silver", {Kind::kColour, nullptr, 0}}, {"gold", {Kind::kColour, nullptr, 0}},
  {"golden", {Kind::kColour, "gold", 0}}, {"cyan", {Kind::kColour, nullptr, 0}},
  {"teal", {Kind::kColour, nullptr, 0}}, {"navy", {Kind::kColour, nullptr, 0}},
  {"maroon", {Kind::kColour, nullptr, 0}}, {"transparent", {Kind::kColour, nullptr, 0}},
  {"clear", {Kind::kColour, "transparent", 0}},
  {"dark", {Kind::kTone, nullptr, 0}}, {"light", {Kind::kTone, nullptr, 0}},
  {"bright", {Kind::kTone, nullptr, 0}}, {"pale", {Kind::kTone, nullptr, 0}},
  {"coloured", {Kind::kColoured, nullptr, 0}}, {"colored", {Kind::kColoured, nullptr, 0}},
  // materials
  {"metal", {Kind::kMaterial, nullptr, 0}}, {"metallic", {Kind::kMaterial, "metal", 0}},
  {"steel", {Kind::kMaterial, nullptr, 0}}, {"iron", {Kind::kMaterial, nullptr, 0}},
  {"aluminium", {Kind::kMaterial, nullptr, 0}}, {"aluminum", {Kind::kMaterial, "aluminium", 0}},
  {"plastic", {Kind::kMaterial, nullptr, 0}}, {"wood", {Kind::kMaterial, nullptr, 0}},
  {"wooden", {Kind::kMaterial, "wood", 0}}, {"glass", {Kind::kMaterial, nullptr, 0}},
  {"paper", {Kind::kMaterial, nullptr, 0}}, {"cardboard", {Kind::kMaterial, nullptr, 0}},
  {"fabric", {Kind::kMaterial, nullptr, 0}}, {"cloth", {Kind::kMaterial, "fabric", 0}},
  {"ceramic", {Kind::kMaterial, nullptr, 0}}, {"porcelain", {Kind::kMaterial, "ceramic", 0}},
  {"rubber", {Kind::kMaterial, nullptr, 0}}, {"foam", {Kind::kMaterial, nullptr, 0}},
  {"silicone", {Kind::kMaterial, nullptr, 0}}, {"leather", {Kind::kMaterial, nullptr, 0}},
  {"stone", {Kind::kMaterial, nullptr, 0}}, {"cork", {Kind::kMaterial, nullptr, 0}},
  // shapes
  {"round", {Kind::kShape, nullptr, 0}}, {"circular", {Kind::kShape, "round", 0}},
  {"square", {Kind::kShape, nullptr, 0}}, {"rectangular", {Kind::kShape, nullptr, 0}},
  {"cylindrical", {Kind::kShape, nullptr, 0}}, {"spherical", {Kind::kShape, nullptr, 0}},
  {"flat", {Kind::kShape, nullptr, 0}}, {"long", {Kind::kShape, nullptr, 0}},
  {"triangular", {Kind::kShape, nullptr, 0}}, {"oval", {Kind::kShape, nullptr, 0}},
  {"cubic", {Kind::kShape, nullptr, 0}}, {"curved", {Kind::kShape, nullptr, 0}},
  {"hollow", {Kind::kShape, nullptr, 0}}, {"thin", {Kind::kShape, nullptr, 0}},
  // sizes
  {"small", {Kind::kSize, nullptr, 0}}, {"large", {Kind::kSize, nullptr, 0}},
  {"big", {Kind::kSize, "large", 0}}, {"tiny", {Kind::kSize, "small", 0}},
  {"little", {Kind::kSize, "small", 0}}, {"medium", {Kind::kSize, nullptr, 0}},
  {"huge", {Kind::kSize, "large", 0}}, {"tall", {Kind::kSize, nullptr, 0}},
  {"short", {Kind::kSize, nullptr, 0}}, {"mini", {Kind::kSize, "small", 0}},
  {"giant", {Kind::kSize, "large", 0}}, {"sized", {Kind::kSized, nullptr, 0}},
  // categories (singular; plurals are derived)
  {"cup", {Kind::kCategory, nullptr, 0}}, {"mug", {Kind::kCategory, nullptr, 0}},
  {"bottle", {Kind::kCategory, nullptr, 0}}, {"can", {Kind::kCategory, nullptr, 0}},
  {"tin", {Kind::kCategory, nullptr, 0}}, {"jar", {Kind::kCategory, nullptr, 0}},
  {"box", {Kind::kCategory, nullptr, 0}}, {"block", {Kind::kCategory, nullptr, 0}},
  {"cube", {Kind::kCategory, nullptr, 0}}, {"ball", {Kind::kCategory, nullptr, 0}},
  {"bowl", {Kind::kCategory, nullptr, 0}}, {"plate", {Kind::kCategory, nullptr, 0}},
  {"dish", {Kind::kCategory, nullptr, 0}}, {"tray", {Kind::kCategory, nullptr, 0}},
  {"toy", {Kind::kCategory, nullptr, 0}}, {"tool", {Kind::kCategory, nullptr, 0}},
  {"fruit", {Kind::kCategory, nullptr, 0}}, {"apple", {Kind::kCategory, nullptr, 0}},
  {"banana", {Kind::kCategory, nullptr, 0}}, {"lemon", {Kind::kCategory, nullptr, 0}},
  {"book", {Kind::kCategory, nullptr, 0}}, {"pen", {Kind::kCategory, nullptr, 0}},
  {"pencil", {Kind::kCategory, nullptr, 0}}, {"marker", {Kind::kCategory, nullptr, 0}},
  {"crayon", {Kind::kCategory, nullptr, 0}}, {"eraser", {Kind::kCategory, nullptr, 0}},
  {"spoon", {Kind::kCategory, nullptr, 0}}, {"fork", {Kind::kCategory, nullptr, 0}},
  {"knife", {Kind::kCategory, nullptr, 0}}, {"utensil", {Kind::kCategory, nullptr, 0}},
  {"screwdriver", {Kind::kCategory, nullptr, 0}}, {"wrench", {Kind::kCategory, nullptr, 0}},
  {"hammer", {Kind::kCategory, nullptr, 0}}, {"screw", {Kind::kCategory, nullptr, 0}},
  {"bolt", {Kind::kCategory, nullptr, 0}}, {"nut", {Kind::kCategory, nullptr, 0}},
  {"container", {Kind::kCategory, nullptr, 0}}, {"lid", {Kind::kCategory, nullptr, 0}},
  {"cap", {Kind::kCategory, nullptr, 0}}, {"bag", {Kind::kCategory, nullptr, 0}},
  {"sponge", {Kind::kCategory, nullptr, 0}}, {"brick", {Kind::kCategory, nullptr, 0}},
  {"car", {Kind::kCategory, nullptr, 0}}, {"doll", {Kind::kCategory, nullptr, 0}},
  {"figure", {Kind::kCategory, nullptr, 0}}, {"animal", {Kind::kCategory, nullptr, 0}},
  {"duck", {Kind::kCategory, nullptr, 0}}, {"dinosaur", {Kind::kCategory, nullptr, 0}},
  {"battery", {Kind::kCategory, nullptr, 0}}, {"cable", {Kind::kCategory, nullptr, 0}},
  {"phone", {Kind::kCategory, nullptr, 0}}, {"remote", {Kind::kCategory, nullptr, 0}},
  {"stapler", {Kind::kCategory, nullptr, 0}}, {"tape", {Kind::kCategory, nullptr, 0}},
  {"brush", {Kind::kCategory, nullptr, 0}}, {"vase", {Kind::kCategory, nullptr, 0}},
  {"candle", {Kind::kCategory, nullptr, 0}}, {"card", {Kind::kCategory, nullptr, 0}},
  {"coin", {Kind::kCategory, nullptr, 0}}, {"key", {Kind::kCategory, nullptr, 0}},
  {"ring", {Kind::kCategory, nullptr, 0}}, {"bead", {Kind::kCategory, nullptr, 0}},
  {"button", {Kind::kCategory, nullptr, 0}}, {"cone", {Kind::kCategory, nullptr, 0}},
  {"cylinder", {Kind::kCategory, nullptr, 0}}, {"pyramid", {Kind::kCategory, nullptr, 0}},
  {"sphere", {Kind::kCategory, nullptr, 0}}, {"star", {Kind::kCategory, nullptr, 0}},
  {"carton", {Kind::kCategory, nullptr, 0}}, {"packet", {Kind::kCategory, nullptr, 0}},
  {"snack", {Kind::kCategory, nullptr, 0}}, {"sock", {Kind::kCategory, nullptr, 0}},
  {"shoe", {Kind::kCategory, nullptr, 0}}, {"glove", {Kind::kCategory, nullptr, 0}},
  {"lego", {Kind::kCategory, nullptr, 0}}, {"puzzle", {Kind::kCategory, nullptr, 0}},
  {"scissors", {Kind::kCategory, "scissors", 0}},
  // generic nouns
  {"object", {Kind::kGeneric, nullptr, 0}}, {"thing", {Kind::kGeneric, nullptr, 0}},
  {"item", {Kind::kGeneric, nullptr, 0}}, {"stuff", {Kind::kGeneric, nullptr, 0}},
  {"piece", {Kind::kGeneric, nullptr, 0}}, {"product", {Kind::kGeneric, nullptr, 0}},
  {"one", {Kind::kOnes, nullptr, 0}},
  {"everything", {Kind::kEverything, nullptr, 0}}, {"anything", {Kind::kEverything, nullptr, 0}},
  {"rest", {Kind::kRest, nullptr, 0}}, {"other", {Kind::kOther, nullptr, 0}},
  {"remaining", {Kind::kOther, nullptr, 0}}, {"leftover", {Kind::kOther, nullptr, 0}},
  {"else", {Kind::kElse, nullptr, 0}}, {"non", {Kind::kNon, nullptr, 0}},
  // determiners and structure
  {"the", {Kind::kDet, nullptr, 0}}, {"a", {Kind::kDet, nullptr, 0}}, {"an", {Kind::kDet, nullptr, 0}},
  {"all", {Kind::kDet, nullptr, 0}}, {"every", {Kind::kDet, nullptr, 0}}, {"each", {Kind::kDet, nullptr, 0}},
  {"any", {Kind::kDet, nullptr, 0}}, {"those", {Kind::kDet, nullptr, 0}}, {"these", {Kind::kDet, nullptr, 0}},
  {"this", {Kind::kDet, nullptr, 0}}, {"my", {Kind::kDet, nullptr, 0}}, {"your", {Kind::kDet, nullptr, 0}},
  {"our", {Kind::kDet, nullptr, 0}}, {"some", {Kind::kDet, nullptr, 0}}, {"both", {Kind::kDet, nullptr, 0}},
  {"its", {Kind::kDet, nullptr, 0}},
  {"put", {Kind::kVerb, nullptr, 0}}, {"place", {Kind::kVerb, nullptr, 0}}, {"move", {Kind::kVerb, nullptr, 0}},
  {"set", {Kind::kVerb, nullptr, 0}}, {"keep", {Kind::kVerb, nullptr, 0}}, {"store", {Kind::kVerb, nullptr, 0}},
  {"stack", {Kind::kVerb, nullptr, 0}}, {"shelve", {Kind::kVerb, nullptr, 0}}, {"bring", {Kind::kVerb, nullptr, 0}},
  {"transfer", {Kind::kVerb, nullptr, 0}}, {"take", {Kind::kVerb, nullptr, 0}}, {"drop", {Kind::kVerb, nullptr, 0}},
  {"position", {Kind::kVerb, nullptr, 0}}, {"leave", {Kind::kVerb, nullptr, 0}}, {"relocate", {Kind::kVerb, nullptr, 0}},
  {"return", {Kind::kVerb, nullptr, 0}}, {"load", {Kind::kVerb, nullptr, 0}}, {"pick", {Kind::kVerb, nullptr, 0}},
  {"sort", {Kind::kSortVerb, nullptr, 0}}, {"separate", {Kind::kSortVerb, nullptr, 0}},
  {"split", {Kind::kSortVerb, nullptr, 0}}, {"divide", {Kind::kSortVerb, nullptr, 0}},
  {"organize", {Kind::kSortVerb, nullptr, 0}}, {"organise", {Kind::kSortVerb, nullptr, 0}},
  {"group", {Kind::kSortVerb, nullptr, 0}}, {"arrange", {Kind::kSortVerb, nullptr, 0}},
  {"classify", {Kind::kSortVerb, nullptr, 0}},
  {"go", {Kind::kFiller, nullptr, 0}}, {"goes", {Kind::kFiller, nullptr, 0}}, {"should", {Kind::kFiller, nullptr, 0}},
  {"must", {Kind::kFiller, nullptr, 0}}, {"will", {Kind::kFiller, nullptr, 0}}, {"belong", {Kind::kFiller, nullptr, 0}},
  {"belongs", {Kind::kFiller, nullptr, 0}}, {"get", {Kind::kFiller, nullptr, 0}}, {"gets", {Kind::kFiller, nullptr, 0}},
  {"need", {Kind::kFiller, nullptr, 0}}, {"needs", {Kind::kFiller, nullptr, 0}}, {"placed", {Kind::kFiller, nullptr, 0}},
  {"moved", {Kind::kFiller, nullptr, 0}}, {"stored", {Kind::kFiller, nullptr, 0}}, {"kept", {Kind::kFiller, nullptr, 0}},
  {"up", {Kind::kFiller, nullptr, 0}}, {"have", {Kind::kFiller, nullptr, 0}}, {"end", {Kind::kFiller, nullptr, 0}},
  {"please", {Kind::kLead, nullptr, 0}}, {"kindly", {Kind::kLead, nullptr, 0}}, {"now", {Kind::kLead, nullptr, 0}},
  {"also", {Kind::kLead, nullptr, 0}}, {"could", {Kind::kLead, nullptr, 0}},
  {"would", {Kind::kLead, nullptr, 0}}, {"you", {Kind::kLead, nullptr, 0}}, {"next", {Kind::kLead, nullptr, 0}},
  {"finally", {Kind::kLead, nullptr, 0}}, {"lastly", {Kind::kLead, nullptr, 0}}, {"then", {Kind::kThen, nullptr, 0}},
  {"on", {Kind::kPrep, nullptr, 0}}, {"onto", {Kind::kPrep, nullptr, 0}}, {"in", {Kind::kPrep, nullptr, 0}},
  {"into", {Kind::kPrep, nullptr, 0}}, {"to", {Kind::kPrep, nullptr, 0}}, {"at", {Kind::kPrep, nullptr, 0}},
  {"toward", {Kind::kPrep, nullptr, 0}}, {"towards", {Kind::kPrep, nullptr, 0}}, {"across", {Kind::kPrep, nullptr, 0}},
  {"along", {Kind::kPrep, nullptr, 0}}, {"over", {Kind::kPrep, nullptr, 0}}, {"inside", {Kind::kPrep, nullptr, 0}},
  {"within", {Kind::kPrep, nullptr, 0}}, {"upon", {Kind::kPrep, nullptr, 0}},
  {"and", {Kind::kAnd, nullptr, 0}}, {"or", {Kind::kOr, nullptr, 0}}, {"not", {Kind::kNot, nullptr, 0}},
  {"except", {Kind::kExcept, nullptr, 0}}, {"excluding", {Kind::kExcept, nullptr, 0}},
  {"besides", {Kind::kExcept, nullptr, 0}}, {"but", {Kind::kBut, nullptr, 0}}, {"while", {Kind::kBut, nullptr, 0}},
  {"whereas", {Kind::kBut, nullptr, 0}}, {"of", {Kind::kOf, nullptr, 0}}, {"from", {Kind::kFrom, nullptr, 0}},
  {"made", {Kind::kMade, nullptr, 0}}, {"out", {Kind::kOut, nullptr, 0}}, {"that", {Kind::kThat, nullptr, 0}},
  {"which", {Kind::kThat, nullptr, 0}}, {"are", {Kind::kBe, nullptr, 0}}, {"is", {Kind::kBe, nullptr, 0}},
  {"be", {Kind::kBe, nullptr, 0}}, {"by", {Kind::kBy, nullptr, 0}}, {"according", {Kind::kAccording, nullptr, 0}},
  {"colour", {Kind::kAttrKind, nullptr, 0}}, {"color", {Kind::kAttrKind, "colour", 0}},
  {"material", {Kind::kAttrKind, nullptr, 0}}, {"shape", {Kind::kAttrKind, nullptr, 0}},
  {"size", {Kind::kAttrKind, nullptr, 0}}, {"type", {Kind::kAttrKind, nullptr, 0}},
  {"kind", {Kind::kAttrKind, nullptr, 0}}, {"category", {Kind::kAttrKind, nullptr, 0}},
  {"apart", {Kind::kApart, nullptr, 0}}, {"than", {Kind::kThan, nullptr, 0}}, {"as", {Kind::kAs, nullptr, 0}},
  {"follows", {Kind::kFollows, nullptr, 0}},
  // places
  {"shelf", {Kind::kShelf, nullptr, 0}}, {"shelves", {Kind::kShelf, "shelf", 0}},
  {"row", {Kind::kShelf, "shelf", 0}}, {"level", {Kind::kShelf, "shelf", 0}}, {"tier", {Kind::kShelf, "shelf", 0}},
  {"unit", {Kind::kUnit, nullptr, 0}}, {"rack", {Kind::kUnit, nullptr, 0}}, {"shelving", {Kind::kUnit, nullptr, 0}},
  {"bookcase", {Kind::kUnit, nullptr, 0}}, {"cabinet", {Kind::kUnit, nullptr, 0}},
  {"top", {Kind::kTop, nullptr, 0}}, {"highest", {Kind::kTop, nullptr, 0}}, {"uppermost", {Kind::kTop, nullptr, 0}},
  {"topmost", {Kind::kTop, nullptr, 0}}, {"bottom", {Kind::kBottom, nullptr, 0}},
  {"lowest", {Kind::kBottom, nullptr, 0}}, {"bottommost", {Kind::kBottom, nullptr, 0}},
  {"last", {Kind::kLast, nullptr, 0}},
  {"middle", {Kind::kMiddle, nullptr, 0}}, {"centre", {Kind::kCentre, nullptr, 0}},
  {"center", {Kind::kCentre, "centre", 0}}, {"central", {Kind::kCentre, "centre", 0}},
  {"upper", {Kind::kUpper, nullptr, 0}}, {"lower", {Kind::kLower, nullptr, 0}},
  {"left", {Kind::kLeft, nullptr, 0}}, {"leftmost", {Kind::kLeft, nullptr, 0}},
  {"right", {Kind::kRight, nullptr, 0}}, {"rightmost", {Kind::kRight, nullptr, 0}},
  {"half", {Kind::kHalf, nullptr, 0}}, {"halves", {Kind::kHalf, "half", 0}},
  {"side", {Kind::kSide, nullptr, 0}}, {"part", {Kind::kSide, nullptr, 0}}, {"area", {Kind::kSide, nullptr, 0}},
  {"section", {Kind::kSide, nullptr, 0}}, {"portion", {Kind::kSide, nullptr, 0}},
  {"column", {Kind::kSide, nullptr, 0}}, {"edge", {Kind::kSide, nullptr, 0}},
  {"corner", {Kind::kCorner, nullptr, 0}}, {"hand", {Kind::kHand, nullptr, 0}}, {"far", {Kind::kFar, nullptr, 0}},
  {"first", {Kind::kOrdinal, nullptr, 1}}, {"second", {Kind::kOrdinal, nullptr, 2}},
  {"third", {Kind::kOrdinal, nullptr, 3}}, {"fourth", {Kind::kOrdinal, nullptr, 4}},
  {"fifth", {Kind::kOrdinal, nullptr, 5}}, {"sixth", {Kind::kOrdinal, nullptr, 6}},
  {"two", {Kind::kNumber, nullptr, 2}}, {"three", {Kind::kNumber, nullptr, 3}},
  {"four", {Kind::kNumber, nullptr, 4}}, {"five", {Kind::kNumber, nullptr, 5}},
  {"six", {Kind::kNumber, nullptr, 6}},
};
// clang-format on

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
    for (const auto& w : kWords) out.emplace(w.word, w.entry);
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

}  // namespace

Tokens tokenize(std::string_view text, const std::vector<std::string>& extra) {
  Tokens out;
  std::string word;
  auto flush = [&] {
    if (word.empty()) return;
    if (word.size() > 2 && word.compare(word.size() - 2, 2, "'s") == 0) word.resize(word.size() - 2);
    std::erase(word, '\'');
    if (!word.empty()) {
      Token t;
      t.text = word;
      if (lookup(word, extra, t)) {
        out.tokens.push_back(std::move(t));
      } else if (std::find(out.unknown.begin(), out.unknown.end(), word) == out.unknown.end()) {
        out.unknown.push_back(word);
      }
    }
    word.clear();
  };
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) || ch == '\'') {
      word.push_back(static_cast<char>(std::tolower(c)));
      continue;
    }
    flush();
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
    out.tokens.push_back(Token{std::string(1, ch), punct, std::string(1, ch), 0, false});
  }
  flush();
  return out;
}

std::vector<std::string> words_of(Kind kind) {
  std::vector<std::string> out;
  for (const auto& w : kWords) {
    if (w.entry.kind != kind) continue;
    std::string canon = w.entry.canon ? w.entry.canon : w.word;
    if (std::find(out.begin(), out.end(), canon) == out.end()) out.push_back(canon);
  }
  return out;
}

}  // namespace grasp::planner::lex
