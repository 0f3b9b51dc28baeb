// The campaign of `mrtasim sweep` (core/src/engine/sweep_spec.hpp): --vary lists and
// ranges, the --where expression, and the expansion into points with --zip.
#include <doctest/doctest.h>

#include <optional>
#include <string>
#include <vector>

#include "sweep_spec.hpp"

using namespace mrta::sweep;

namespace {

// The toml texts of the values of `argument`.
std::vector<std::string> tomls(const std::string& argument) {
  std::vector<std::string> out;
  for (const Value& value : parse_vary(argument).values) {
    out.push_back(value.toml);
  }
  return out;
}

std::vector<std::string> displays(const std::string& argument) {
  std::vector<std::string> out;
  for (const Value& value : parse_vary(argument).values) {
    out.push_back(value.display);
  }
  return out;
}

Value number(double number, std::string text) {
  Value value;
  value.toml = text;
  value.display = std::move(text);
  value.number = number;
  return value;
}

Value string(const std::string& text) {
  Value value;
  value.toml = "\"" + text + "\"";
  value.display = text;
  return value;
}

Value boolean(bool truth) {
  Value value;
  value.toml = truth ? "true" : "false";
  value.display = value.toml;
  value.boolean = truth;
  return value;
}

// Evaluates `expression` over keys a, b, s, t, f, flag with the given values.
const std::vector<std::string> kKeys = {"a", "b", "s", "t", "flag", "x.y"};

bool where(const std::string& expression, double a = 3, double b = 4, const std::string& s = "area",
           const std::string& t = "all", bool flag = true, double xy = 10) {
  const Value va = number(a, "a");
  const Value vb = number(b, "b");
  const Value vs = string(s);
  const Value vt = string(t);
  const Value vflag = boolean(flag);
  const Value vxy = number(xy, "xy");
  return Condition::parse(expression, kKeys).evaluate({&va, &vb, &vs, &vt, &vflag, &vxy});
}

// The points as "k=v k=v" lines (display values).
std::vector<std::string> lines(const std::vector<Point>& points) {
  std::vector<std::string> out;
  for (const Point& point : points) {
    std::string line;
    for (const auto& [key, value] : point.assignments) {
      line += (line.empty() ? "" : " ") + key + "=" + value.display;
    }
    out.push_back(line);
  }
  return out;
}

std::vector<Axis> parse_axes(const std::vector<std::string>& arguments) {
  std::vector<Axis> axes;
  axes.reserve(arguments.size());
  for (const std::string& argument : arguments) {
    axes.push_back(parse_vary(argument));
  }
  return axes;
}

std::optional<Condition> condition_for(const std::vector<Axis>& axes, const std::string& text) {
  std::vector<std::string> keys;
  keys.reserve(axes.size());
  for (const Axis& axis : axes) {
    keys.push_back(axis.key);
  }
  return Condition::parse(text, keys);
}

}  // namespace

TEST_CASE("sweep spec: lists of integers, floats and booleans") {
  const Axis robots = parse_vary("robots=7,14,20");
  CHECK(robots.key == "robots");
  REQUIRE(robots.values.size() == 3);
  CHECK(robots.values[0].toml == "7");
  CHECK(robots.values[0].display == "7");
  CHECK(robots.values[0].number == 7.0);
  CHECK_FALSE(robots.values[0].boolean);
  CHECK(robots.values[2].number == 20.0);

  // Floats keep their text; spaces around elements are trimmed.
  const Axis rate = parse_vary("dqn.learning_rate= 1e-4 , 0.5,2.5E3");
  CHECK(rate.key == "dqn.learning_rate");
  CHECK(tomls("dqn.learning_rate= 1e-4 , 0.5,2.5E3") ==
        std::vector<std::string>{"1e-4", "0.5", "2.5E3"});
  CHECK(rate.values[0].number == doctest::Approx(1e-4));
  CHECK(rate.values[2].number == 2500.0);

  const Axis flag = parse_vary("trace.enabled=true,false");
  REQUIRE(flag.values.size() == 2);
  CHECK(flag.values[0].boolean == true);
  CHECK(flag.values[1].boolean == false);
  CHECK(flag.values[1].display == "false");
  CHECK(flag.values[1].toml == "false");
  CHECK_FALSE(flag.values[0].number);

  // A single value is a list of one; keys may hold '-' and digits.
  CHECK(tomls("my-plugin.n2=5") == std::vector<std::string>{"5"});
}

