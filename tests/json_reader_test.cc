// The strict JSON reader: syntax, duplicate keys, numbers beyond a double and
// NUL bytes refused with the file and the field; every typed accessor's
// refusal names the field path and says what was expected and what was
// given; defaults when a key is absent; unknown keys are errors.
#include "datasets/io/json_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "models/base/errors.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::ScratchDir;
using test::WriteFile;

// The message of the InputError `f` throws ("" when it throws none).
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The message of reading `text` as the file opt.json in a scratch folder.
std::string FileError(const std::string& text) {
  const auto file = ScratchDir("file") / "opt.json";
  WriteFile(file, text);
  return ErrorOf([&] { ReadJsonFile(file); });
}

// The message of parsing `text` as job.json.
std::string ParseErrorOf(const std::string& text) {
  return ErrorOf([&] { ParseJsonText(text, "job.json"); });
}

#define EXPECT_HAS(text, part) EXPECT_NE((text).find(part), std::string::npos) << (text)

TEST(JsonReader, ReadsAFileAndNamesItInSyntaxErrors) {
  const auto dir = ScratchDir("read");
  WriteFile(dir / "ok.json", R"({"a": [1, 2.5], "b": {"c": "x"}})");
  const nlohmann::json j = ReadJsonFile(dir / "ok.json");
  EXPECT_EQ(j["a"][1].get<double>(), 2.5);
  EXPECT_EQ(j["b"]["c"].get<std::string>(), "x");

  const std::string e = FileError("{\"a\": 1,\n \"b\": }");
  EXPECT_HAS(e, "opt.json: malformed JSON: ");
  EXPECT_HAS(e, "line 2");
  EXPECT_EQ(e.find("[json.exception"), std::string::npos) << e;  // without the library's tag
  EXPECT_HAS(ErrorOf([&] { ReadJsonFile(dir / "missing.json"); }), "missing.json: no such file");
  EXPECT_HAS(ErrorOf([&] { ReadJsonFile(dir); }), "expected a regular file");
}

TEST(JsonReader, NanAndInfinityAreNotJson) {
  for (const char* text : {R"({"x": NaN})", R"({"x": Infinity})", R"({"x": -inf})", R"({"x": nan})"}) {
    EXPECT_HAS(FileError(text), "opt.json: malformed JSON") << text;
  }
}

TEST(JsonReader, ANumberBeyondADoubleNamesTheField) {
  const std::string e = ParseErrorOf(R"({"solver": {"loss": {"scale": 1e400}}})");
  EXPECT_HAS(e, "job.json: solver.loss.scale: ");
  EXPECT_HAS(e, "out of the range of a double");
  EXPECT_HAS(ParseErrorOf(R"({"d": [{"x": [0, -1e999]}]})"), "job.json: d[0].x");
}

TEST(JsonReader, AKeyGivenTwiceNamesItsPath) {
  EXPECT_HAS(ParseErrorOf(R"({"solver": {"max_iterations": 10, "max_iterations": 20}})"),
             "job.json: solver.max_iterations: key given twice in one object");
  EXPECT_HAS(ParseErrorOf(R"({"datasets": [{"b": 1}, {"a": 1, "b": 1, "b": 2}]})"),
             "job.json: datasets[1].b: key given twice");
  EXPECT_HAS(ParseErrorOf(R"({"x": 1, "x": 1})"), "job.json: x: key given twice");
  // The same key in two objects is no duplicate.
  EXPECT_EQ(ParseErrorOf(R"({"a": {"x": 1}, "b": {"x": 1}, "c": [{"x": 1}, {"x": 2}]})"), "");
}

