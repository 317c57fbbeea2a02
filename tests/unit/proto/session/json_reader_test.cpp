// JsonSection: each error form with its exact message, nested paths, number formatting,
// unknown keys listed, required vs optional, first error wins.
#include "grasp/session/json_reader.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace grasp::session {
namespace {

using nlohmann::json;

// Sections keep a pointer to their JSON, so the fixtures outlive every section.
const json& keep(json j) {
  static std::vector<std::unique_ptr<json>> kept;
  kept.push_back(std::make_unique<json>(std::move(j)));
  return *kept.back();
}

std::string message(const JsonSection& s) { return s.ok() ? std::string("(ok)") : s.status().error().message; }

TEST(FormatNumber, WritesTheShortestRoundTripText) {
  EXPECT_EQ(format_number(0.0), "0");
  EXPECT_EQ(format_number(1.0), "1");
  EXPECT_EQ(format_number(-90.0), "-90");
  EXPECT_EQ(format_number(0.99), "0.99");
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(20'000'000.0), "20000000");
  EXPECT_EQ(format_number(1e-9), "1e-09");
  EXPECT_EQ(format_number(1e20), "1e+20");
  EXPECT_EQ(format_number(65535.0), "65535");
  EXPECT_EQ(std::stod(format_number(0.1 + 0.2)), 0.1 + 0.2);
}

TEST(JsonSection, ReadsPresentValuesAndKeepsDefaultsForAbsentOnes) {
  const json j = {{"rate", 250.5}, {"n", 7}, {"on", true}, {"name", "arm"}};
  double rate = 0, absent = 3.5;
  int n = 0;
  bool on = false;
  std::string name;
  JsonSection s(j, "loop", {"rate", "n", "on", "name", "absent"});
  s.number("rate", 0, 1000, rate).integer("n", 0, 10, n).boolean("on", on).string("name", 16, name);
  s.number("absent", 0, 10, absent);
  EXPECT_TRUE(s.ok()) << message(s);
  EXPECT_EQ(rate, 250.5);
  EXPECT_EQ(n, 7);
  EXPECT_TRUE(on);
  EXPECT_EQ(name, "arm");
  EXPECT_EQ(absent, 3.5);
}

TEST(JsonSection, NamesUnknownKeysWithTheAllowedList) {
  JsonSection s(keep(json{{"prot", 1}}), "link", {"host", "port"});
  EXPECT_EQ(message(s), "link.prot: unknown key (allowed: host, port)");
  JsonSection top(keep(json{{"lnk", 1}}), "", {"link", "run"});
  EXPECT_EQ(message(top), "lnk: unknown key (allowed: link, run)");
}

TEST(JsonSection, RejectsANonObject) {
  EXPECT_EQ(message(JsonSection(keep(json(5)), "link", {"port"})), "link: must be an object, got 5");
  EXPECT_EQ(message(JsonSection(keep(json::array()), "", {"port"})), "config: must be an object, got []");
}

TEST(JsonSection, RangeErrorsUseOneWordingForNumbersAndIntegers) {
  const json j = {{"port", 70000}, {"alpha", 1.2}, {"jitter", 2.0}, {"osc", 5}};
  int port = 0;
  double alpha = 0, jitter = 0, osc = 0;
  EXPECT_EQ(message(JsonSection(j, "link", {"port", "alpha", "jitter", "osc"}).integer("port", 1, 65535, port)),
            "link.port: must be in [1, 65535], got 70000");
  EXPECT_EQ(message(JsonSection(j, "c", {"port", "alpha", "jitter", "osc"}).number("alpha", 0, 0.99, alpha)),
            "c.alpha: must be in [0, 0.99], got 1.2");
  EXPECT_EQ(message(JsonSection(j, "b", {"port", "alpha", "jitter", "osc"}).number("jitter", 0, 1, jitter)),
            "b.jitter: must be in [0, 1], got 2");
  EXPECT_EQ(message(JsonSection(j, "p", {"port", "alpha", "jitter", "osc"}).number("osc", 20e6, 30e6, osc)),
            "p.osc: must be in [20000000, 30000000], got 5");
  double slew = 0;
  EXPECT_EQ(message(JsonSection(keep(json{{"s", 0}}), "j", {"s"}).number("s", 1e-9, 1000, slew)),
            "j.s: must be in [1e-09, 1000], got 0");
  EXPECT_EQ(port, 0);
  EXPECT_EQ(alpha, 0.0);
}