TEST_CASE("sweep spec: an integer past the TOML range is a decimal string and a number") {
  // 64-bit seeds from 2^63 up: `seed` takes them as decimal strings.
  const Axis seeds = parse_vary("seed=1,18446744073709551615");
  REQUIRE(seeds.values.size() == 2);
  CHECK(seeds.values[0].toml == "1");
  CHECK(seeds.values[1].toml == "\"18446744073709551615\"");
  CHECK(seeds.values[1].display == "18446744073709551615");
  CHECK(seeds.values[1].number == doctest::Approx(1.8446744073709552e19));
  // Past 2^64 - 1 (or signed) it stays a plain string.
  const Axis past = parse_vary("seed=18446744073709551616,-9223372036854775809");
  CHECK_FALSE(past.values[0].number);
  CHECK_FALSE(past.values[1].number);
}

TEST_CASE("sweep spec: lists of strings, quoted and bare") {
  // Quoted TOML strings: toml as given, display the content.
  const Axis quoted = parse_vary(R"(transfer.range="area",'all')");
  REQUIRE(quoted.values.size() == 2);
  CHECK(quoted.values[0].toml == R"("area")");
  CHECK(quoted.values[0].display == "area");
  CHECK(quoted.values[1].toml == "'all'");
  CHECK(quoted.values[1].display == "all");
  CHECK_FALSE(quoted.values[0].number);
  CHECK_FALSE(quoted.values[0].boolean);

  // Bare strings (not TOML) become TOML basic strings, as --set takes them.
  const Axis bare = parse_vary("transfer.range=area,all");
  CHECK(bare.values[0].toml == R"("area")");
  CHECK(bare.values[0].display == "area");
  CHECK(bare.values[1].toml == R"("all")");
  // Backslashes and quotes inside are escaped.
  const Axis odd = parse_vary(R"(name=a\b)");
  CHECK(odd.values[0].toml == R"("a\\b")");
  CHECK(odd.values[0].display == R"(a\b)");
  // A comma inside a quoted string does not split.
  CHECK(displays(R"(name="a,b",c)") == std::vector<std::string>{"a,b", "c"});
  // A bare string with ".." that does not start like a number is no range.
  CHECK(displays("name=foo..bar") == std::vector<std::string>{"foo..bar"});
}

TEST_CASE("sweep spec: arrays and inline tables keep their inner commas") {
  const Axis axis = parse_vary("tasks.sizes=[1,2,3], [4, 5],{ a = 1, b = [2,3] }");
  REQUIRE(axis.values.size() == 3);
  CHECK(axis.values[0].toml == "[1,2,3]");
  CHECK(axis.values[0].display == "[1,2,3]");
  CHECK_FALSE(axis.values[0].number);
  CHECK(axis.values[1].toml == "[4, 5]");
  CHECK(axis.values[2].toml == "{ a = 1, b = [2,3] }");
  CHECK(tomls(R"(k=["x,y", "]"],[])") == std::vector<std::string>{R"(["x,y", "]"])", "[]"});
}

TEST_CASE("sweep spec: integer ranges") {
  CHECK(tomls("tasks.max_per_cycle=8..20:4") == std::vector<std::string>{"8", "12", "16", "20"});
  CHECK(tomls("tasks.max_per_cycle=8..19:4") == std::vector<std::string>{"8", "12", "16"});
  const Axis unit = parse_vary("robots=8..20");
  REQUIRE(unit.values.size() == 13);
  for (std::size_t i = 0; i < unit.values.size(); ++i) {
    CHECK(unit.values[i].toml == std::to_string(8 + i));
    CHECK(unit.values[i].number == static_cast<double>(8 + i));
  }
  CHECK(tomls("k=-3..3:3") == std::vector<std::string>{"-3", "0", "3"});
  CHECK(tomls("k=5..5") == std::vector<std::string>{"5"});
  // Integer START and STEP give integers even with a float STOP (header).
  CHECK(tomls("k=1..3.5") == std::vector<std::string>{"1", "2", "3"});
}

