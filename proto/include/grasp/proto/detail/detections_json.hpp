#pragma once
// The Detections payload's JSON on the hot path (one reply per frame, both daemons). The public
// encode_detections() / parse_detections() (messages.hpp) use the fast codecs below and the
// general nlohmann DOM path as the reference:
//   - encode_fast writes the DOM encoder's exact bytes (same key order, number formatting and
//     string escaping) without building a DOM: ~10 us less per reply after an inference has
//     evicted the caches (docs/PERFORMANCE.md, link section);
//   - parse_fast reads the payload with nlohmann's SAX parser into the message and accepts only a
//     payload the DOM parser accepts with the same result; on anything else (an unknown or
//     repeated key, a wrong type, a value out of range, bad JSON) it declines and the DOM parser
//     gives the error message.
// Exposed only for the equivalence tests (tests/unit/proto/detections_json_test.cpp).

#include <cstdint>
#include <span>
#include <vector>

#include "grasp/proto/messages.hpp"

namespace grasp::proto::detail {

std::vector<std::uint8_t> encode_detections_fast(const DetectionsMsg& m);
std::vector<std::uint8_t> encode_detections_dom(const DetectionsMsg& m);

// True with `out` filled when the payload is a valid Detections message as parse_detections_dom
// would read it; false (out unspecified) when the DOM parser must decide.
bool parse_detections_fast(std::span<const std::uint8_t> payload, DetectionsMsg& out);
Result<DetectionsMsg> parse_detections_dom(std::span<const std::uint8_t> payload);

}  // namespace grasp::proto::detail