TEST(JsonReader, DeepNestingAndNulBytesAreRefused) {
  const std::string deep = std::string(65, '[') + std::string(65, ']');
  EXPECT_HAS(ParseErrorOf(deep), "job.json: nested deeper than 64 levels");
  EXPECT_EQ(ParseErrorOf(std::string(64, '[') + std::string(64, ']')), "");
  EXPECT_HAS(ParseErrorOf(R"({"a": {"b": ["ok", "x\u0000y"]}})"), "job.json: a.b[1]: holds a NUL byte");
  // A NUL in a key is shown escaped, so that the message goes on past it.
  EXPECT_HAS(ParseErrorOf(R"({"a": {"k\u0000": 1}})"), "job.json: a.k\\u0000: holds a NUL byte");
}

TEST(JsonReader, AnObjectIsRequiredWhereOneIsRead) {
  const nlohmann::json a = nlohmann::json::array({1, 2});
  EXPECT_HAS(ErrorOf([&] { JsonObject(a, "f.json", ""); }), "f.json: top level: expected an object, got array [1,2]");
  const nlohmann::json j = nlohmann::json::parse(R"({"solver": 3, "datasets": [{"kind": "x"}, 7]})");
  JsonObject top(j, "f.json", "");
  EXPECT_EQ(top.Location(), "f.json: top level");
  EXPECT_HAS(ErrorOf([&] { top.Object("solver"); }), "f.json: solver: expected an object, got number 3");
  EXPECT_HAS(ErrorOf([&] { top.Objects("datasets"); }), "f.json: datasets[1]: expected an object, got number 7");
  EXPECT_HAS(ErrorOf([&] { top.Objects("solver"); }), "f.json: solver: expected an array of objects");
}

TEST(JsonReader, NestedFieldsAreNamedByTheirPath) {
  const nlohmann::json j = nlohmann::json::parse(R"({"datasets": [{"kind": "a"}, {"loss": {"scale": "big"}}]})");
  JsonObject top(j, "job.json", "");
  std::vector<JsonObject> datasets = top.Objects("datasets");
  ASSERT_EQ(datasets.size(), 2u);
  EXPECT_EQ(datasets[1].path(), "datasets[1]");
  EXPECT_EQ(datasets[1].Location(), "job.json: datasets[1]");
  JsonObject loss = datasets[1].Object("loss");
  EXPECT_EQ(loss.path(), "datasets[1].loss");
  EXPECT_HAS(ErrorOf([&] { loss.Number("scale"); }),
             "job.json: datasets[1].loss.scale: expected a number, got string \"big\"");
  EXPECT_EQ(datasets[0].String("kind"), "a");
}

TEST(JsonReader, NumbersAreFiniteAndInTheirRange) {
  const nlohmann::json j = {{"x", 0.5},
                            {"zero", 0},
                            {"big", 20},
                            {"tiny", 1e-12},
                            {"s", "1"},
                            {"nan", std::nan("")},
                            {"inf", std::numeric_limits<double>::infinity()}};
  JsonObject o(j, "o.json", "solver");
  EXPECT_EQ(o.Number("x"), 0.5);
  EXPECT_EQ(o.Number("absent", 3.25), 3.25);
  EXPECT_HAS(ErrorOf([&] { o.Number("absent"); }), "o.json: solver.absent: missing required field");
  EXPECT_HAS(ErrorOf([&] { o.Number("s"); }), "o.json: solver.s: expected a number, got string \"1\"");
  // Values built in memory (not read from text) may be NaN or infinite.
  EXPECT_HAS(ErrorOf([&] { o.Number("nan"); }), "o.json: solver.nan: expected a finite number");
  EXPECT_HAS(ErrorOf([&] { o.Number("inf"); }), "o.json: solver.inf: expected a finite number");
  EXPECT_HAS(ErrorOf([&] { o.NumberIn("nan", -1, 1, "m"); }), "solver.nan: expected a finite number");

  EXPECT_EQ(o.NumberIn("x", 0, 1, "m"), 0.5);
  EXPECT_EQ(o.NumberIn("zero", 0, 1, "m"), 0.0);  // the bounds are in
  EXPECT_EQ(o.NumberIn("absent", 0.25, 0, 1, "m"), 0.25);
  EXPECT_HAS(ErrorOf([&] { o.NumberIn("big", 0, 10, "m"); }),
             "o.json: solver.big: expected a number in [0, 10 m], got number 20");

  EXPECT_EQ(o.Positive("x", 1, "rad"), 0.5);
  EXPECT_EQ(o.Positive("absent", 2.0, 10, "rad"), 2.0);
  EXPECT_HAS(ErrorOf([&] { o.Positive("zero", 10, "m"); }),
             "o.json: solver.zero: expected a positive number up to 10 m, got number 0");
  EXPECT_HAS(ErrorOf([&] { o.Positive("big", 10, "m"); }), "up to 10 m, got number 20");

  EXPECT_EQ(o.Sigma("x", 1, "m"), 0.5);
  EXPECT_HAS(ErrorOf([&] { o.Sigma("tiny", 1, "m"); }), "o.json: solver.tiny: below 1e-9");
  EXPECT_HAS(ErrorOf([&] { o.Sigma("zero", 1, "m"); }), "expected a positive number");
}