TEST_CASE("sweep spec: float ranges") {
  const Axis axis = parse_vary("p=0.1..0.5:0.1");
  CHECK(tomls("p=0.1..0.5:0.1") == std::vector<std::string>{"0.1", "0.2", "0.3", "0.4", "0.5"});
  REQUIRE(axis.values.size() == 5);
  CHECK(axis.values[2].number == 0.3);  // the value of the text, not 0.1 + 2 * 0.1
  // A float START or STEP makes floats, always TOML floats ("1.0", not "1").
  CHECK(tomls("p=0..2:0.5") == std::vector<std::string>{"0.0", "0.5", "1.0", "1.5", "2.0"});
  // 0.3 / 0.1 is 2.9999999999999996 in doubles: STOP is still reached.
  CHECK(tomls("p=0..0.3:0.1") == std::vector<std::string>{"0.0", "0.1", "0.2", "0.3"});
  CHECK(tomls("p=0.5..3") == std::vector<std::string>{"0.5", "1.5", "2.5"});
  CHECK(tomls("p=1e-5..3e-5:1e-5") == std::vector<std::string>{"1e-05", "2e-05", "3e-05"});
  CHECK(tomls("p=-0.5..0.5:0.5") == std::vector<std::string>{"-0.5", "0.0", "0.5"});
}

TEST_CASE("sweep spec: geometric and log ranges") {
  const Axis geometric = parse_vary("dqn.learning_rate=1e-4..1e-1:*10");
  CHECK(tomls("dqn.learning_rate=1e-4..1e-1:*10") ==
        std::vector<std::string>{"0.0001", "0.001", "0.01", "0.1"});
  REQUIRE(geometric.values.size() == 4);
  CHECK(geometric.values[3].number == 0.1);
  CHECK(tomls("k=0.5..5:*2") == std::vector<std::string>{"0.5", "1.0", "2.0", "4.0"});
  // Integer START and FACTOR give integers.
  CHECK(tomls("robots=2..40:*2") == std::vector<std::string>{"2", "4", "8", "16", "32"});

  CHECK(tomls("k=1..100:log3") == std::vector<std::string>{"1.0", "10.0", "100.0"});
  const Axis log = parse_vary("k=0.001..1:log4");
  CHECK(tomls("k=0.001..1:log4") == std::vector<std::string>{"0.001", "0.01", "0.1", "1.0"});
  CHECK(log.values.front().number == 0.001);
  CHECK(log.values.back().number == 1.0);
  CHECK(tomls("k=2..3:log2") == std::vector<std::string>{"2.0", "3.0"});
}

