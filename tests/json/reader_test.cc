// qtune/json/reader.h: the one reader of every JSON input. The messages' two shapes (a top-level value:
// "<where>: '<key>' ...", anything else: "<where>: <JSON path>: ..."), the checked conversions and their bounds,
// null against absent, and text from the input kept on one line.
#include "qtune/json/reader.h"

#include <gtest/gtest.h>

#include <string>

#include "../support/message_of.h"
#include "qtune/core/error.h"

namespace qtune::json {
namespace {

using qtune::testing::MessageOf;

const char* const kDoc = R"({"mass": 0.5, "name": "d2", "count": 600, "big": 600.0, "neg": -3,
  "inertia": [1, 2, 3], "sweep": {"events": {"rate_rp": "fast", "deg": 80}}, "off": null,
  "list": [1, "two", {"k": 3}], "A": [[1, 2], [3]], "B": [[1, 2], [3, "x"]]})";

class ReaderTest : public ::testing::Test {
 protected:
  Json doc_ = ParseStrict(kDoc, "f.json");
  Value root_{doc_, "f.json"};
};

TEST_F(ReaderTest, ValuesAreNamedByFileParentPathAndQuotedKey) {
  EXPECT_EQ(root_.Number("mass"), 0.5);
  EXPECT_EQ(MessageOf([&] { (void)root_.Number("name"); }), "f.json: 'name' must be a number, got \"d2\"");
  const Value events = root_.At("sweep").At("events");
  EXPECT_EQ(events.path(), "sweep.events");
  EXPECT_EQ(events.where(), "f.json: sweep.events");
  EXPECT_EQ(events.Number("deg"), 80.0);
  EXPECT_EQ(MessageOf([&] { (void)events.Number("rate_rp"); }),
            "f.json: sweep.events.rate_rp: must be a number, got \"fast\"");
  // Objects: missing and unknown keys name the object's path.
  EXPECT_EQ(MessageOf([&] { (void)events.Number("rate"); }), "f.json: sweep.events: missing key 'rate'");
  EXPECT_EQ(MessageOf([&] { events.OnlyKeys({"deg"}); }),
            "f.json: sweep.events: unknown key 'rate_rp' (expected one of: deg)");
  EXPECT_EQ(MessageOf([&] { root_.At("mass").OnlyKeys({}); }), "f.json: mass: expected a JSON object, got 0.5");
  // Elements of arrays: the path with its subscript.
  const Value list = root_.At("list");
  EXPECT_EQ(list.Element(2).path(), "list[2]");
  EXPECT_EQ(list.Element(2).At("k").path(), "list[2].k");
  EXPECT_EQ(MessageOf([&] { (void)list.Element(1).AsNumber(); }), "f.json: list[1]: must be a number, got \"two\"");
  EXPECT_EQ(MessageOf([&] { (void)list.Element(2).String("k"); }), "f.json: list[2].k: must be a string, got 3");
  EXPECT_EQ(MessageOf([&] { (void)list.Element(3); }), "f.json: 'list' has no element [3]");
}

TEST_F(ReaderTest, NullIsAbsentForHasAndPresentForContains) {
  EXPECT_FALSE(root_.Has("off"));
  EXPECT_TRUE(root_.Contains("off"));
  EXPECT_FALSE(root_.Contains("nothing"));
  EXPECT_EQ(root_.NumberOr("off", 7.0), 7.0);
  EXPECT_FALSE(root_.OptionalNumber("off"));
  EXPECT_FALSE(root_.Find("off"));
  EXPECT_EQ(*root_.OptionalNumber("mass"), 0.5);
  // A null where a number is required is no number.
  EXPECT_EQ(MessageOf([&] { (void)root_.Number("off"); }), "f.json: 'off' must be a number, got null");
}

TEST_F(ReaderTest, IntegersAreWrittenAsIntegersAndRangeChecked) {
  EXPECT_EQ(root_.Integer("count", 1, 1000), 600);
  EXPECT_EQ(root_.Integer("neg", -3, 0), -3);
  EXPECT_EQ(MessageOf([&] { (void)root_.Integer("big", 1, 1000); }),
            "f.json: 'big' must be an integer in [1, 1000], got 600.0");
  EXPECT_EQ(MessageOf([&] { (void)root_.Integer("count", 1, 599); }),
            "f.json: 'count' must be an integer in [1, 599], got 600");
  EXPECT_EQ(MessageOf([&] { (void)root_.Integer("neg", 0, 10); }),
            "f.json: 'neg' must be an integer in [0, 10], got -3");
  // An unsigned value above every long long is out of range, not wrapped.
  const Json huge = ParseStrict(R"({"n": 18446744073709551615})", "h.json");
  EXPECT_NE(MessageOf([&] { (void)Value(huge, "h.json").Integer("n", 0, 100); }).find("must be an integer"),
            std::string::npos);
}