TEST(JsonSection, TypeErrorsShowTheValueAsWritten) {
  const json j = {{"gain", "high"}, {"frames", 2.5}, {"on", 1}, {"name", 3}, {"one", 1.0}};
  const std::initializer_list<std::string_view> keys = {"gain", "frames", "on", "name", "one"};
  double gain = 0;
  int frames = 0, one = 0;
  bool on = false;
  std::string name;
  EXPECT_EQ(message(JsonSection(j, "c", keys).number("gain", 0, 1, gain)), "c.gain: must be a number, got \"high\"");
  EXPECT_EQ(message(JsonSection(j, "c", keys).integer("frames", 1, 9, frames)),
            "c.frames: must be an integer, got 2.5");
  EXPECT_EQ(message(JsonSection(j, "c", keys).integer("one", 1, 9, one)), "c.one: must be an integer, got 1.0");
  EXPECT_EQ(message(JsonSection(j, "c", keys).boolean("on", on)), "c.on: must be true or false, got 1");
  EXPECT_EQ(message(JsonSection(j, "c", keys).string("name", 9, name)), "c.name: must be a string, got 3");
}

TEST(JsonSection, LongValuesAreCutInMessages) {
  const json j = {{"gain", std::string(100, 'x')}};
  double gain = 0;
  EXPECT_EQ(message(JsonSection(j, "c", {"gain"}).number("gain", 0, 1, gain)),
            "c.gain: must be a number, got \"" + std::string(36, 'x') + "...");
}

TEST(JsonSection, UnsignedIntegersCoverTheFullRange) {
  std::uint64_t seed = 0;
  JsonSection ok(keep(json{{"seed", 18446744073709551615ull}}), "s", {"seed"});
  ok.integer("seed", 0, UINT64_MAX, seed);
  EXPECT_TRUE(ok.ok()) << message(ok);
  EXPECT_EQ(seed, UINT64_MAX);
  EXPECT_EQ(message(JsonSection(keep(json{{"seed", -4}}), "s", {"seed"}).integer("seed", 0, UINT64_MAX, seed)),
            "s.seed: must be in [0, 18446744073709551615], got -4");
  std::int64_t big = 0;
  EXPECT_EQ(message(JsonSection(keep(json{{"n", 18446744073709551615ull}}), "s", {"n"}).integer("n", 0, 10, big)),
            "s.n: must be in [0, 10], got 18446744073709551615");
}

TEST(JsonSection, StringLengthAndEmptiness) {
  std::string s;
  EXPECT_EQ(message(JsonSection(keep(json{{"h", "abcdef"}}), "link", {"h"}).string("h", 4, s)),
            "link.h: must be at most 4 characters, got 6");
  EXPECT_EQ(message(JsonSection(keep(json{{"h", ""}}), "link", {"h"}).string("h", 4, s, Empty::kRejected)),
            "link.h: must not be empty");
  EXPECT_TRUE(JsonSection(keep(json{{"h", ""}}), "link", {"h"}).string("h", 4, s).ok());
}

TEST(JsonSection, ChoicesListTheAllowedNames) {
  enum class B { kSim, kGpiod };
  B b = B::kSim;
  JsonSection good(keep(json{{"backend", "gpiod"}}), "servo", {"backend"});
  good.choice<B>("backend", b, {{"sim", B::kSim}, {"gpiod", B::kGpiod}});
  EXPECT_TRUE(good.ok());
  EXPECT_EQ(b, B::kGpiod);
  EXPECT_EQ(message(JsonSection(keep(json{{"backend", "pwm"}}), "servo", {"backend"})
                        .choice<B>("backend", b, {{"sim", B::kSim}, {"gpiod", B::kGpiod}})),
            "servo.backend: must be one of sim, gpiod, got \"pwm\"");
  std::string level = "info";
  EXPECT_EQ(
      message(
          JsonSection(keep(json{{"log_level", 3}}), "", {"log_level"}).choice("log_level", level, {"info", "warn"})),
      "log_level: must be one of info, warn, got 3");
  EXPECT_EQ(level, "info");
}

TEST(JsonSection, RequiredKeysAreNamedWhenAbsent) {
  std::string model;
  EXPECT_EQ(message(JsonSection(keep(json::object()), "gdino", {"model"}).required("model").string("model", 9, model)),
            "gdino.model: required");
  JsonSection present(keep(json{{"model", "m.pt"}}), "gdino", {"model"});
  present.required("model").string("model", 9, model);
  EXPECT_TRUE(present.ok());
  EXPECT_EQ(model, "m.pt");
  // An absent optional section does not demand its required keys.
  JsonSection root(keep(json::object()), "", {"gdino"});
  (void)root.section("gdino", {"model"}).required("model");
  EXPECT_TRUE(root.ok());
  EXPECT_EQ(message(JsonSection(keep(json::object()), "", {"gdino"}).required("gdino")), "gdino: required");
}

