// The rule parser on its own: the clause tree it reads, before any workspace. What the tree
// compiles to is compiler_test.cpp's business.
#include "grasp/planner/rule_parser.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "grasp/planner/rule_compiler.hpp"

namespace grasp::planner::rules {
namespace {

using K = ShelfTerm::Kind;

ParsedInstruction parsed_ok(const std::string& text) {
  ParsedInstruction p = parse_instruction(text);
  EXPECT_FALSE(p.error) << text << "\n  " << (p.error ? p.error->message : "");
  return p;
}

std::vector<std::string> surfaces(const std::vector<Modifier>& mods) {
  std::vector<std::string> out;
  out.reserve(mods.size());
  for (const auto& m : mods) out.push_back(m.surface);
  return out;
}

TEST(RuleParser, PaperInstructionGivesTwoClausesWithTheirObjectsAndDestinations) {
  const auto p =
      parsed_ok("Place all the blue objects on the top shelf and the metal things on the bottom two shelves");
  EXPECT_FALSE(p.header);
  ASSERT_EQ(p.clauses.size(), 2u);

  const Clause& blue = p.clauses[0];
  ASSERT_EQ(blue.objects.size(), 1u);
  EXPECT_EQ(blue.objects[0].text, "all the blue objects");
  EXPECT_EQ(surfaces(blue.objects[0].modifiers), std::vector<std::string>{"blue"});
  EXPECT_EQ(blue.objects[0].modifiers[0].kind, ModifierKind::kColour);
  EXPECT_EQ(blue.objects[0].noun, "objects");
  EXPECT_EQ(blue.objects[0].scope, Scope::kDescribed);
  ASSERT_EQ(blue.destinations.size(), 1u);
  EXPECT_EQ(blue.destinations[0].text, "on the top shelf");
  EXPECT_EQ(blue.destinations[0].shelves, (std::vector<ShelfTerm>{{K::kTop, 0, ""}}));
  EXPECT_EQ(blue.destinations[0].column, Column::kAll);

  const Clause& metal = p.clauses[1];
  ASSERT_EQ(metal.objects.size(), 1u);
  EXPECT_EQ(metal.objects[0].text, "the metal things");
  EXPECT_EQ(metal.objects[0].modifiers.at(0).kind, ModifierKind::kMaterial);
  EXPECT_EQ(metal.objects[0].modifiers.at(0).canon, "metal");
  ASSERT_EQ(metal.destinations.size(), 1u);
  EXPECT_EQ(metal.destinations[0].text, "on the bottom two shelves");
}

TEST(RuleParser, ReadsAShelfQuantityAsACount) {
  const auto p = parsed_ok("Place the metal things on the bottom two shelves");
  ASSERT_EQ(p.clauses.size(), 1u);
  EXPECT_EQ(p.clauses[0].destinations.at(0).shelves,
            (std::vector<ShelfTerm>{{K::kBottomCount, 2, "bottom two shelves"}}));
  const auto lowest = parsed_ok("Put the cups on the two lowest shelves");
  EXPECT_EQ(lowest.clauses.at(0).destinations.at(0).shelves,
            (std::vector<ShelfTerm>{{K::kBottomCount, 2, "two lowest shelves"}}));
}

TEST(RuleParser, MarksNegatedModifiers) {
  const auto p = parsed_ok("Put the plastic cups that are not white on the top shelf");
  const ObjectPhrase& cups = p.clauses.at(0).objects.at(0);
  EXPECT_EQ(surfaces(cups.modifiers), std::vector<std::string>{"plastic"});
  EXPECT_EQ(surfaces(cups.negated), std::vector<std::string>{"white"});
  EXPECT_EQ(cups.text, "the plastic cups that are not white");

  const auto non = parsed_ok("Put the non-metal cups on the top shelf");
  const ObjectPhrase& non_metal = non.clauses.at(0).objects.at(0);
  EXPECT_TRUE(non_metal.modifiers.empty());
  EXPECT_EQ(surfaces(non_metal.negated), std::vector<std::string>{"metal"});
}

TEST(RuleParser, AttachesAnExclusionToEveryPhraseOfTheList) {
  const auto p = parsed_ok("Put the cups and bowls except the red ones on the top shelf");
  const auto& objects = p.clauses.at(0).objects;
  ASSERT_EQ(objects.size(), 2u);
  for (const auto& o : objects) {
    ASSERT_EQ(o.excluded.size(), 1u) << o.text;
    EXPECT_EQ(o.excluded[0].text, "the red ones");
    EXPECT_EQ(surfaces(o.excluded[0].modifiers), std::vector<std::string>{"red"});
    EXPECT_TRUE(o.excluded[0].noun.empty());  // borrowed from the group in the lowering
  }
  EXPECT_EQ(objects[0].text, "the cups");
  EXPECT_EQ(objects[1].text, "bowls");
}

TEST(RuleParser, SplitsRedAndBlueCupsIntoTwoPhrasesAndLeavesTheNounToBorrow) {
  const auto p = parsed_ok("Put the red and blue cups on the top shelf");
  const auto& objects = p.clauses.at(0).objects;
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0].text, "the red");
  EXPECT_TRUE(objects[0].noun.empty());
  EXPECT_EQ(objects[1].text, "blue cups");
  EXPECT_EQ(objects[1].noun, "cups");
  EXPECT_EQ(objects[1].category, "cup");
}

