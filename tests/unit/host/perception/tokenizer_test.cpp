#include "grasp/perception/tokenizer.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_vocab.hpp"

namespace grasp::perception {
namespace {

using testing::small_tokenizer;
using testing::small_vocab_lines;
using Ids = std::vector<std::int64_t>;

TEST(Tokenizer, LowercasesAndSplitsPunctuation) {
  const auto t = small_tokenizer();
  EXPECT_EQ(t.basic_tokenize("Pink Bottle!"), (std::vector<std::string>{"pink", "bottle", "!"}));
  EXPECT_EQ(t.tokenize("Pink Bottle!"), (Ids{8, 9, 6}));
  EXPECT_EQ(t.basic_tokenize("red,blue-cube"), (std::vector<std::string>{"red", ",", "blue", "-", "cube"}));
}

TEST(Tokenizer, StripsLatinAccents) {
  const auto t = small_tokenizer();
  EXPECT_EQ(t.basic_tokenize("Crème BRÛLÉE"), (std::vector<std::string>{"creme", "brulee"}));
  EXPECT_EQ(t.tokenize("Crème Brûlée"), (Ids{17, 18}));
  // Latin Extended-A and a combining accent (e + U+0301).
  EXPECT_EQ(t.basic_tokenize("Ŝtefan cre\xCC\x81me"), (std::vector<std::string>{"stefan", "creme"}));
  // Letters without a canonical decomposition keep their identity (only lowercased).
  EXPECT_EQ(t.basic_tokenize("ØL"), (std::vector<std::string>{"\xC3\xB8l"}));
}

TEST(Tokenizer, GreedyLongestMatchUsesContinuationPieces) {
  const auto t = small_tokenizer();
  EXPECT_EQ(t.tokenize("unaffable"), (Ids{14, 15, 16}));
  EXPECT_EQ(t.tokenize("cubes"), (Ids{20, 21}));
  // Longest match first: "abc" is one token even though "a" + "##b" + "##c" also exists.
  EXPECT_EQ(t.tokenize("abc"), (Ids{26}));
  EXPECT_EQ(t.tokenize("ab"), (Ids{23, 24}));
}

TEST(Tokenizer, UnsegmentableWordBecomesOneUnk) {
  const auto t = small_tokenizer();
  // "un" matches but "##zz" does not: the whole word is [UNK], not "un" + [UNK].
  EXPECT_EQ(t.tokenize("unzz red"), (Ids{t.unk_id(), 19}));
}

TEST(Tokenizer, WordsLongerThanOneHundredCharsAreUnk) {
  const auto t = small_tokenizer();
  std::string word100;
  for (int i = 0; i < 50; ++i) word100 += "ab";  // 100 chars: a ##b ##a ##b ...
  std::string word101 = word100 + "a";
  EXPECT_NE(t.tokenize(word100), (Ids{t.unk_id()}));
  EXPECT_EQ(t.tokenize(word101), (Ids{t.unk_id()}));
}

TEST(Tokenizer, CleansControlCharsAndInvalidUtf8) {
  const auto t = small_tokenizer();
  EXPECT_EQ(t.basic_tokenize("pink\x01\tbottle\xFF \xC3"), (std::vector<std::string>{"pink", "bottle"}));
  EXPECT_EQ(t.basic_tokenize("red\xE2\x80\x8B"
                             "cube"),
            (std::vector<std::string>{"redcube"}));  // ZWSP dropped
}

TEST(Tokenizer, CjkCharactersAreSingleWords) {
  const auto t = small_tokenizer();
  EXPECT_EQ(t.basic_tokenize("red红cube"), (std::vector<std::string>{"red", "红", "cube"}));
  EXPECT_EQ(t.tokenize("红"), (Ids{27}));
}

TEST(Tokenizer, SpecialTokenIdsComeFromTheVocab) {
  const auto t = small_tokenizer();
  EXPECT_EQ(t.cls_id(), 2);
  EXPECT_EQ(t.sep_id(), 3);
  EXPECT_EQ(t.period_id(), 4);
  EXPECT_EQ(t.unk_id(), 1);
  EXPECT_EQ(t.pad_id(), 0);
  EXPECT_EQ(t.token_of(9), "bottle");
}

TEST(Tokenizer, VocabWithoutClsIsRejectedNamingTheFile) {
  auto lines = small_vocab_lines();
  lines[2] = "[NOTCLS]";
  auto t = WordPieceTokenizer::from_lines(lines, "my/vocab.txt");
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.error().message.find("my/vocab.txt"), std::string::npos);
  EXPECT_NE(t.error().message.find("[CLS]"), std::string::npos);
}

TEST(Tokenizer, VocabWithoutPeriodIsRejected) {
  auto lines = small_vocab_lines();
  lines[4] = "dot";
  EXPECT_FALSE(WordPieceTokenizer::from_lines(lines, "v").ok());
}

TEST(Tokenizer, MissingVocabFileIsNotFound) {
  auto t = WordPieceTokenizer::from_file("/nonexistent/vocab.txt");
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.error().code, ErrorCode::kNotFound);
  EXPECT_NE(t.error().message.find("/nonexistent/vocab.txt"), std::string::npos);
}

TEST(Tokenizer, ReadsVocabFileWithCrlfLines) {
  const auto path = std::filesystem::temp_directory_path() / "grasp_tok_test_vocab.txt";
  {
    std::ofstream out(path, std::ios::binary);
    for (const auto& l : small_vocab_lines()) out << l << "\r\n";
  }
  auto t = WordPieceTokenizer::from_file(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_EQ(t->tokenize("pink bottle"), (Ids{8, 9}));
}

}  // namespace
}  // namespace grasp::perception
