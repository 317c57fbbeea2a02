#pragma once
// The embedded compiler's instruction set: expected groups for each instruction, and the
// instructions it must refuse. Shared by tests/unit/host/planner/compiler_test.cpp and the
// latency benchmark tests/bench/planner_compile_bench.cpp.

#include <string>
#include <vector>

namespace grasp::planner::cases {

struct ExpectGroup {
  const char* query;
  // Where it goes, in the notation of expected_places.hpp ("T|A", "MB|L", "T|L+B|R").
  const char* where;
  std::vector<std::string> exclude = {};
};

struct Case {
  const char* category;
  const char* instruction;
  std::vector<ExpectGroup> groups;
};

// clang-format off
inline const std::vector<Case> kCases = {
  // ---- two-group cross constraints ----
  {"cross", "Place all the blue objects on the top shelf and the metal things on the bottom two shelves",
   {{"blue objects", "T|A"}, {"metal things", "MB|A"}}},
  {"cross", "Put the red cups on the top shelf and the blue cups on the bottom shelf",
   {{"red cups", "T|A"}, {"blue cups", "B|A"}}},
  {"cross", "Move the plastic bottles to the left side and the glass bottles to the right side",
   {{"plastic bottles", "*|L"}, {"glass bottles", "*|R"}}},
  {"cross", "Put the large boxes on the bottom shelf and the small boxes on the top shelf",
   {{"large boxes", "B|A"}, {"small boxes", "T|A"}}},
  {"cross", "Keep the wooden blocks on the upper shelf, the metal blocks on the lower shelf",
   {{"wooden blocks", "T|A"}, {"metal blocks", "B|A"}}},
  {"cross", "Place the green balls on the left half of the middle shelf and the yellow balls on the right half of the middle shelf",
   {{"green balls", "M|H"}, {"yellow balls", "M|J"}}},
  {"cross", "Put all red objects on the top shelf while the green objects go on the bottom shelf",
   {{"red objects", "T|A"}, {"green objects", "B|A"}}},
  {"cross", "Put the round things on the top two shelves and the square things on the bottom shelf",
   {{"round things", "TM|A"}, {"square things", "B|A"}}},
  {"cross", "Put the white mugs in the top left corner and the black mugs in the bottom right corner",
   {{"white mugs", "T|L"}, {"black mugs", "B|R"}}},
  {"cross", "Sort the cups: metal ones on the left and plastic ones on the right",
   {{"metal cups", "*|L"}, {"plastic cups", "*|R"}}},
  {"cross", "On the top shelf, put the blue objects, and on the bottom shelf, put the orange objects",
   {{"blue objects", "T|A"}, {"orange objects", "B|A"}}},
  // ---- triple-attribute filtering ----
  {"triple", "Put the small red plastic cups on the top shelf", {{"small red plastic cups", "T|A"}}},
  {"triple", "Move the large blue metal cans to the bottom shelf", {{"large blue metal cans", "B|A"}}},
  {"triple", "Place the tiny green wooden blocks on the middle shelf", {{"tiny green wooden blocks", "M|A"}}},
  {"triple", "Put the big round yellow balls on the left side of the bottom shelf", {{"big round yellow balls", "B|L"}}},
  {"triple", "Put the small white ceramic bowls on the second shelf from the top", {{"small white ceramic bowls", "M|A"}}},
  {"triple", "Store the tall black glass bottles on the lowest shelf", {{"tall black glass bottles", "B|A"}}},
  {"triple", "Put the long silver metal spoons in the right half of the top shelf", {{"long silver metal spoons", "T|J"}}},
  {"triple", "Put all the small square cardboard boxes on the upper shelf", {{"small square cardboard boxes", "T|A"}}},
  {"triple", "Put the red plastic cups that are small on the top shelf", {{"small red plastic cups", "T|A"}}},
  {"triple", "Move the blue cups made of plastic that are large to the bottom two shelves", {{"large blue plastic cups", "MB|A"}}},
  {"triple", "Put the small flat paper cards on the top shelf", {{"small flat paper cards", "T|A"}}},
  // ---- three-way spatial partition ----
  {"three-way", "Sort the blocks by colour: red on the top shelf, green on the middle shelf and blue on the bottom shelf",
   {{"red blocks", "T|A"}, {"green blocks", "M|A"}, {"blue blocks", "B|A"}}},
  {"three-way", "Put the red blocks on the left, the blue blocks in the centre, and the green blocks on the right",
   {{"red blocks", "*|L"}, {"blue blocks", "*|C"}, {"green blocks", "*|R"}}},
  {"three-way", "Put the metal things on the top shelf, the plastic things on the middle shelf and the wooden things on the bottom shelf",
   {{"metal things", "T|A"}, {"plastic things", "M|A"}, {"wooden things", "B|A"}}},
  {"three-way", "Put the cups on the first shelf, the bowls on the second shelf and the plates on the third shelf",
   {{"cups", "T|A"}, {"bowls", "M|A"}, {"plates", "B|A"}}},
  {"three-way", "Put the red objects at the top, the green objects in the middle and the blue objects at the bottom",
   {{"red objects", "T|A"}, {"green objects", "M|A"}, {"blue objects", "B|A"}}},
  {"three-way", "Arrange the balls by size: small ones on the top shelf, medium ones on the middle shelf, large ones on the bottom shelf",
   {{"small balls", "T|A"}, {"medium balls", "M|A"}, {"large balls", "B|A"}}},
  {"three-way", "Put the apples on the left side of the top shelf, the bananas on the right side of the top shelf, and the lemons on the bottom shelf",
   {{"apples", "T|L"}, {"bananas", "T|R"}, {"lemons", "B|A"}}},
  {"three-way", "Place the pens in the top left corner, the pencils in the top right corner and the markers on the bottom shelf",
   {{"pens", "T|L"}, {"pencils", "T|R"}, {"markers", "B|A"}}},
  {"three-way", "Separate the toys by colour: red ones on the left, yellow ones in the middle, blue ones on the right",
   {{"red toys", "*|L"}, {"yellow toys", "*|C"}, {"blue toys", "*|R"}}},
  {"three-way", "Put the glass jars on the upper shelf, the metal cans on the middle shelf, and everything else on the lower shelf",
   {{"glass jars", "T|A"}, {"metal cans", "M|A"}, {"objects", "B|A", {"glass jars", "metal cans"}}}},
  {"three-way", "Put the screws on the top shelf, the bolts on shelf 2 and the nuts on the bottom shelf",
   {{"screws", "T|A"}, {"bolts", "M|A"}, {"nuts", "B|A"}}},
  // ---- overlapping constraints ----
  {"overlap", "Put the red cups on the top shelf and the red bowls on the bottom shelf",
   {{"red cups", "T|A"}, {"red bowls", "B|A"}}},
  {"overlap", "Put the small red blocks on the left of the middle shelf and the large red blocks on the right of the middle shelf",
   {{"small red blocks", "M|L"}, {"large red blocks", "M|R"}}},
  {"overlap", "Put the blue plastic cups on the top shelf and the blue metal cups on the middle shelf",
   {{"blue plastic cups", "T|A"}, {"blue metal cups", "M|A"}}},
  {"overlap", "Put the red and blue cups on the top shelf and the red and blue bowls on the bottom shelf",
   {{"red cups", "T|A"}, {"blue cups", "T|A"}, {"red bowls", "B|A"}, {"blue bowls", "B|A"}}},
  {"overlap", "Put the metal spoons on the left side of the top two shelves and the metal forks on the right side of the top two shelves",
   {{"metal spoons", "TM|L"}, {"metal forks", "TM|R"}}},
  {"overlap", "Put the green balls and the green cubes on the top shelf",
   {{"green balls", "T|A"}, {"green cubes", "T|A"}}},
  {"overlap", "Put all cups except the red ones on the top shelf and the red cups on the bottom shelf",
   {{"cups", "T|A", {"red cups"}}, {"red cups", "B|A"}}},
  {"overlap", "Put the plastic bottles on the bottom shelf and the plastic cups that are not white on the top shelf",
   {{"plastic bottles", "B|A"}, {"plastic cups", "T|A", {"white cups"}}}},
  {"overlap", "Put the small metal tools on the top shelf, and the large metal tools on the bottom two shelves",
   {{"small metal tools", "T|A"}, {"large metal tools", "MB|A"}}},
  {"overlap", "Put the yellow rubber ducks on the left half of the bottom shelf and the yellow plastic ducks on the right half of the bottom shelf",
   {{"yellow rubber ducks", "B|H"}, {"yellow plastic ducks", "B|J"}}},
  {"overlap", "Put the non-metal cups on the top shelf and the metal cups on the bottom shelf",
   {{"cups", "T|A", {"metal cups"}}, {"metal cups", "B|A"}}},
  // ---- spatial vocabulary ----
  {"spatial", "Put the cups on the middle shelf", {{"cups", "M|A"}}},
  {"spatial", "Put the cups on the bottom shelf", {{"cups", "B|A"}}},
  {"spatial", "Put the cups on the bottom two shelves", {{"cups", "MB|A"}}},
  {"spatial", "Put the cups on the top two shelves", {{"cups", "TM|A"}}},
  {"spatial", "Put the cups on the two lowest shelves", {{"cups", "MB|A"}}},
  {"spatial", "Put the cups on the upper shelves", {{"cups", "TM|A"}}},
  {"spatial", "Put the cups on the lower shelves", {{"cups", "MB|A"}}},
  {"spatial", "Put the cups on the lower shelf", {{"cups", "B|A"}}},
  {"spatial", "Put the cups on the third shelf from the top", {{"cups", "B|A"}}},
  {"spatial", "Put the cups on the second shelf from the bottom", {{"cups", "M|A"}}},
  {"spatial", "Put the cups on the 1st shelf", {{"cups", "T|A"}}},
  {"spatial", "Put the cups on the right-hand side", {{"cups", "*|R"}}},
  {"spatial", "Put the cups in the centre of the shelf", {{"cups", "*|C"}}},
  {"spatial", "Put the cups on the left half of the top shelf", {{"cups", "T|H"}}},
  {"spatial", "Put the cups in the right half", {{"cups", "*|J"}}},
  {"spatial", "Put the cups in the bottom-left corner", {{"cups", "B|L"}}},
  {"spatial", "Put the cups in the upper right corner", {{"cups", "T|R"}}},
  {"spatial", "Put the cups in the top half", {{"cups", "^|A"}}},
  {"spatial", "Put the cups in the lower half of the shelf", {{"cups", "v|A"}}},
  {"spatial", "Put the cups on the top and bottom shelves", {{"cups", "TB|A"}}},
  {"spatial", "Put the cups on the top shelf on the left", {{"cups", "T|L"}}},
  {"spatial", "Put the cups on the bottom shelf, right side", {{"cups", "B|R"}}},
  {"spatial", "Put the cups on shelf 3", {{"cups", "B|A"}}},
  {"spatial", "Put the cups on top", {{"cups", "T|A"}}},
  {"spatial", "Put the cups on the left side of the top shelf and the right side of the bottom shelf", {{"cups", "T|L+B|R"}}},
  {"spatial", "The cups should go on the far left of the middle shelf", {{"cups", "M|L"}}},
  {"spatial", "Put the cups on the top shelf and the rest on the bottom shelf", {{"cups", "T|A"}, {"objects", "B|A", {"cups"}}}},
  {"spatial", "Put the blue cups on the left and everything else on the right", {{"blue cups", "*|L"}, {"objects", "*|R", {"blue cups"}}}},
  {"spatial", "Put the mugs on the top shelf. Put the rest of the items on the bottom shelf.", {{"mugs", "T|A"}, {"items", "B|A", {"mugs"}}}},
  {"spatial", "Put the red cups on the top shelf and the other cups on the middle shelf", {{"red cups", "T|A"}, {"cups", "M|A", {"red cups"}}}},
  {"spatial", "Can you put everything except the metal things onto the second shelf please",
   {{"objects", "M|A", {"metal things"}}}},
  {"spatial", "Put all the things made of wood on the first shelf", {{"wooden things", "T|A"}}},
  {"spatial", "Put the dark blue bottles on the top shelf", {{"dark blue bottles", "T|A"}}},
  // ---- open vocabulary: object words the lexicon does not know pass through ----
  {"open", "Put the widgets on the top shelf", {{"widgets", "T|A"}}},
  {"open", "Put the blue objects quickly on the top shelf", {{"blue objects", "T|A"}}},
  {"open", "The magenta markers belong on the top shelf", {{"magenta markers", "T|A"}}},
  {"open", "Put the lime green scissors on the bottom shelf", {{"lime green scissors", "B|A"}}},
  {"open", "Put the bubble wrap on the middle shelf", {{"bubble wrap", "M|A"}}},
  {"open", "Put the letter T on the top shelf", {{"letter T", "T|A"}}},
  {"open", "Put the shiny metal spoon on the left", {{"shiny metal spoon", "*|L"}}},
  {"open", "Put the black and yellow screwdriver on the top shelf", {{"black and yellow screwdriver", "T|A"}}},
};
// clang-format on

struct Refusal {
  const char* instruction;
  const char* message_part;  // the error must quote this
};

inline const std::vector<Refusal> kRefusals = {
    {"", "empty instruction"},
    {"Make me a sandwich", "not a placement request: \"Make me a sandwich\""},
    {"What is on the top shelf?", "not a placement request"},
    {"Put the blue objects", "no destination: say where the blue objects go"},
    {"Put the cups on the table", "no destination: \"on the table\" is not a place on the shelves"},
    {"Put it on the top shelf", "no object: \"it\" names no objects; say what goes on the top shelf"},
    {"Put on the bottom two shelves", "no object: say what goes on the bottom two shelves"},
    {"Don't put the cups on the top shelf", "a goal state says where objects go, not where they must not"},
    {"Put the red cups on the fourth shelf", "there is no fourth shelf: the workspace has 3 shelves"},
    {"Put the cups on the top five shelves", "the workspace has 3 shelves"},
    {"Put the blue things on the top shelf and the blue things on the bottom shelf",
     "\"blue things\" is given two places: top shelf and bottom shelf"},
    {"Put everything else on the top shelf", "needs another group"},
    {"Sort the blocks by colour", "says what to sort but not where"},
    {"Put the red things on the top shelves", "\"top shelves\" is ambiguous"},
    {"Put the cups in the middle", "\"the middle\" is ambiguous"},
    {"Put two red cups on the top shelf", "did not understand \"two"},
    {"Put the red cups on the top shelf on the bottom shelf", "did not understand \"bottom shelf\""},
    {"Put the cups on the shelf 7", "there is no shelf 7"},
};

}  // namespace grasp::planner::cases