TEST_CASE("sweep spec: --vary errors") {
  CHECK_THROWS_WITH_AS(parse_vary("robots"), "--vary 'robots': expected KEY=VALUES", SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("robots="), "--vary 'robots=': no values", SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("=1,2"), "--vary '=1,2': no key", SpecError);
  CHECK_THROWS_WITH_AS(
      parse_vary("a..b=1"),
      "--vary 'a..b=1': 'a..b' is not a scenario key (dotted names of letters, digits, _ and -)",
      SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("2robots=1"), doctest::Contains("is not a scenario key"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("a.=1"), doctest::Contains("'a.' is not a scenario key"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("robots=7,,14"), "--vary 'robots=7,,14': empty value 2",
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("robots=7,14,"), doctest::Contains("empty value 3"), SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("robots=7,14,7"), doctest::Contains("7 is given twice"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary(R"(r=area,"area")"), doctest::Contains("twice"), SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=[1,2"), doctest::Contains("unterminated '['"), SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k={a=[1}"), doctest::Contains("unmatched '}'"), SpecError);
  CHECK_THROWS_WITH_AS(parse_vary(R"(k="abc,d)"), doctest::Contains("unterminated string"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k='abc"), doctest::Contains("unterminated string"), SpecError);
  // SpecError is a ScenarioError.
  CHECK_THROWS_AS(parse_vary("robots"), mrta::ScenarioError);
}

TEST_CASE("sweep spec: values written differently that are the same point are refused") {
  // `robots=7,+7` made two points that ran the same scenario.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"robots=7,14,+7", "values 7 and +7"},
      {"robots=7,7.0", "values 7 and 7.0"},
      {"g=0.5,5e-1", "values 0.5 and 5e-1"},
      {"g=0.0,-0.0", "values 0.0 and -0.0"},
      {"r=area,'area'", "values \"area\" and 'area'"},
      {"r='area',\"area\"", "values 'area' and \"area\""},
      {"p=[0.5,0.5],[0.5, 0.5]", "values [0.5,0.5] and [0.5, 0.5]"},
      {"t={a=1},{ a = 1 }", "values {a=1} and { a = 1 }"},
  };
  for (const auto& [argument, values] : cases) {
    CAPTURE(argument);
    CHECK_THROWS_WITH_AS(
        parse_vary(argument),
        ("--vary '" + argument + "': " + values + " are the same point (duplicates are refused)")
            .c_str(),
        SpecError);
  }
  // Different values stay apart: integers past 2^53 exactly, strings by content.
  CHECK(parse_vary("n=9007199254740993,9007199254740992").values.size() == 2);
  CHECK(parse_vary("r=area,Area,'area '").values.size() == 3);
  CHECK(parse_vary("f=true,false").values.size() == 2);
  CHECK(parse_vary("v=1,\"1\"").values.size() == 2);  // a number and a string
}

TEST_CASE("sweep spec: range errors") {
  CHECK_THROWS_WITH_AS(parse_vary("tasks.max_per_cycle=8..20:0"),
                       "--vary 'tasks.max_per_cycle=8..20:0': the step must be > 0", SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=8..20:-2"), doctest::Contains("the step must be > 0"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=0.1..0.5:-0.1"), doctest::Contains("the step must be > 0"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=20..8"),
                       doctest::Contains("--vary 'k=20..8': the stop is below the start"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=1..100:*1"), doctest::Contains("the factor must be > 1"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=1..100:*0.5"), doctest::Contains("the factor must be > 1"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=0..100:*10"), doctest::Contains("the start must be > 0"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=-1..100:*10"), doctest::Contains("the start must be > 0"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=1..100:log1"), doctest::Contains("N >= 2"), SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=0..100:log3"), doctest::Contains("the start must be > 0"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=5..5:log3"), doctest::Contains("above the start"), SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=1..100:logx"), doctest::Contains("'logx' is not logN"),
                       SpecError);
  // Malformed numbers.
  CHECK_THROWS_WITH_AS(parse_vary("k=1..x"), doctest::Contains("the stop 'x' is not a number"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=1.5.3..4"),
                       doctest::Contains("the start '1.5.3' is not a number"), SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=.5..1"), doctest::Contains("the start '.5' is not a number"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=1..5:abc"),
                       doctest::Contains("the step 'abc' is not a number"), SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=1..5:1e"), doctest::Contains("the step '1e' is not a number"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=1.."), doctest::Contains("the range has no stop"), SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=99999999999999999999..1"),
                       doctest::Contains("is out of range"), SpecError);
  // More values than kMaxPoints.
  CHECK_THROWS_WITH_AS(parse_vary("k=0..2000000"),
                       "--vary 'k=0..2000000': the range has 2000001 values, more than the limit "
                       "of 1000000",
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=0..1:1e-9"), doctest::Contains("more than the limit"),
                       SpecError);
  CHECK_THROWS_WITH_AS(parse_vary("k=1..2:log2000000"), doctest::Contains("more than the limit"),
                       SpecError);
  // Counts past 64 bits or the integer range: the count, not "no values"
  // or "the stop is out of range".
  const auto too_many = [](const std::string& range, const std::string& count) {
    CAPTURE(range);
    CHECK_THROWS_WITH_AS(parse_vary("k=" + range),
                         ("--vary 'k=" + range + "': the range has " + count +
                          " values, more than the limit of 1000000")
                             .c_str(),
                         SpecError);
  };
  too_many("-9223372036854775808..9223372036854775807", "18446744073709551616");
  too_many("-9223372036854775807..9223372036854775807", "18446744073709551615");
  too_many("0..9223372036854775807", "9223372036854775808");
  too_many("0..9223372036854775807:2", "4611686018427387904");
  too_many("0..1e300", "about 1e+300");
  too_many("0..1e300:7", "about 1.43e+299");
  too_many("1..2:1e-300", "about 1e+300");
  too_many("1..1e300:*1.0000001", "6907755621");
  too_many("1..2:log99999999999999999999999", "99999999999999999999999");
  CHECK_THROWS_WITH_AS(parse_vary("k=-1e308..1e308:1"),
                       "--vary 'k=-1e308..1e308:1': the range has more values than a double can "
                       "count (over 1.8e308), the limit is 1000000",
                       SpecError);
  CHECK(parse_vary("k=1..1000000").values.size() == kMaxPoints);
  // Steps finer than the 12 digits shown would repeat values.
  CHECK_THROWS_WITH_AS(parse_vary("k=1..1.000000000001:1e-14"), doctest::Contains("twice"),
                       SpecError);
}