TEST(RuleParser, ReadsTheRestAndEverythingAsScopes) {
  const auto rest = parsed_ok("Put the cups on the top shelf and the rest on the bottom shelf");
  ASSERT_EQ(rest.clauses.size(), 2u);
  EXPECT_EQ(rest.clauses[1].objects.at(0).scope, Scope::kRest);
  const auto other = parsed_ok("Put the red cups on the top shelf and the other cups on the middle shelf");
  EXPECT_EQ(other.clauses.at(1).objects.at(0).scope, Scope::kRest);
  EXPECT_EQ(other.clauses.at(1).objects.at(0).noun, "cups");
  const auto all = parsed_ok("Can you put everything except the metal things onto the second shelf please");
  EXPECT_EQ(all.clauses.at(0).objects.at(0).scope, Scope::kEverything);
  EXPECT_EQ(all.clauses.at(0).destinations.at(0).shelves, (std::vector<ShelfTerm>{{K::kFromTop, 2, "second shelf"}}));
}

TEST(RuleParser, ReadsASortHeaderApartFromTheClauses) {
  const auto p = parsed_ok(
      "Sort the blocks by colour: red on the top shelf, green on the middle shelf and blue on the bottom shelf");
  ASSERT_TRUE(p.header);
  EXPECT_EQ(p.header->noun, "blocks");
  ASSERT_EQ(p.clauses.size(), 3u);
  EXPECT_EQ(p.clauses[0].objects.at(0).text, "red");
  EXPECT_TRUE(p.clauses[0].objects.at(0).noun.empty());
  EXPECT_EQ(p.clauses[1].destinations.at(0).shelves, (std::vector<ShelfTerm>{{K::kMiddle, 0, "middle shelf"}}));
}

TEST(RuleParser, ReadsPlaceFirstClauses) {
  const auto p = parsed_ok("On the top shelf, put the blue objects, and on the bottom shelf, put the orange objects");
  ASSERT_EQ(p.clauses.size(), 2u);
  EXPECT_EQ(p.clauses[0].destinations.at(0).text, "on the top shelf");
  EXPECT_EQ(p.clauses[0].objects.at(0).text, "the blue objects");
  EXPECT_EQ(p.clauses[1].destinations.at(0).shelves, (std::vector<ShelfTerm>{{K::kBottom, 0, ""}}));
}

TEST(RuleParser, ReadsSidesCornersAndHalves) {
  const auto side = parsed_ok("Put the cups on the left side of the bottom two shelves");
  const Destination& d = side.clauses.at(0).destinations.at(0);
  EXPECT_EQ(d.column, Column::kLeft);
  EXPECT_EQ(d.shelves, (std::vector<ShelfTerm>{{K::kBottomCount, 2, "bottom two shelves"}}));
  EXPECT_FALSE(d.bare_side);

  const auto corner = parsed_ok("Put the cups in the bottom-left corner");
  const Destination& c = corner.clauses.at(0).destinations.at(0);
  EXPECT_TRUE(c.corner);
  EXPECT_EQ(c.column, Column::kLeft);
  EXPECT_EQ(c.shelves, (std::vector<ShelfTerm>{{K::kBottom, 0, ""}}));

  const auto half = parsed_ok("Put the cups in the lower half of the shelf");
  const Destination& h = half.clauses.at(0).destinations.at(0);
  EXPECT_EQ(h.half, VerticalHalf::kBottom);
  EXPECT_TRUE(h.shelves.empty());

  const auto two = parsed_ok("Put the cups on the left side of the top shelf and the right side of the bottom shelf");
  ASSERT_EQ(two.clauses.at(0).destinations.size(), 2u);
  EXPECT_EQ(two.clauses[0].destinations[1].column, Column::kRight);
}

