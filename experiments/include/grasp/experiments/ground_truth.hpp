#pragma once
// Ground truth for a detector query: which simulated objects does "metal things" or
// "bubble wrap" refer to? Used to score episodes (was the right object grasped, are all the
// blue objects on the top shelf) and by the oracle detector for queries the embedded colour
// detector cannot ground.
//
// Matching rule, on the sim catalogue's metadata (firmware/sim objects.hpp):
//   1. lowercase, drop punctuation ("letter 'T'" -> "letter t", "black & yellow" -> "black and
//      yellow"); a query equal to the object's name or an alias matches;
//   2. otherwise drop filler words (the, all, objects, things, items, stuff, and, ...) and
//      singularize ("blocks" -> "block"); the object matches when EVERY remaining word is one
//      of its words: colours, materials, shape, size class, category, name and alias words.
//      "metal things" -> {metal}: every object with material metal. A query with no content
//      word left ("objects") matches everything.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/sim/objects.hpp"

namespace grasp::experiments {

// The content words of a query after normalization (exposed for tests and reports).
std::vector<std::string> query_words(std::string_view query);

bool object_matches(const sim::ObjectSpec& spec, std::string_view query);

// A group query with its exclusions (GoalState::Group::exclude): matches the query and none
// of the excluded phrases.
bool object_matches_group(const sim::ObjectSpec& spec, std::string_view query, const std::vector<std::string>& exclude);

}  // namespace grasp::experiments