TEST_CASE("sweep spec: --where precedence and arithmetic") {
  // a = 3, b = 4
  CHECK(where("a + b * 2 == 11"));  // * before +
  CHECK(where("(a + b) * 2 == 14"));
  CHECK(where("a - b - 1 == -2"));  // left associative
  CHECK(where("b / 2 / 2 == 1"));
  CHECK(where("b % 3 == 1"));
  CHECK(where("7.5 % 2 == 1.5"));  // fmod
  CHECK(where("-a == -3"));
  CHECK(where("- -a == 3"));
  CHECK(where("a < b and b < 5"));
  CHECK(where("a > b or b == 4"));
  CHECK(where("true or false and false"));  // and binds tighter than or
  CHECK_FALSE(where("(true or false) and false"));
  CHECK(where("not a > b"));  // not (a > b)
  CHECK(where("!false && !(a == 4)"));
  CHECK_FALSE(where("not true || false"));
  CHECK(where("a >= 3 && a <= 3 && a != 4"));
  CHECK(where("1e1 == x.y"));    // dotted names
  CHECK(where("x.y - a == 7"));  // '-' is an operator, not part of a name
  CHECK(where("flag"));
  CHECK_FALSE(where("flag", 3, 4, "area", "all", false));
  CHECK(where("flag == true"));
  CHECK(where("a<b&&b>a"));  // no spaces needed
}

TEST_CASE("sweep spec: --where strings and short-circuit") {
  CHECK(where("s == 'area'"));
  CHECK(where("s == \"area\""));
  CHECK(where("s != t"));
  CHECK(where("t < s"));  // "all" < "area", lexicographic
  CHECK_FALSE(where("s < t"));
  CHECK(where("s >= 'ar'"));
  CHECK(where("'a b' == 'a b'"));
  // The right side is not evaluated when the left decides: no type error,
  // no division by zero.
  CHECK(where("true or s < 1"));
  CHECK_FALSE(where("false and s < 1"));
  CHECK_FALSE(where("a > 10 and b / 0 > 1"));
  CHECK(where("a == 3 || b % 0 == 1"));
  CHECK_THROWS_AS(where("a == 3 and b / 0 > 1"), SpecError);
}

TEST_CASE("sweep spec: --where type errors") {
  CHECK_THROWS_WITH_AS(where("s < 1"), "--where 's < 1': cannot compare a string with a number (<)",
                       SpecError);
  CHECK_THROWS_WITH_AS(where("s == 1"),
                       doctest::Contains("cannot compare a string with a number (==)"), SpecError);
  CHECK_THROWS_WITH_AS(where("flag < true"),
                       doctest::Contains("cannot compare a boolean with a boolean (<)"), SpecError);
  CHECK_THROWS_WITH_AS(where("a + s > 1"), doctest::Contains("cannot compute a number + a string"),
                       SpecError);
  CHECK_THROWS_WITH_AS(where("-s == 1"), doctest::Contains("cannot negate a string"), SpecError);
  CHECK_THROWS_WITH_AS(where("a and flag"),
                       doctest::Contains("'and' needs true/false, not a number"), SpecError);
  CHECK_THROWS_WITH_AS(where("not s"), doctest::Contains("'not' needs true/false, not a string"),
                       SpecError);
  CHECK_THROWS_WITH_AS(where("a / 0 > 1"), "--where 'a / 0 > 1': division by zero (/)", SpecError);
  CHECK_THROWS_WITH_AS(where("a % 0 > 1"), doctest::Contains("division by zero (%)"), SpecError);
  // The result must be true or false: known at parse time for arithmetic,
  // found at evaluation for a bare key.
  CHECK_THROWS_WITH_AS(Condition::parse("a + 1", kKeys),
                       "--where 'a + 1' gives a number, not true/false", SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("'x'", kKeys), doctest::Contains("gives a string"),
                       SpecError);
  CHECK_THROWS_WITH_AS(where("a"), "--where 'a' gives a number, not true/false", SpecError);
  CHECK_THROWS_WITH_AS(where("(s)"), doctest::Contains("gives a string, not true/false"),
                       SpecError);
}