TEST(RuleParser, LeavesABareMiddleForTheLoweringToResolve) {
  const auto p =
      parsed_ok("Put the red objects at the top, the green objects in the middle and the blue objects at the bottom");
  ASSERT_EQ(p.clauses.size(), 3u);
  EXPECT_TRUE(p.clauses[0].destinations.at(0).bare_vertical);
  const Destination& middle = p.clauses[1].destinations.at(0);
  EXPECT_TRUE(middle.shelves.empty());
  EXPECT_EQ(middle.column, Column::kCentre);
  EXPECT_FALSE(middle.bare_side);
  const auto left = parsed_ok("Put the cups on the left");
  EXPECT_TRUE(left.clauses.at(0).destinations.at(0).bare_side);
  EXPECT_FALSE(left.clauses.at(0).destinations.at(0).bare_vertical);
}

TEST(RuleParser, KeepsAShelfTheWorkspaceLacksForTheLoweringToRefuse) {
  const auto p = parsed_ok("Put the red cups on the fourth shelf");
  EXPECT_EQ(p.clauses.at(0).destinations.at(0).shelves, (std::vector<ShelfTerm>{{K::kFromTop, 4, "fourth shelf"}}));
  auto goal = compile_instruction("Put the red cups on the fourth shelf", default_workspace());
  ASSERT_FALSE(goal.ok());
  EXPECT_NE(goal.error().message.find("there is no fourth shelf"), std::string::npos) << goal.error().message;
}

TEST(RuleParser, RecordsTheDestinationsReadBeforeAParseError) {
  const auto p = parse_instruction("Put the cups on the fifth shelf red");
  ASSERT_TRUE(p.error);
  EXPECT_NE(p.error->message.find("did not understand \"red\""), std::string::npos) << p.error->message;
  ASSERT_EQ(p.destinations_read.size(), 1u);
  EXPECT_EQ(p.destinations_read[0].shelves, (std::vector<ShelfTerm>{{K::kFromTop, 5, "fifth shelf"}}));
  // The compiler names the first mistake in reading order: the missing shelf.
  auto goal = compile_instruction("Put the cups on the fifth shelf red", default_workspace());
  ASSERT_FALSE(goal.ok());
  EXPECT_NE(goal.error().message.find("there is no fifth shelf"), std::string::npos) << goal.error().message;
}

TEST(RuleParser, ReadsUnknownWordsAsObjectWordsAndRefusesAmbiguousShelvesAndMissingPlaces) {
  const auto unknown = parse_instruction("Put the widgets on the top shelf");
  ASSERT_FALSE(unknown.error) << unknown.error->message;
  const ObjectPhrase& widgets_np = unknown.clauses.at(0).objects.at(0);
  EXPECT_EQ(widgets_np.noun, "widgets");
  EXPECT_EQ(widgets_np.category, "widget");
  EXPECT_TRUE(widgets_np.plural);

  ParseOptions widgets;
  widgets.extra_categories = {"widget"};
  EXPECT_FALSE(parse_instruction("Put the widgets on the top shelf", widgets).error);

  const auto ambiguous = parse_instruction("Put the red things on the top shelves");
  ASSERT_TRUE(ambiguous.error);
  EXPECT_NE(ambiguous.error->message.find("\"top shelves\" is ambiguous"), std::string::npos);

  const auto nowhere = parse_instruction("Put the blue objects");
  ASSERT_TRUE(nowhere.error);
  EXPECT_NE(nowhere.error->message.find("no destination: say where the blue objects go"), std::string::npos)
      << nowhere.error->message;
}