TEST_F(ReaderTest, RangesAndVectors) {
  EXPECT_EQ(root_.Positive("mass"), 0.5);
  EXPECT_EQ(MessageOf([&] { (void)root_.Positive("neg"); }), "f.json: 'neg' must be positive, got -3");
  EXPECT_EQ(MessageOf([&] { (void)root_.NonNegative("neg"); }), "f.json: 'neg' must be >= 0, got -3");
  EXPECT_EQ(MessageOf([&] { (void)root_.NumberIn("mass", 1.0, 2.0); }), "f.json: 'mass' must be in [1, 2], got 0.5");
  EXPECT_EQ(root_.Vector3("inertia"), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(MessageOf([&] { (void)root_.Vector3("list"); }),
            "f.json: 'list' must be an array of 3 numbers, got [1,\"two\",{\"k\":3}]");
  EXPECT_EQ(MessageOf([&] { (void)root_.At("inertia").AsNumbers(2); }),
            "f.json: 'inertia' must be an array of 2 numbers, got [1,2,3]");
}

TEST_F(ReaderTest, MatricesAreRectangularAndNumeric) {
  EXPECT_EQ(MessageOf([&] { (void)root_.At("A").AsMatrix(); }), "f.json: 'A' row 1 does not have 2 entries");
  EXPECT_EQ(MessageOf([&] { (void)root_.At("B").AsMatrix(); }), "f.json: 'B' entry (1, 1) is not a number");
  EXPECT_EQ(MessageOf([&] { (void)root_.At("B").AsMatrix(1); }), "f.json: 'B' is 2 x 2; at most 1 x 1 (dense solvers)");
  const Json m = ParseStrict(R"({"M": [[1, 2], [3, 4]]})", "m.json");
  const Eigen::MatrixXd M = Value(m, "m.json").At("M").AsMatrix();
  ASSERT_EQ(M.rows(), 2);
  EXPECT_EQ(M(1, 0), 3.0) << "row-major";
}

TEST_F(ReaderTest, NamesArePrintableAndBounded) {
  EXPECT_EQ(root_.Name("name"), "d2");
  const Json bad = ParseStrict("{\"name\": \"a\\nb\", \"empty\": \"\", \"long\": \"abcdef\"}", "n.json");
  const Value v(bad, "n.json");
  EXPECT_EQ(MessageOf([&] { (void)v.Name("name"); }), "n.json: 'name' must not contain control characters");
  EXPECT_EQ(MessageOf([&] { (void)v.Name("empty"); }), "n.json: 'empty' must not be empty");
  EXPECT_EQ(MessageOf([&] { (void)v.Name("long", 5); }), "n.json: 'long' longer than 5 characters");
}

TEST(Reader, KeysAndValuesFromTheFileStayOnOneLine) {
  const Json doc = ParseStrict("{\"ke\\ny\": {\"x\": 1}, \"v\": \"line\\nbreak\"}", "k.json");
  const Value v(doc, "k.json");
  EXPECT_EQ(MessageOf([&] { v.OnlyKeys({"v"}); }), "k.json: unknown key 'ke\\ny' (expected one of: v)");
  EXPECT_EQ(MessageOf([&] { (void)v.At("ke\ny").String("x"); }), "k.json: ke\\ny.x: must be a string, got 1");
  EXPECT_EQ(MessageOf([&] { (void)v.Number("v"); }), "k.json: 'v' must be a number, got \"line\\nbreak\"");
  EXPECT_EQ(MessageOf([&] { (void)Value(doc, "k.json").At("v").AsInteger(0, 1); }).find('\n'), std::string::npos);
}

TEST(Reader, TheParserIsStrict) {
  EXPECT_EQ(MessageOf([] { (void)ParseStrict(R"({"a": 1, "a": 2})", "d.json"); }),
            "d.json: key 'a' appears twice in one object");
  EXPECT_EQ(MessageOf([] { (void)ParseStrict(std::string("{}\0{}", 5), "z.json"); }),
            "z.json: a NUL byte at offset 2 (not a JSON text)");
  std::string deep(2 * kMaxDepth, '[');
  deep += std::string(2 * kMaxDepth, ']');
  EXPECT_EQ(MessageOf([&] { (void)ParseStrict(deep, "deep.json"); }), "deep.json: JSON nested deeper than 64 levels");
  EXPECT_NE(MessageOf([] { (void)ParseStrict(R"({"x": 1e999})", "e.json"); }).find("e.json: malformed JSON"),
            std::string::npos);
  EXPECT_EQ(MessageOf([] { (void)ReadInputFile("/nonexistent/qtune.json", "--spec x"); }), "--spec x: cannot open file");
  EXPECT_EQ(MessageOf([] { (void)ReadInputFile("/", "dir"); }), "dir: is a directory, not a file");
}

TEST(Reader, EchoIsCompactAndCut) {
  EXPECT_EQ(Echo(Json::parse(R"({"a": [1, 2]})")), R"({"a":[1,2]})");
  const std::string long_text = Echo(Json(std::string(200, 'x')));
  EXPECT_EQ(long_text.size(), 63u) << long_text;
  EXPECT_EQ(long_text.substr(60), "...");
}

}  // namespace
}  // namespace qtune::json
