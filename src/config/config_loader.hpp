// Loads a Scenario from a YAML file (spec §7) with strict, typed checking:
// unknown keys are errors (with the nearest valid key suggested), every value
// is parsed into its type and range-checked, and a failure is one line that
// names the file, the key path, the line where known and what was expected.
// Every key is one row of one table (config_schema() in config_loader.cpp):
// key path, field, unit, required or default, range, description; the walk,
// the suggestions, config_key_paths() and docs/config.md all come from it.
// Rules between keys that belong to the core's parameter aggregates are
// checked by their validate() methods, so they live in one place. Not
// real-time code: it allocates and throws.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "config/scenario_config.hpp"

namespace kneectl {

// Every configuration problem. what() is the one formatted line, e.g.
// `paper.yaml:14: controller.fes_pid.kp: expected a finite number, got "abc"`.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string key_path, std::size_t line, std::string problem,
              bool from_override = false);

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] const std::string& key_path() const noexcept { return key_path_; }  // empty for file problems
  [[nodiscard]] std::size_t line() const noexcept { return line_; }  // 1-based; 0 when unknown
  [[nodiscard]] const std::string& problem() const noexcept { return problem_; }

 private:
  std::string file_;
  std::string key_path_;
  std::size_t line_;
  std::string problem_;
};

// One `--set dotted.key=value`; the value is read as a YAML scalar.
struct Override {
  std::string key_path;
  std::string value;
};

// Splits `dotted.key=value` at the first '='. nullopt when there is no '=' or
// the key is empty or holds characters no key path has (a usage error).
[[nodiscard]] std::optional<Override> parse_override(std::string_view argument);

struct LoaderLimits {
  std::size_t max_file_bytes = std::size_t{1} << 20;  // 1 MiB: paper.yaml is ~4 kB
  std::size_t max_override_bytes = 4096;
};

// Reads, parses and validates `path`, then applies `overrides` in order
// (later ones win) through the same parsing and validation. Throws ConfigError.
[[nodiscard]] Scenario load_scenario(const std::string& path, const std::vector<Override>& overrides = {},
                                     const LoaderLimits& limits = {});

// Same, from YAML text already in memory; `source_name` is used in messages.
// Text from an input made printable and bounded for a one-line message:
// control and non-ASCII bytes as \xNN, quotes and backslashes escaped, at
// most 60 bytes then "...". The loader's own messages use it; so does the
// sweep reader for yaml-cpp's messages, which can quote a raw line break.
[[nodiscard]] std::string printable_text(std::string_view text);

[[nodiscard]] Scenario load_scenario_text(const std::string& text, const std::string& source_name,
                                          const std::vector<Override>& overrides = {},
                                          const LoaderLimits& limits = {});

// Every valid leaf key path, in schema order (for docs, tests and suggestions).
[[nodiscard]] const std::vector<std::string_view>& config_key_paths();

// The key reference in Markdown (docs/config.md is this text; a ctest
// compares them). `knee_sim --print-config-reference` prints it.
[[nodiscard]] std::string config_reference_markdown();

// ---- the schema's row type --------------------------------------------------------
namespace schema {

enum class Type : std::uint8_t {
  number,   // a finite double, in the unit of the key name
  angle,    // degrees in the key (`_deg`), radians in the field
  count,    // a whole number >= 0
  boolean,  // true | false
  choice,   // one of a list of names
  text,     // a string as written (a file name); "" when absent
};

// Allowed values, in the key's unit (degrees for angles). Unbounded by default.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;
  [[nodiscard]] constexpr bool contains(double v) const noexcept {
    return (min_open ? v > min : v >= min) && (max_open ? v < max : v <= max);
  }
  [[nodiscard]] std::string text() const;  // "> 0", "[0, 1]", "(0, 1]", "" when unbounded
};
constexpr Range any() { return {}; }
constexpr Range gt(double min) { return {min, std::numeric_limits<double>::infinity(), true, false}; }
constexpr Range ge(double min) { return {min, std::numeric_limits<double>::infinity(), false, false}; }
constexpr Range lt(double max) { return {-std::numeric_limits<double>::infinity(), max, false, true}; }
constexpr Range le(double max) { return {-std::numeric_limits<double>::infinity(), max, false, false}; }
constexpr Range closed(double min, double max) { return {min, max, false, false}; }  // [min, max]
constexpr Range open(double min, double max) { return {min, max, true, true}; }      // (min, max)
constexpr Range open_closed(double min, double max) { return {min, max, true, false}; }  // (min, max]

// One name of a choice and the enumerator it selects. `alias` is an older
// name that still works and warns.
struct Option {
  std::string_view name;
  int value = 0;
  std::string_view alias{};
  template <typename Enum>
  constexpr Option(std::string_view n, Enum e, std::string_view old_name = {})
      : name(n), value(static_cast<int>(e)), alias(old_name) {}
};

// What happens when a key is absent.
struct Presence {
  enum class Kind : std::uint8_t {
    required,     // an error
    fallback,     // `value` (a choice: the option named `text`)
    off,          // the feature is off: an optional field is left empty, a plain one
                  // takes `value` (off(kInf): no limit); docs say "not set (off)"
    same_as,      // the value of the earlier key `text`
    required_if,  // an error when when(scenario) holds, else `value`; `text` says when
  };
  Kind kind = Kind::required;
  double value = 0.0;
  std::string_view text{};
  bool (*when)(const Scenario&) = nullptr;
};
constexpr Presence required() { return {}; }
constexpr Presence fallback(double v) { return {Presence::Kind::fallback, v}; }
constexpr Presence fallback(int v) { return {Presence::Kind::fallback, static_cast<double>(v)}; }
constexpr Presence fallback(bool v) { return {Presence::Kind::fallback, v ? 1.0 : 0.0}; }
constexpr Presence fallback(std::string_view option) { return {Presence::Kind::fallback, 0.0, option}; }
constexpr Presence fallback(const char* option) { return fallback(std::string_view(option)); }
constexpr Presence off() { return {Presence::Kind::off}; }
constexpr Presence off(double absent_value) { return {Presence::Kind::off, absent_value}; }
constexpr Presence same_as(std::string_view key) { return {Presence::Kind::same_as, 0.0, key}; }
// Rows are read in table order, so `when` may look at the fields of earlier rows.
constexpr Presence required_if(bool (*when)(const Scenario&), std::string_view condition, double otherwise) {
  return {Presence::Kind::required_if, otherwise, condition, when};
}

