#include "capsule/formats/enum_names.h"

#include <gtest/gtest.h>

namespace capsule::formats {
namespace {

enum class Colour { kRed, kGreen, kBlue, kUnnamed };
constexpr EnumNames<Colour, 3> kColourNames{{{Colour::kRed, "red"}, {Colour::kGreen, "green"}, {Colour::kBlue, "blue"}}};

TEST(EnumNames, EveryNameReadsBackAsItsValue) {
  for (const EnumName<Colour>& n : kColourNames) {
    const std::optional<Colour> back = ValueOf(kColourNames, NameOf(kColourNames, n.value, "?"));
    ASSERT_TRUE(back.has_value()) << n.name;
    EXPECT_EQ(*back, n.value);
  }
}

TEST(EnumNames, AValueTheTableDoesNotListGetsTheFallback) {
  EXPECT_STREQ(NameOf(kColourNames, Colour::kUnnamed, "?"), "?");
  EXPECT_EQ(NameOf(kColourNames, Colour::kUnnamed, nullptr), nullptr);
}

TEST(EnumNames, UnknownNamesAreRefused) {
  EXPECT_FALSE(ValueOf(kColourNames, "").has_value());
  EXPECT_FALSE(ValueOf(kColourNames, "Red").has_value());
  EXPECT_FALSE(ValueOf(kColourNames, "re").has_value());
}

TEST(EnumNames, TheNameListReadsAsAnErrorMessageWritesIt) {
  EXPECT_EQ(NameList(kColourNames, "'", " or "), "'red', 'green' or 'blue'");
  EXPECT_EQ(NameList(kColourNames, "", ", "), "red, green, blue");
  constexpr EnumNames<Colour, 1> kOne{{{Colour::kRed, "red"}}};
  EXPECT_EQ(NameList(kOne, "\"", " or "), "\"red\"");
}

// The look-ups are constexpr: a table can be checked at compile time.
static_assert(ValueOf(kColourNames, "blue") == Colour::kBlue);
static_assert(NameOf(kColourNames, Colour::kGreen, "?")[0] == 'g');

}  // namespace
}  // namespace capsule::formats