TEST(JsonReader, IntegersHaveNoFractionNoOverflowAndARange) {
  const nlohmann::json j = nlohmann::json::parse(
      R"({"n": 7, "neg": -3, "frac": 1.5, "whole_float": 3.0, "huge": 18446744073709551615, "over": 2147483648,
          "s": "7"})");
  JsonObject o(j, "o.json", "");
  EXPECT_EQ(o.Int("n", 1, 10), 7);
  EXPECT_EQ(o.Int("neg", -5, 5), -3);
  EXPECT_EQ(o.Int("absent", 4, 1, 10), 4);
  EXPECT_HAS(ErrorOf([&] { o.Int("neg", 0, 10); }), "o.json: neg: expected an integer in [0, 10], got number -3");
  EXPECT_HAS(ErrorOf([&] { o.Int("n", 8, 10); }), "o.json: n: expected an integer in [8, 10], got number 7");
  EXPECT_HAS(ErrorOf([&] { o.Int("frac", 0, 10); }), "o.json: frac: expected an integer in [0, 10], got number 1.5");
  EXPECT_HAS(ErrorOf([&] { o.Int("whole_float", 0, 10); }), "o.json: whole_float: expected an integer");
  EXPECT_HAS(ErrorOf([&] { o.Int("huge", 0, 1000000000); }), "got number 18446744073709551615");
  EXPECT_HAS(ErrorOf([&] { o.Int("over", 0, std::numeric_limits<int>::max()); }), "got number 2147483648");
  EXPECT_HAS(ErrorOf([&] { o.Int("s", 0, 10); }), "got string \"7\"");
  EXPECT_HAS(ErrorOf([&] { o.Int("absent", 0, 10); }), "o.json: absent: missing required field");
}

TEST(JsonReader, BooleansStringsChoicesAndArrays) {
  const nlohmann::json j = nlohmann::json::parse(
      R"({"b": true, "yes": "yes", "s": "dogleg", "n": 3, "v": [1, 2.5, -3], "short": [1, 2], "mixed": [1, "x", 3],
          "names": ["a", "b"], "bad_names": ["a", 1]})");
  JsonObject o(j, "o.json", "solver");
  EXPECT_TRUE(o.Bool("b", false));
  EXPECT_FALSE(o.Bool("absent", false));
  EXPECT_HAS(ErrorOf([&] { o.Bool("yes", false); }), "o.json: solver.yes: expected true or false, got string \"yes\"");

  EXPECT_EQ(o.String("s"), "dogleg");
  EXPECT_EQ(o.String("absent", "lm"), "lm");
  EXPECT_HAS(ErrorOf([&] { o.String("n"); }), "o.json: solver.n: expected a string, got number 3");

  EXPECT_EQ(o.Choice("s", "lm", {"lm", "dogleg"}), "dogleg");
  EXPECT_EQ(o.Choice("absent", "lm", {"lm", "dogleg"}), "lm");
  EXPECT_HAS(ErrorOf([&] {
               o.Choice("s", "lm", {"lm", "levenberg"});
             }),
             "o.json: solver.s: expected one of [lm, levenberg], got \"dogleg\"");

  EXPECT_EQ(o.Numbers("v", 3), (std::vector<double>{1, 2.5, -3}));
  EXPECT_EQ(o.Numbers("short", -1), (std::vector<double>{1, 2}));
  EXPECT_HAS(ErrorOf([&] { o.Numbers("short", 3); }),
             "o.json: solver.short: expected an array of 3 numbers, got array [1,2]");
  EXPECT_HAS(ErrorOf([&] { o.Numbers("mixed", -1); }), "o.json: solver.mixed: expected an array of numbers");
  EXPECT_HAS(ErrorOf([&] { o.Numbers("n", -1); }), "expected an array of numbers, got number 3");

  EXPECT_EQ(o.Strings("names"), (std::vector<std::string>{"a", "b"}));
  EXPECT_HAS(ErrorOf([&] { o.Strings("bad_names"); }), "o.json: solver.bad_names: expected an array of strings");
}