TEST(RuleParser, KeepsUnknownWordsAsTheNounAndTheWordsBeforeItAsDescription) {
  const auto p = parsed_ok("Put the shiny metal spoon and the bubble wrap on the top shelf");
  const auto& objects = p.clauses.at(0).objects;
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0].noun, "spoon");
  EXPECT_EQ(objects[0].category, "spoon");
  EXPECT_FALSE(objects[0].plural);
  ASSERT_EQ(objects[0].words.size(), 2u);
  EXPECT_EQ(objects[0].words[0], (DescribingWord{"shiny", false}));
  EXPECT_TRUE(objects[0].words[1].modifier);
  EXPECT_EQ(surfaces(objects[0].modifiers), std::vector<std::string>{"metal"});
  EXPECT_EQ(objects[1].noun, "bubble wrap");
  EXPECT_EQ(objects[1].category, "bubble wrap");
  EXPECT_TRUE(objects[1].modifiers.empty());
}

TEST(RuleParser, ReadsColoursJoinedByAndBeforeASingularNounAsOneObject) {
  const auto one = parsed_ok("Put the black and yellow screwdriver on the top shelf");
  ASSERT_EQ(one.clauses.at(0).objects.size(), 1u);
  const ObjectPhrase& screwdriver = one.clauses[0].objects[0];
  EXPECT_EQ(screwdriver.text, "the black and yellow screwdriver");
  EXPECT_EQ(surfaces(screwdriver.modifiers), (std::vector<std::string>{"black", "yellow"}));
  EXPECT_EQ(screwdriver.noun, "screwdriver");
  // The same words before a plural noun are two groups; a determiner also keeps them apart.
  EXPECT_EQ(parsed_ok("Put the black and yellow screwdrivers on the top shelf").clauses.at(0).objects.size(), 2u);
  EXPECT_EQ(parsed_ok("Put the black and the yellow screwdriver on the top shelf").clauses.at(0).objects.size(), 2u);
}

TEST(RuleParser, KeepsCapitalLettersAndHyphenatedCompoundsOfUnknownWords) {
  const auto p = parsed_ok("Put the letter 'T' and the wind-up robots on the top shelf");
  const auto& objects = p.clauses.at(0).objects;
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0].noun, "letter T");
  EXPECT_EQ(objects[1].noun, "wind up robots");
  EXPECT_EQ(objects[1].category, "wind up robot");
  // Hyphenated known words stay words: a corner, not an object.
  const auto corner = parsed_ok("Put the cups in the bottom-left corner");
  EXPECT_TRUE(corner.clauses.at(0).destinations.at(0).corner);
}

TEST(RuleParser, KeepsWithAndOfPhrasesAfterTheNoun) {
  const auto p = parsed_ok("Put the glass jars with lids and the box of tissues on the top shelf");
  const auto& objects = p.clauses.at(0).objects;
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0].noun, "jars");
  EXPECT_EQ(objects[0].tail, "with lids");
  EXPECT_EQ(objects[1].noun, "box");
  EXPECT_EQ(objects[1].tail, "of tissues");
}

TEST(RuleParser, RefusesWhatIsNotAPlacementRequestOrLacksAnObject) {
  for (const char* text : {"hello", "Make me a sandwich", "How tall is the top shelf?"}) {
    const auto p = parse_instruction(text);
    ASSERT_TRUE(p.error) << text;
    EXPECT_NE(p.error->message.find("not a placement request"), std::string::npos) << p.error->message;
  }
  const auto pronoun = parse_instruction("Put them on the left side of the top shelf");
  ASSERT_TRUE(pronoun.error);
  EXPECT_NE(pronoun.error->message.find("no object: \"them\" names no objects; say what goes on the left side of "
                                        "the top shelf"),
            std::string::npos)
      << pronoun.error->message;
}

TEST(RuleParser, RefusesACountOfObjectsNamingIt) {
  const auto p = parse_instruction("Put two red cups on the top shelf");
  ASSERT_TRUE(p.error);
  EXPECT_NE(p.error->message.find("did not understand \"two red cups\""), std::string::npos) << p.error->message;
  EXPECT_NE(p.error->message.find("cannot count"), std::string::npos) << p.error->message;
}

TEST(RuleParser, RefusesAnOverlongInstructionBeforeReadingIt) {
  const auto p = parse_instruction(std::string(kMaxInstructionChars + 1, 'a'));
  ASSERT_TRUE(p.error);
  EXPECT_NE(p.error->message.find("at most 4096 characters"), std::string::npos);
  EXPECT_TRUE(p.clauses.empty());
}

}  // namespace
}  // namespace grasp::planner::rules
