#include "grasp/perception/tokenizer.hpp"

#include <fstream>

namespace grasp::perception {
namespace {

constexpr char32_t kReplacement = 0xFFFD;

// Decodes one UTF-8 sequence at s[i]; invalid or overlong sequences yield U+FFFD and advance
// by one byte, so garbage never stalls or crashes the tokenizer.
char32_t next_code_point(std::string_view s, std::size_t& i) {
  const auto b0 = static_cast<unsigned char>(s[i]);
  if (b0 < 0x80) {
    ++i;
    return b0;
  }
  int n = 0;
  char32_t cp = 0;
  if ((b0 & 0xE0) == 0xC0) {
    n = 1;
    cp = b0 & 0x1F;
  } else if ((b0 & 0xF0) == 0xE0) {
    n = 2;
    cp = b0 & 0x0F;
  } else if ((b0 & 0xF8) == 0xF0) {
    n = 3;
    cp = b0 & 0x07;
  } else {
    ++i;
    return kReplacement;
  }
  if (i + static_cast<std::size_t>(n) >= s.size()) {
    ++i;
    return kReplacement;
  }
  for (int k = 1; k <= n; ++k) {
    const auto b = static_cast<unsigned char>(s[i + k]);
    if ((b & 0xC0) != 0x80) {
      ++i;
      return kReplacement;
    }
    cp = (cp << 6) | (b & 0x3F);
  }
  static constexpr char32_t kMin[4] = {0, 0x80, 0x800, 0x10000};
  if (cp < kMin[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) {
    ++i;
    return kReplacement;
  }
  i += static_cast<std::size_t>(n) + 1;
  return cp;
}

void append_utf8(char32_t cp, std::string& out) {
  if (cp < 0x80) {
    out.push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out.push_back(static_cast<char>(0xC0 | (cp >> 6)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out.push_back(static_cast<char>(0xE0 | (cp >> 12)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    out.push_back(static_cast<char>(0xF0 | (cp >> 18)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
}

bool is_whitespace(char32_t c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == 0xA0 || c == 0x1680 || (c >= 0x2000 && c <= 0x200A) ||
         c == 0x2028 || c == 0x2029 || c == 0x202F || c == 0x205F || c == 0x3000;
}

// Cc and the common Cf characters (soft hyphen, zero-width and bidi controls, BOM).
bool is_control(char32_t c) {
  return c < 0x20 || (c >= 0x7F && c <= 0x9F) || c == 0xAD || (c >= 0x200B && c <= 0x200F) ||
         (c >= 0x202A && c <= 0x202E) || (c >= 0x2060 && c <= 0x206F) || c == 0xFEFF;
}

bool is_cjk(char32_t c) {
  return (c >= 0x4E00 && c <= 0x9FFF) || (c >= 0x3400 && c <= 0x4DBF) || (c >= 0x20000 && c <= 0x2A6DF) ||
         (c >= 0x2A700 && c <= 0x2B73F) || (c >= 0x2B740 && c <= 0x2B81F) || (c >= 0x2B820 && c <= 0x2CEAF) ||
         (c >= 0xF900 && c <= 0xFAFF) || (c >= 0x2F800 && c <= 0x2FA1F);
}

bool is_punctuation(char32_t c) {
  if ((c >= 33 && c <= 47) || (c >= 58 && c <= 64) || (c >= 91 && c <= 96) || (c >= 123 && c <= 126)) return true;
  if (c == 0xA1 || c == 0xA7 || c == 0xAB || c == 0xB6 || c == 0xB7 || c == 0xBB || c == 0xBF) return true;
  if (c >= 0x2010 && c <= 0x2027) return true;
  if (c >= 0x2030 && c <= 0x205E) return true;
  if (c >= 0x3001 && c <= 0x303F) return true;
  return false;
}

// Lowercase + NFD accent strip for U+00C0..U+017F. '*' = no canonical decomposition: the
// character is only lowercased.
constexpr std::string_view kLatinBase =
    "aaaaaa*ceeeeiiii*nooooo**uuuuy**"   // C0-DF
    "aaaaaa*ceeeeiiii*nooooo**uuuuy*y"   // E0-FF
    "aaaaaaccccccccdd**eeeeeeeeeegggg"   // 100-11F
    "gggghh**iiiiiiiii***jjkk*llllll*"   // 120-13F
    "***nnnnnn***oooooo**rrrrrrssssss"   // 140-15F
    "sstttt**uuuuuuuuuuuuwwyyyzzzzzz*";  // 160-17F (generated from Python unicodedata)

char32_t lower_latin_ext(char32_t c) {
  if (c >= 0xC0 && c <= 0xDE && c != 0xD7) return c + 0x20;
  if (c == 0x178) return 0xFF;
  if (c >= 0x100 && c <= 0x17F) {
    const bool even_upper = (c <= 0x137) || (c >= 0x14A && c <= 0x177);
    const bool odd_upper = (c >= 0x139 && c <= 0x148) || (c >= 0x179 && c <= 0x17E);
    if (even_upper && c % 2 == 0) return c + 1;
    if (odd_upper && c % 2 == 1) return c + 1;
  }
  return c;
}

// Returns the lowercased, accent-stripped code point, or 0 to drop it (combining marks).
char32_t normalize(char32_t c) {
  if (c < 0x80) return (c >= 'A' && c <= 'Z') ? c + 32 : c;
  if (c >= 0x300 && c <= 0x36F) return 0;
  if (c >= 0xC0 && c <= 0x17F) {
    const std::size_t idx = c - 0xC0;
    if (idx < kLatinBase.size() && kLatinBase[idx] != '*') return static_cast<unsigned char>(kLatinBase[idx]);
    return lower_latin_ext(c);
  }
  if ((c >= 0x391 && c <= 0x3A1) || (c >= 0x3A3 && c <= 0x3AB)) return c + 0x20;
  if (c >= 0x400 && c <= 0x40F)
    c += 0x50;
  else if (c >= 0x410 && c <= 0x42F)
    c += 0x20;
  if (c == 0x439) return 0x438;  // й = и + breve
  if (c == 0x451) return 0x435;  // ё = е + diaeresis
  return c;
}

// Splits cleaned, normalized text into BERT "basic" words as code-point strings.
template <typename Fn>
void for_each_basic_word(std::string_view text, Fn&& fn) {
  std::u32string word;
  auto flush = [&] {
    if (!word.empty()) {
      fn(word);
      word.clear();
    }
  };
  std::size_t i = 0;
  while (i < text.size()) {
    char32_t c = next_code_point(text, i);
    if (c == 0 || c == kReplacement) continue;
    if (is_whitespace(c)) {
      flush();
      continue;
    }
    if (is_control(c)) continue;
    if (is_cjk(c)) {
      flush();
      word.push_back(c);
      flush();
      continue;
    }
    c = normalize(c);
    if (c == 0) continue;
    if (is_punctuation(c)) {
      flush();
      word.push_back(c);
      flush();
      continue;
    }
    word.push_back(c);
  }
  flush();
}

// Out of line: GCC 12 raises false -Wfree-nonheap-object warnings when this string building
// is inlined into callers.
[[gnu::noinline]] Error missing_token(std::string_view source, std::string_view tok) {
  std::string msg = "vocab file ";
  msg.append(source).append(": missing token \"").append(tok).append("\" (not a BERT uncased vocab.txt?)");
  return make_error(ErrorCode::kInvalidArgument, std::move(msg));
}

}  // namespace

Result<WordPieceTokenizer> WordPieceTokenizer::from_file(const std::filesystem::path& vocab_txt) {
  std::ifstream in(vocab_txt, std::ios::binary);
  if (!in) return make_error(ErrorCode::kNotFound, "vocab file " + vocab_txt.string() + ": cannot open");
  std::vector<std::string> lines;
  std::string line;
  constexpr std::size_t kMaxVocab = 1U << 20;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
    if (lines.size() > kMaxVocab)
      return make_error(ErrorCode::kTooLarge, "vocab file " + vocab_txt.string() + ": more than 2^20 lines");
  }
  return from_lines(std::move(lines), vocab_txt.string());
}

Result<WordPieceTokenizer> WordPieceTokenizer::from_lines(std::vector<std::string> lines, std::string_view source) {
  WordPieceTokenizer t;
  t.tokens_ = std::move(lines);
  t.ids_.reserve(t.tokens_.size());
  for (std::size_t i = 0; i < t.tokens_.size(); ++i) t.ids_.emplace(t.tokens_[i], static_cast<std::int64_t>(i));
  t.unk_ = t.id_of("[UNK]");
  t.cls_ = t.id_of("[CLS]");
  t.sep_ = t.id_of("[SEP]");
  t.period_ = t.id_of(".");
  t.question_ = t.id_of("?");
  const std::int64_t pad = t.id_of("[PAD]");
  t.pad_ = pad >= 0 ? pad : 0;
  for (auto [tok, id] : {std::pair{"[UNK]", t.unk_}, {"[CLS]", t.cls_}, {"[SEP]", t.sep_}, {".", t.period_}}) {
    if (id < 0) return missing_token(source, tok);
  }
  return t;
}

std::int64_t WordPieceTokenizer::id_of(std::string_view token) const {
  auto it = ids_.find(token);
  return it == ids_.end() ? -1 : it->second;
}

const std::string& WordPieceTokenizer::token_of(std::int64_t id) const {
  static const std::string kEmpty;
  return id >= 0 && static_cast<std::size_t>(id) < tokens_.size() ? tokens_[static_cast<std::size_t>(id)] : kEmpty;
}

std::vector<std::string> WordPieceTokenizer::basic_tokenize(std::string_view text) const {
  std::vector<std::string> out;
  for_each_basic_word(text, [&](const std::u32string& w) {
    std::string s;
    for (char32_t c : w) append_utf8(c, s);
    out.push_back(std::move(s));
  });
  return out;
}

void WordPieceTokenizer::wordpiece(const std::u32string& word, std::vector<std::int64_t>& out) const {
  if (word.size() > kMaxCharsPerWord) {
    out.push_back(unk_);
    return;
  }
  // UTF-8 byte offset of every code point, so candidate pieces are byte slices of one string.
  std::string utf8;
  std::vector<std::size_t> offs;
  offs.reserve(word.size() + 1);
  for (char32_t c : word) {
    offs.push_back(utf8.size());
    append_utf8(c, utf8);
  }
  offs.push_back(utf8.size());
  const std::size_t first = out.size();
  std::string piece;
  std::size_t start = 0;
  while (start < word.size()) {
    std::size_t end = word.size();
    std::int64_t found = -1;
    while (start < end) {
      piece.clear();
      if (start > 0) piece = "##";
      piece.append(utf8, offs[start], offs[end] - offs[start]);
      found = id_of(piece);
      if (found >= 0) break;
      --end;
    }
    if (found < 0) {
      out.resize(first);
      out.push_back(unk_);
      return;
    }
    out.push_back(found);
    start = end;
  }
}

void WordPieceTokenizer::tokenize_into(std::string_view text, std::vector<std::int64_t>& out) const {
  for_each_basic_word(text, [&](const std::u32string& w) { wordpiece(w, out); });
}

std::vector<std::int64_t> WordPieceTokenizer::tokenize(std::string_view text) const {
  std::vector<std::int64_t> out;
  tokenize_into(text, out);
  return out;
}

}  // namespace grasp::perception
