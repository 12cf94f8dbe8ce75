// The strict YAML helper: its messages name the file and the key, reading never changes the
// document, and one declaration reads and writes the same keys in the same order.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "TestUtil.hpp"
#include "occ/io/StrictYaml.hpp"

namespace occ::yaml {
namespace {

struct Settings {
    int count = 3;
    double rate = 0.5;
    std::string mode = "fast";
    std::vector<int> steps = {1, 2};
    bool flag = false;
};

void Bind(Settings& s, Fields& f) {
    f("count", s.count, {">= 1", [](const int& v) { return v >= 1; }});
    f.Section("tuning", [&](Fields& t) { t("rate", s.rate)("mode", s.mode)("steps", s.steps); });
    f("flag", s.flag);
}

Settings Read(const std::string& text) {
    Settings s;
    Fields f = Fields::Reader(LoadText(text, "s.yaml"), {"s.yaml"});
    Bind(s, f);
    f.Close();
    return s;
}

TEST(StrictYaml, ReadsDeclaredKeysAndKeepsTheRest) {
    const Settings s = Read("count: 7\ntuning: {mode: slow, steps: [4]}\n");
    EXPECT_EQ(s.count, 7);
    EXPECT_EQ(s.mode, "slow");
    EXPECT_EQ(s.steps, (std::vector<int>{4}));
    EXPECT_DOUBLE_EQ(s.rate, 0.5);  // absent: the default
    EXPECT_FALSE(s.flag);
}

TEST(StrictYaml, ErrorsNameTheFileTheSectionAndTheKey) {
    const auto error = [](const std::string& text) { return test::ErrorOf([&] { Read(text); }); };
    EXPECT_EQ(error("tuning: {rat: 0.1}\n"),
              "s.yaml: tuning: unknown key 'rat' (allowed: mode, rate, steps)");
    EXPECT_EQ(error("colour: red\n"),
              "s.yaml: unknown key 'colour' (allowed: count, flag, tuning)");
    EXPECT_EQ(error("count: many\n"), "s.yaml: count: ill-typed value 'many'");
    EXPECT_EQ(error("tuning: {steps: x}\n"), "s.yaml: tuning.steps: ill-typed value 'x'");
    EXPECT_EQ(error("count: 0\n"), "s.yaml: count must be >= 1");
    EXPECT_EQ(error("tuning: [1, 2]\n"), "s.yaml: tuning must be a mapping");
    EXPECT_EQ(
        test::ErrorOf([] { LoadText("a: [1,\n", "t.yaml"); }).rfind("t.yaml: not valid YAML", 0),
        0u);
    const YAML::Node n = LoadText("a: 1\n", "t.yaml");
    EXPECT_EQ(test::ErrorOf([&] {
                  Required<int>(n, "b", {"t.yaml", "sec"});
              }),
              "t.yaml: missing key 'sec.b'");
    EXPECT_EQ(Optional<int>(n, "b", {"t.yaml"}, 9), 9);
    EXPECT_EQ(test::ErrorOf([] { LoadFile("/nonexistent/x.yaml"); }),
              "/nonexistent/x.yaml: cannot open");
}

// #33 case 19: yaml-cpp kept both values of a repeated key, a lookup found the first and an
// iteration the last, so train.lr kept its first value and method.q its last.
TEST(StrictYaml, ARepeatedKeyIsRefusedWithItsLines) {
    EXPECT_EQ(test::ErrorOf([] { LoadText("count: 1\nflag: true\ncount: 2\n", "s.yaml"); }),
              "s.yaml: line 3: key 'count' repeated (first at line 1)");
    EXPECT_EQ(
        test::ErrorOf([] { LoadText("tuning:\n  rate: 1\n  mode: a\n  rate: 2\n", "s.yaml"); }),
        "s.yaml: line 4: key 'rate' repeated (first at line 2)");
    EXPECT_EQ(test::ErrorOf([] { LoadText("rows:\n  - {a: 1, b: 2, a: 3}\n", "s.yaml"); }),
              "s.yaml: line 2: key 'a' repeated (first at line 2)");
    // The same key in two mappings, or in a list's items, is not a repetition.
    EXPECT_NO_THROW(LoadText("x: {a: 1}\ny: {a: 2}\nl: [{a: 1}, {a: 2}]\n", "s.yaml"));
    const test::TempDir dir;
    const std::filesystem::path file = dir.path() / "d.yaml";
    test::WriteText(file, "method:\n  name: dpr-occ\n  q: 0.5\n  q: 0.9\n");
    EXPECT_EQ(test::ErrorOf([&] { LoadFile(file); }),
              file.string() + ": line 4: key 'q' repeated (first at line 3)");
}

TEST(StrictYaml, ReadingLeavesTheDocumentAsItWas) {
    const YAML::Node root = LoadText("count: 2\n", "s.yaml");
    const std::string before = YAML::Dump(root);
    Settings s;
    Fields f = Fields::Reader(root, {"s.yaml"});
    Bind(s, f);  // asks for tuning, rate, mode, steps and flag, none of which are there
    f.Close();
    EXPECT_EQ(YAML::Dump(root), before);
    EXPECT_EQ(root.size(), 1u);
}

TEST(StrictYaml, TheWriterEmitsTheDeclaredKeysInOrderAndReadsBack) {
    Settings s;
    s.count = 11;
    s.mode = "slow";
    s.steps = {5, 6, 7};
    s.flag = true;
    YAML::Emitter out;
    out << YAML::BeginMap;
    Fields w = Fields::Writer(out);
    Bind(s, w);
    out << YAML::EndMap;
    const std::string text = out.c_str();
    EXPECT_EQ(text,
              "count: 11\ntuning:\n  rate: 0.5\n  mode: slow\n  steps: [5, 6, 7]\nflag: true");
    const Settings back = Read(text);
    EXPECT_EQ(back.count, 11);
    EXPECT_EQ(back.mode, "slow");
    EXPECT_EQ(back.steps, s.steps);
    EXPECT_TRUE(back.flag);
}

}  // namespace
}  // namespace occ::yaml