TEST_CASE("sweep spec: --where syntax errors name the column") {
  const std::vector<std::string> keys = {"robots", "tasks.max"};
  CHECK_THROWS_WITH_AS(Condition::parse("robots >= ", keys),
                       "--where 'robots >= ': column 11: expected a value, found the end",
                       SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("tasks.max >= robot", keys),
                       "--where 'tasks.max >= robot': 'robot' is not a varied key (varied: "
                       "robots, tasks.max)",
                       SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("robots < 3 < 4", keys),
                       doctest::Contains("column 12: comparisons do not chain"), SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("robots == 1 == true", keys),
                       doctest::Contains("column 13"), SpecError);
  // (a < b) < c is fine syntactically, but compares a boolean with a number.
  CHECK_THROWS_WITH_AS(where("(a < b) < 5"), doctest::Contains("cannot compare a boolean"),
                       SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("", keys), doctest::Contains("empty"), SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("   ", keys), doctest::Contains("empty"), SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("(robots > 1", keys),
                       "--where '(robots > 1': column 12: expected an operator or ')', found the "
                       "end",
                       SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("robots 1", keys),
                       "--where 'robots 1': column 8: expected an operator or the end, found '1'",
                       SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("robots = 1", keys),
                       doctest::Contains("column 8: unexpected '='"), SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("robots > 1 | true", keys),
                       doctest::Contains("column 12: unexpected '|'"), SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("robots > #", keys),
                       doctest::Contains("column 10: unexpected character '#'"), SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("robots == 'abc", keys),
                       doctest::Contains("column 11: unterminated string"), SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("robots > * 2", keys),
                       doctest::Contains("column 10: expected a value, found '*'"), SpecError);
  CHECK_THROWS_WITH_AS(Condition::parse("not", keys),
                       doctest::Contains("column 4: expected a value, found the end"), SpecError);
  // Keywords are not names.
  CHECK_THROWS_WITH_AS(Condition::parse("robots > and", keys),
                       doctest::Contains("expected a value, found 'and'"), SpecError);
  // '-' does not continue a name: tasks-max is tasks minus max.
  CHECK_THROWS_WITH_AS(Condition::parse("tasks-max > 1", keys),
                       doctest::Contains("'tasks' is not a varied key"), SpecError);
  // Deep nesting is refused instead of overflowing the stack.
  CHECK_THROWS_WITH_AS(Condition::parse(std::string(100000, '(') + "true", keys),
                       doctest::Contains("nested too deeply"), SpecError);
  const Condition ok = Condition::parse(" robots>1 ", keys);
  CHECK(ok.text() == " robots>1 ");
}

TEST_CASE("sweep spec: expand is the product, first axis outermost") {
  const auto axes = parse_axes({"robots=1,2", "tasks.max_per_cycle=10,20,30"});
  const auto points = expand(axes, {}, std::nullopt);
  CHECK(lines(points) == std::vector<std::string>{
                             "robots=1 tasks.max_per_cycle=10", "robots=1 tasks.max_per_cycle=20",
                             "robots=1 tasks.max_per_cycle=30", "robots=2 tasks.max_per_cycle=10",
                             "robots=2 tasks.max_per_cycle=20", "robots=2 tasks.max_per_cycle=30"});
  REQUIRE(points.size() == 6);
  CHECK(points[4].assignments[1].second.toml == "20");
  CHECK(points[4].assignments[1].second.number == 20.0);
  // One axis.
  CHECK(lines(expand(parse_axes({"r=area,all"}), {}, std::nullopt)) ==
        std::vector<std::string>{"r=area", "r=all"});
}

TEST_CASE("sweep spec: zipped axes vary together in place of their first key") {
  const auto axes = parse_axes({"a=1,2", "b=x,y,z", "c=10,20"});
  // a and c vary together and take a's place (outermost).
  CHECK(lines(expand(axes, {"a, c"}, std::nullopt)) ==
        std::vector<std::string>{"a=1 b=x c=10", "a=1 b=y c=10", "a=1 b=z c=10", "a=2 b=x c=20",
                                 "a=2 b=y c=20", "a=2 b=z c=20"});
  // Listed in another order, the group still sits at the earliest axis (a),
  // and the assignments stay in axis order.
  CHECK(lines(expand(axes, {"c,a"}, std::nullopt)) == lines(expand(axes, {"a,c"}, std::nullopt)));
  // b and c zipped would need equal lengths.
  CHECK_THROWS_WITH_AS(expand(axes, {"b,c"}, std::nullopt),
                       doctest::Contains("--zip 'b,c': zipped keys need as many values each: b "
                                         "has 3, c has 2"),
                       SpecError);
  const auto four = parse_axes({"a=1,2", "b=x,y", "c=10,20", "d=5,6"});
  // Two groups: (b,d) at b's place, inside a; (a,c) outermost.
  CHECK(lines(expand(four, {"b,d", "a,c"}, std::nullopt)) ==
        std::vector<std::string>{"a=1 b=x c=10 d=5", "a=1 b=y c=10 d=6", "a=2 b=x c=20 d=5",
                                 "a=2 b=y c=20 d=6"});
  // All zipped into one: element by element.
  CHECK(lines(expand(four, {"a,b,c,d"}, std::nullopt)) ==
        std::vector<std::string>{"a=1 b=x c=10 d=5", "a=2 b=y c=20 d=6"});
}

