// The key reference (docs/config.md), printed from the schema rows of
// config_schema.cpp: `knee_sim --print-config-reference > docs/config.md`.
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "config/config_loader.hpp"
#include "config/text_format.hpp"

namespace kneectl {
namespace {

using schema::Key;
using schema::KeyAlias;
using schema::Presence;
using schema::Type;

// ---- the key reference ------------------------------------------------------------
std::string markdown_cell(std::string_view text) {
  std::string out;
  for (const char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string default_text(const Key& k) {
  const Presence& p = k.presence;
  const auto value = [&k](double v) -> std::string {
    if (k.type == Type::boolean) return v != 0.0 ? "true" : "false";
    if (k.type == Type::text) return std::string("not set");
    return number_text(v);
  };
  switch (p.kind) {
    case Presence::Kind::required: return "required";
    case Presence::Kind::required_if: return "required when " + std::string(p.text) + "; else " + value(p.value);
    case Presence::Kind::off: return "not set (off)";
    case Presence::Kind::same_as: return "same as `" + std::string(p.text) + "`";
    case Presence::Kind::fallback: return k.type == Type::choice ? "`" + std::string(p.text) + "`" : value(p.value);
  }
  return "";
}

std::string type_text(const Key& k) {
  switch (k.type) {
    case Type::number: return k.unit.empty() ? "number" : "number, " + std::string(k.unit);
    case Type::angle: return "number, " + std::string(k.unit) + " (radians inside)";
    case Type::count: return "integer";
    case Type::boolean: return "true or false";
    case Type::text: return "text (a file name)";
    case Type::choice: {
      std::string out = "one of";
      for (std::size_t i = 0; i < k.options.size(); ++i) out += (i == 0 ? " `" : ", `") + std::string(k.options[i].name) + "`";
      return out;
    }
  }
  return "";
}

std::string range_text(const Key& k) {
  if (k.type == Type::boolean || k.type == Type::choice || k.type == Type::text) return "-";
  const std::string r = k.range.text();
  return r.empty() ? "any finite" : r;
}

}  // namespace

std::string schema::Range::text() const {
  const bool low = std::isfinite(min);
  const bool high = std::isfinite(max);
  if (low && high)
    return std::string("in ") + (min_open ? "(" : "[") + number_text(min) + ", " + number_text(max) + (max_open ? ")" : "]");
  if (low) return std::string(min_open ? "> " : ">= ") + number_text(min);
  if (high) return std::string(max_open ? "< " : "<= ") + number_text(max);
  return "";
}

const std::vector<std::string_view>& config_key_paths() {
  static const std::vector<std::string_view> paths = [] {
    std::vector<std::string_view> out;
    for (const Key& k : schema::config_schema()) out.push_back(k.path);
    return out;
  }();
  return paths;
}

std::string config_reference_markdown() {
  std::string out =
      "# knee_sim configuration keys\n"
      "\n"
      "<!-- Generated from the schema table in src/config/config_schema.cpp by\n"
      "     `knee_sim --print-config-reference > docs/config.md`; do not edit by hand.\n"
      "     The ctest config_reference_doc_up_to_date fails when this file is stale. -->\n"
      "\n"
      "A scenario is one YAML mapping (see `config/paper.yaml`). Every key below is\n"
      "checked: unknown keys, wrong types, non-finite numbers and values out of range\n"
      "are errors, and `knee_sim --set key=value` goes through the same checks. Units\n"
      "are in the key names; angles are given in degrees and used in radians. Rules\n"
      "between keys (a current above the threshold, times that are whole ticks at\n"
      "`simulation.rate_hz`) are checked after the keys and named by key path.\n"
      "\n"
      "A file may begin with `extends: base.yaml` (a path relative to the file):\n"
      "base.yaml is read first and the file lists only its differences\n"
      "(`config/fes_only.yaml`). The nearest file's value of a key wins, `--set`\n"
      "wins over all; chains are at most 8 files, a cycle is an error, and an error\n"
      "in a file up the chain names the chain.\n"
      "\n"
      "| Key | Type, unit | Default | Range | Description |\n"
      "|---|---|---|---|---|\n";
  for (const Key& k : schema::config_schema()) {
    out += "| `" + std::string(k.path) + "` | " + markdown_cell(type_text(k)) + " | " + markdown_cell(default_text(k)) +
           " | " + markdown_cell(range_text(k)) + " | " + markdown_cell(k.description) + " |\n";
  }
  out +=
      "\n"
      "## Deprecated names\n"
      "\n"
      "These still work and print one warning line on stderr each.\n"
      "\n"
      "| Old | Now |\n"
      "|---|---|\n";
  for (const KeyAlias& a : schema::config_key_aliases())
    out += "| `" + std::string(a.old_path) + ".*` | `" + std::string(a.new_path) + ".*` |\n";
  for (const Key& k : schema::config_schema())
    for (const schema::Option& o : k.options)
      if (!o.alias.empty())
        out += "| `" + std::string(k.path) + ": " + std::string(o.alias) + "` | `" + std::string(k.path) + ": " +
               std::string(o.name) + "` |\n";
  return out;
}

}  // namespace kneectl