// A typed value on its way into the field.
struct Value {
  bool present = true;  // false only for an absent `off` key
  double number = 0.0;  // number (key unit), angle (radians), count
  std::uint64_t count = 0;
  bool flag = false;
  int choice = 0;  // Option::value
  std::string text;  // text
};

struct Key {
  std::string_view path;
  Type type = Type::number;
  std::string_view unit{};  // as in the key name; "" when it has none
  Presence presence{};
  Range range{};
  std::span<const Option> options{};
  void (*store)(Scenario&, const Value&) = nullptr;
  std::string_view description{};
};

namespace detail {
template <typename T>
struct is_optional : std::false_type {};
template <typename T>
struct is_optional<std::optional<T>> : std::true_type {};
template <typename T>
struct unwrap {
  using type = T;
};
template <typename T>
struct unwrap<std::optional<T>> {
  using type = T;
};

template <typename T>
void assign(T& field, const Value& v) {
  if constexpr (is_optional<T>::value) {
    if (!v.present) {
      field.reset();
    } else {
      typename T::value_type x{};
      assign(x, v);
      field = x;
    }
  } else if constexpr (std::is_same_v<T, bool>) {
    field = v.flag;
  } else if constexpr (std::is_same_v<T, std::string>) {
    field = v.text;
  } else if constexpr (std::is_enum_v<T>) {
    field = static_cast<T>(v.choice);
  } else if constexpr (std::is_integral_v<T>) {
    field = static_cast<T>(v.count);
  } else {
    field = static_cast<T>(v.number);
  }
}

// F: a captureless lambda `(Scenario&) -> Field&` (see KNEECTL_FIELD).
template <typename F>
void store(Scenario& s, const Value& v) {
  assign(F{}(s), v);
}

template <typename F>
using field_t = typename unwrap<std::remove_cvref_t<decltype(F{}(std::declval<Scenario&>()))>>::type;
}  // namespace detail

// The row builders: one per Type, each checking the field's C++ type.
template <typename F>
constexpr Key number(std::string_view path, F, std::string_view unit, Presence p, Range r, std::string_view what) {
  static_assert(std::is_floating_point_v<detail::field_t<F>>, "a number key needs a floating-point field");
  return {path, Type::number, unit, p, r, {}, &detail::store<F>, what};
}
// unit "deg" or "deg/s"; the field holds radians (rad/s).
template <typename F>
constexpr Key angle(std::string_view path, F, std::string_view unit, Presence p, Range r, std::string_view what) {
  static_assert(std::is_floating_point_v<detail::field_t<F>>, "an angle key needs a floating-point field (radians)");
  return {path, Type::angle, unit, p, r, {}, &detail::store<F>, what};
}
template <typename F>
constexpr Key count(std::string_view path, F, Presence p, Range r, std::string_view what) {
  using T = detail::field_t<F>;
  static_assert(std::is_integral_v<T> && !std::is_same_v<T, bool>, "a count key needs an integer field");
  return {path, Type::count, {}, p, r, {}, &detail::store<F>, what};
}
template <typename F>
constexpr Key boolean(std::string_view path, F, Presence p, std::string_view what) {
  static_assert(std::is_same_v<detail::field_t<F>, bool>, "a boolean key needs a bool field");
  return {path, Type::boolean, {}, p, {}, {}, &detail::store<F>, what};
}
template <typename F>
constexpr Key choice(std::string_view path, F, std::span<const Option> options, Presence p, std::string_view what) {
  static_assert(std::is_enum_v<detail::field_t<F>>, "a choice key needs an enum field");
  return {path, Type::choice, {}, p, {}, options, &detail::store<F>, what};
}

template <typename F>
constexpr Key text(std::string_view path, F, Presence p, std::string_view what) {
  static_assert(std::is_same_v<detail::field_t<F>, std::string>, "a text key needs a std::string field");
  return {path, Type::text, {}, p, {}, {}, &detail::store<F>, what};
}

// A key (or section) renamed: the old path still works and warns.
struct KeyAlias {
  std::string_view old_path;
  std::string_view new_path;
};

// The table knee_sim uses, in schema order (sections in the order of
// config/paper.yaml; a key's condition or same_as refers to earlier rows).
[[nodiscard]] std::span<const Key> config_schema();
[[nodiscard]] std::span<const KeyAlias> config_key_aliases();

// load_scenario_text with another table (tests of the row kinds).
[[nodiscard]] Scenario load_with_schema(const std::string& text, const std::string& source_name,
                                        const std::vector<Override>& overrides, std::span<const Key> keys,
                                        std::span<const KeyAlias> aliases = {}, const LoaderLimits& limits = {});

}  // namespace schema

// Levenshtein distance, used for "did you mean".
[[nodiscard]] std::size_t edit_distance(std::string_view a, std::string_view b);

}  // namespace kneectl

// The field of a row: KNEECTL_FIELD(loop.plant.shank.mass_kg) is the Scenario's member.
#define KNEECTL_FIELD(member) [](::kneectl::Scenario& s_) -> auto& { return s_.member; }