TEST(JsonSection, NestedSectionsNameTheFullPathAndShareTheError) {
  const json j = {{"link", {{"backoff", {{"max", 1}}}}}};
  JsonSection root(j, "", {"link"});
  JsonSection link = root.section("link", {"backoff"});
  JsonSection backoff = link.section("backoff", {"initial_ms", "max_ms"});
  EXPECT_EQ(message(backoff), "link.backoff.max: unknown key (allowed: initial_ms, max_ms)");
  EXPECT_EQ(message(root), "link.backoff.max: unknown key (allowed: initial_ms, max_ms)");
  EXPECT_EQ(backoff.path("max_ms"), "link.backoff.max_ms");
}

TEST(JsonSection, TheFirstErrorWinsAndLaterReadsDoNothing) {
  const json j = {{"a", -1}, {"b", 5}};
  int a = 0, b = 0;
  JsonSection s(j, "x", {"a", "b"});
  s.integer("a", 0, 1, a).integer("b", 0, 10, b);
  EXPECT_EQ(message(s), "x.a: must be in [0, 1], got -1");
  EXPECT_EQ(b, 0);
  s.fail("b", "must be something else");
  EXPECT_EQ(message(s), "x.a: must be in [0, 1], got -1");
}

TEST(JsonSection, ArraysOfNumbersCheckCountAndEachElement) {
  std::vector<double> v = {9};
  EXPECT_EQ(message(JsonSection(keep(json{{"p", {1, 2}}}), "c", {"p"}).numbers("p", 3, 3, -1, 1, v)),
            "c.p: must be an array of 3 numbers, got [1,2]");
  EXPECT_EQ(message(JsonSection(keep(json{{"p", {0, 0.5, "x"}}}), "c", {"p"}).numbers("p", 3, 3, -1, 1, v)),
            "c.p[2]: must be a number, got \"x\"");
  EXPECT_EQ(message(JsonSection(keep(json{{"p", {0, 3}}}), "c", {"p"}).numbers("p", 1, 4, -1, 1, v)),
            "c.p[1]: must be in [-1, 1], got 3");
  EXPECT_EQ(v, std::vector<double>{9});
  JsonSection ok(keep(json{{"p", {0, 0.5}}}), "c", {"p"});
  ok.numbers("p", 0, 4, -1, 1, v);
  EXPECT_TRUE(ok.ok());
  EXPECT_EQ(v, (std::vector<double>{0, 0.5}));
  std::vector<unsigned> lines;
  EXPECT_EQ(
      message(JsonSection(keep(json{{"l", json::array()}}), "g", {"l"}).integers<unsigned>("l", 1, 16, 0, 511, lines)),
      "g.l: must be an array of 1 to 16 integers, got []");
  EXPECT_EQ(message(JsonSection(keep(json{{"l", {1, 600}}}), "g", {"l"}).integers<unsigned>("l", 1, 16, 0, 511, lines)),
            "g.l[1]: must be in [0, 511], got 600");
}

TEST(JsonSection, ArraysOfObjectsUseElementSections) {
  const json j = {{"acts", {{{"name", "a"}}, {{"nam", "b"}}}}};
  JsonSection root(j, "arm", {"acts"});
  const json* acts = root.array("acts", 1, 8, "actuators");
  ASSERT_NE(acts, nullptr);
  for (std::size_t i = 0; i < acts->size(); ++i) {
    (void)root.section_at((*acts)[i], root.path("acts") + "[" + std::to_string(i) + "]", {"name"});
  }
  EXPECT_EQ(message(root), "arm.acts[1].nam: unknown key (allowed: name)");
  JsonSection few(keep(json{{"acts", json::array()}}), "arm", {"acts"});
  EXPECT_EQ(few.array("acts", 1, 8, "actuators"), nullptr);
  EXPECT_EQ(message(few), "arm.acts: must be an array of 1 to 8 actuators, got []");
  JsonSection many(keep(json{{"acts", {1, 2, 3}}}), "arm", {"acts"});
  EXPECT_EQ(many.array("acts", 0, 2, "stations"), nullptr);
  EXPECT_EQ(message(many), "arm.acts: must be an array of at most 2 stations, got [1,2,3]");
}

}  // namespace
}  // namespace grasp::session