TEST_CASE("sweep spec: --zip and axis errors") {
  const auto axes = parse_axes({"a=1,2", "b=x,y", "c=10,20"});
  CHECK_THROWS_WITH_AS(expand(axes, {"a,e"}, std::nullopt),
                       "--zip 'a,e': 'e' is not a varied key (varied: a, b, c)", SpecError);
  CHECK_THROWS_WITH_AS(expand(axes, {"a,b", "b,c"}, std::nullopt),
                       "--zip 'b,c': 'b' is already in --zip 'a,b'", SpecError);
  CHECK_THROWS_WITH_AS(expand(axes, {"a"}, std::nullopt),
                       doctest::Contains("--zip 'a': name at least two"), SpecError);
  CHECK_THROWS_WITH_AS(expand(axes, {"a,a"}, std::nullopt), doctest::Contains("'a' is named twice"),
                       SpecError);
  CHECK_THROWS_WITH_AS(expand(axes, {"a,,b"}, std::nullopt), doctest::Contains("empty key"),
                       SpecError);
  CHECK_THROWS_WITH_AS(expand({}, {}, std::nullopt), "give at least one --vary KEY=VALUES",
                       SpecError);
  CHECK_THROWS_WITH_AS(expand(parse_axes({"a=1,2", "b=3", "a=4"}), {}, std::nullopt),
                       "--vary 'a' is given twice", SpecError);
}

TEST_CASE("sweep spec: --where filters the points") {
  const auto axes = parse_axes({"robots=7,14,20", "tasks.max_per_cycle=8..20:4"});
  const auto where = condition_for(axes, "tasks.max_per_cycle >= robots");
  CHECK(lines(expand(axes, {}, where)) ==
        std::vector<std::string>{
            "robots=7 tasks.max_per_cycle=8", "robots=7 tasks.max_per_cycle=12",
            "robots=7 tasks.max_per_cycle=16", "robots=7 tasks.max_per_cycle=20",
            "robots=14 tasks.max_per_cycle=16", "robots=14 tasks.max_per_cycle=20",
            "robots=20 tasks.max_per_cycle=20"});
  // Strings compare by their content.
  const auto mixed = parse_axes({"transfer.range=area,all", "robots=1,2"});
  CHECK(lines(expand(mixed, {}, condition_for(mixed, "transfer.range == 'all' or robots == 1"))) ==
        std::vector<std::string>{"transfer.range=area robots=1", "transfer.range=all robots=1",
                                 "transfer.range=all robots=2"});
  // A type error of the filter reaches the caller.
  CHECK_THROWS_WITH_AS(expand(mixed, {}, condition_for(mixed, "transfer.range > 1")),
                       doctest::Contains("cannot compare a string with a number (>)"), SpecError);
}

TEST_CASE("sweep spec: no point left and too many points") {
  const auto axes = parse_axes({"robots=7,14,20", "tasks.max_per_cycle=8..20:4"});
  CHECK_THROWS_WITH_AS(expand(axes, {}, condition_for(axes, "robots > 100")),
                       "--where 'robots > 100' leaves no point of the 12", SpecError);
  // 101^3 = 1030301 points: refused before any is built.
  const auto big = parse_axes({"a=0..100", "b=0..100", "c=0..100"});
  CHECK_THROWS_WITH_AS(expand(big, {}, std::nullopt),
                       "the campaign has 1030301 points, more than the limit of 1000000",
                       SpecError);
  // Zipping two of them makes it 101^2.
  CHECK(expand(big, {"a,b"}, std::nullopt).size() == 101U * 101U);
}
