// The names of an enum's values, written once an enum: one constexpr table of
// {value, "name"} pairs beside the enum's ToString, read both ways by these look-ups, so
// the name a value prints as and the name a parser accepts cannot differ.
//   constexpr formats::EnumNames<Colour, 2> kColourNames{{{Colour::kRed, "red"}, {Colour::kBlue, "blue"}}};
//   const char* ToString(Colour c) { return formats::NameOf(kColourNames, c, "?"); }
//   const std::optional<Colour> c = formats::ValueOf(kColourNames, text);
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace capsule::formats {

template <typename Enum>
struct EnumName {
  Enum value;
  const char* name;
};

template <typename Enum, std::size_t N>
using EnumNames = std::array<EnumName<Enum>, N>;

// The name of `value`; `fallback` for a value the table does not list (an integer cast
// to the enum, e.g. read from a log).
template <typename Enum, std::size_t N>
constexpr const char* NameOf(const EnumNames<Enum, N>& names, Enum value, const char* fallback) {
  for (const EnumName<Enum>& n : names) {
    if (n.value == value) return n.name;
  }
  return fallback;
}

// The value called `name`; empty when the table has no such name.
template <typename Enum, std::size_t N>
constexpr std::optional<Enum> ValueOf(const EnumNames<Enum, N>& names, std::string_view name) {
  for (const EnumName<Enum>& n : names) {
    if (name == n.name) return n.value;
  }
  return std::nullopt;
}

// Every name in the table's order, for an error that says what a parser accepts: each
// between two `quote`s, joined by ", " and the last one by `last_separator`.
// NameList(names, "'", " or ") is "'obstacle', 'head_room' or 'free'".
template <typename Enum, std::size_t N>
std::string NameList(const EnumNames<Enum, N>& names, std::string_view quote, std::string_view last_separator) {
  std::string s;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) s.append(i + 1 < N ? std::string_view(", ") : last_separator);
    s.append(quote).append(names[i].name).append(quote);
  }
  return s;
}

}  // namespace capsule::formats