TEST(JsonReader, AnUnreadKeyIsAnErrorNamingItAndTheKnownKeys) {
  const nlohmann::json j = nlohmann::json::parse(R"({"max_iterations": 5, "max_iteration": 10})");
  JsonObject o(j, "job.json", "solver");
  EXPECT_EQ(o.Int("max_iterations", 1, 100), 5);
  o.Has("linear_solver");  // asked for but absent: still a known key
  const std::string e = ErrorOf([&] { o.Finish(); });
  EXPECT_HAS(e, "job.json: solver.max_iteration: unknown key (known keys here: linear_solver, max_iterations)");
  o.Has("max_iteration");
  EXPECT_EQ(ErrorOf([&] { o.Finish(); }), "");

  JsonObject top(j, "job.json", "");
  EXPECT_HAS(ErrorOf([&] {
               top.CheckKeys({"max_iterations", "seed"});
             }),
             "job.json: max_iteration: unknown key (known keys here: max_iterations, seed)");
  EXPECT_EQ(ErrorOf([&] { top.CheckKeys({"max_iteration", "max_iterations"}); }), "");
  EXPECT_EQ(top.Keys(), (std::vector<std::string>{"max_iteration", "max_iterations"}));
}

TEST(JsonReader, DescribeGivesTheTypeAndAShortText) {
  EXPECT_EQ(Describe(nlohmann::json(3)), "number 3");
  EXPECT_EQ(Describe(nlohmann::json("x")), "string \"x\"");
  EXPECT_EQ(Describe(nlohmann::json(nullptr)), "null null");
  const std::string d = Describe(nlohmann::json(std::string(100, 'a')));
  EXPECT_EQ(d, "string \"" + std::string(56, 'a') + "...");  // the text cut at 57 characters, then "..."
}

TEST(JsonReader, WritesJsonAndReplacesBytesThatAreNotUtf8) {
  const auto dir = ScratchDir("write");
  const nlohmann::json j = {{"path", std::string("a\xff") + "b"}, {"n", 1}};
  WriteJsonFile(dir / "out.json", j);
  const std::string text = test::ReadText(dir / "out.json");
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(ReadJsonFile(dir / "out.json")["path"].get<std::string>(),
            "a\xEF\xBF\xBD"
            "b");  // U+FFFD
  EXPECT_EQ(JsonText(j),
            "{\"n\":1,\"path\":\"a\xEF\xBF\xBD"
            "b\"}");
  // A write that fails is not bad input: a runtime_error with the reason.
  try {
    WriteTextFile(dir / "no" / "such" / "x.json", "{}");
    ADD_FAILURE() << "no error";
  } catch (const InputError&) {
    ADD_FAILURE() << "an InputError";
  } catch (const std::runtime_error& e) {
    EXPECT_HAS(std::string(e.what()), "x.json: cannot write file: No such file or directory");
  }
}

}  // namespace
}  // namespace calib
