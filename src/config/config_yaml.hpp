// The YAML side of the loader (config_loader.cpp): the schema's shape, raw
// values, the walk over yaml-cpp's events (config_yaml_walk.cpp) and the
// part of the loader the walk writes into (LoaderCore). Internal to the
// config files of src/.
#pragma once

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/mark.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "config/config_loader.hpp"

namespace kneectl::config_detail {

using schema::Key;
using schema::KeyAlias;

// `extends: base.yaml` (a path relative to the file) reads base.yaml first;
// the file's own keys win (config_loader.cpp's read_chain).
inline constexpr const char* kExtendsKey = "extends";
// Longest value or key shown back in a message.
inline constexpr std::size_t kMaxShown = 60;

// Printable, bounded rendering of text taken from the input.
inline std::string shown(std::string_view text, std::size_t max_shown = kMaxShown) {
  std::string out;
  const std::size_t n = std::min(text.size(), max_shown);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f || c >= 0x80) {
      static constexpr char hex[] = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 0xf];
    } else if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else {
      out += static_cast<char>(c);
    }
  }
  if (text.size() > n) out += "...";
  return out;
}

inline std::string in_quotes(std::string_view text) { return "\"" + shown(text) + "\""; }

inline std::string format_line(const std::string& file, const std::string& key_path, std::size_t line,
                        const std::string& problem, bool from_override) {
  // A key path can hold whatever the file's keys hold (a quoted "a\nb"):
  // escaped like any other input text, so the message stays one line.
  constexpr std::size_t kMaxKeyShown = 200;
  std::string out = shown(file, std::numeric_limits<std::size_t>::max());
  if (from_override) {
    out += ": --set " + shown(key_path, kMaxKeyShown);
  } else {
    if (line != 0) out += ":" + std::to_string(line);
    if (!key_path.empty()) out += ": " + shown(key_path, kMaxKeyShown);
  }
  return out + ": " + problem;
}


inline std::size_t line_of(const YAML::Mark& mark) {
  if (mark.is_null() || mark.line < 0) return 0;
  return static_cast<std::size_t>(mark.line) + 1;
}


// Text that cannot be YAML at all: NUL and other control bytes, broken UTF-8.
// Returns the problem and its 1-based line, or nullopt.
inline std::optional<std::pair<std::size_t, std::string>> text_problem(const std::string& text) {
  std::size_t line = 1;
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') ++line;
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f)
        return std::pair{line, "not a YAML text file (control byte " + shown(text.substr(i, 1)) + ")"};
      ++i;
      continue;
    }
    const std::size_t len = c >= 0xf0 && c < 0xf5 ? 4 : c >= 0xe0 ? 3 : c >= 0xc2 && c < 0xe0 ? 2 : 0;
    bool ok = len != 0 && i + len <= text.size();
    for (std::size_t j = 1; ok && j < len; ++j) ok = (static_cast<unsigned char>(text[i + j]) & 0xc0) == 0x80;
    if (!ok) return std::pair{line, "not a YAML text file (invalid UTF-8 byte " + shown(text.substr(i, 1)) + ")"};
    i += len;
  }
  return std::nullopt;
}

// ---- the schema's shape ------------------------------------------------------------------
class Schema {
 public:
  Schema(std::span<const Key> keys, std::span<const KeyAlias> aliases) : keys_(keys), aliases_(aliases) {
    for (const Key& k : keys_) {
      leaves_.emplace(k.path, &k);
      for (std::size_t dot = k.path.find('.'); dot != std::string_view::npos; dot = k.path.find('.', dot + 1))
        sections_.emplace(k.path.substr(0, dot));
    }
  }

  [[nodiscard]] std::span<const Key> keys() const { return keys_; }
  [[nodiscard]] const Key* leaf(std::string_view path) const {
    const auto it = leaves_.find(path);
    return it == leaves_.end() ? nullptr : it->second;
  }
  [[nodiscard]] bool is_leaf(std::string_view path) const { return leaf(path) != nullptr; }
  [[nodiscard]] bool is_section(std::string_view path) const { return sections_.count(path) != 0; }

  // The current path of a renamed key or section, and the alias that renamed it
  // (nullptr when `path` is not under an alias).
  [[nodiscard]] std::pair<std::string, const KeyAlias*> resolve(const std::string& path) const {
    for (const KeyAlias& a : aliases_) {
      if (path.size() >= a.old_path.size() && std::string_view(path).substr(0, a.old_path.size()) == a.old_path &&
          (path.size() == a.old_path.size() || path[a.old_path.size()] == '.'))
        return {std::string(a.new_path) + path.substr(a.old_path.size()), &a};
    }
    return {path, nullptr};
  }

  // Direct children of a section ("" = top level), in schema order.
  [[nodiscard]] std::vector<std::string> children_of(std::string_view section) const {
    std::vector<std::string> out;
    for (const Key& k : keys_) {
      std::string_view rest;
      if (section.empty()) {
        rest = k.path;
      } else if (k.path.size() > section.size() && k.path.substr(0, section.size()) == section &&
                 k.path[section.size()] == '.') {
        rest = k.path.substr(section.size() + 1);
      } else {
        continue;
      }
      std::string child{rest.substr(0, rest.find('.'))};
      if (std::find(out.begin(), out.end(), child) == out.end()) out.push_back(std::move(child));
    }
    return out;
  }

  static std::string list(const std::vector<std::string>& names) {
    std::string out;
    for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
    return out;
  }

  [[nodiscard]] std::string unknown_key_problem(const std::string& prefix, const std::string& path) const {
    std::string problem = "unknown key";
    // Nearest valid path (sections and leaves); a key that exists at another
    // level (same last component) counts as near.
    std::string_view best_path;
    std::size_t best = std::numeric_limits<std::size_t>::max();
    const auto last_of = [](std::string_view p) { return p.substr(p.rfind('.') == std::string_view::npos ? 0 : p.rfind('.') + 1); };
    const std::string_view last = last_of(path);
    const auto consider = [&](std::string_view c) {
      const std::size_t d = last_of(c) == last ? 1 : edit_distance(std::string_view(path).substr(0, 128), c);
      if (d < best || (d == best && c < best_path)) {
        best = d;
        best_path = c;
      }
    };
    for (const std::string_view s : sections_) consider(s);
    for (const auto& [leaf, key] : leaves_) consider(leaf);
    if (best <= std::max<std::size_t>(2, path.size() / 4)) problem += " (did you mean " + std::string(best_path) + "?)";
    std::string section = prefix;  // an override may name a section that does not exist either
    while (!section.empty() && !is_section(section))
      section = section.rfind('.') == std::string::npos ? std::string() : section.substr(0, section.rfind('.'));
    problem += "; valid keys " + (section.empty() ? std::string("at the top level") : "in " + section) + ": " +
               list(children_of(section));
    return problem;
  }

 private:
  std::span<const Key> keys_;
  std::span<const KeyAlias> aliases_;
  std::map<std::string_view, const Key*> leaves_;
  std::set<std::string_view> sections_;
};

// A leaf value before it is typed: where it came from and its text.
struct RawValue {
  std::string text;
  bool null = false;   // YAML null: `key:`, `~`, `null`
  bool plain = true;   // plain scalar (not quoted, not tagged)
  std::string tag;     // the explicit tag when not plain
  std::size_t line = 0;
  bool from_override = false;
  std::string written_path;  // as given, when that was a deprecated alias
  std::string file;          // the file that gave it, when another than the loader's (extends:)
};

// What a YAML node is, for the walk and its messages.
enum class NodeKind : std::uint8_t { scalar, null, mapping, sequence, alias_of_mapping, alias };

inline std::string describe(NodeKind kind, const std::string& text) {
  switch (kind) {
    case NodeKind::mapping: return "a mapping";
    case NodeKind::sequence: return "a sequence";
    case NodeKind::scalar: return "the value " + in_quotes(text);
    case NodeKind::null: return "no value";
    case NodeKind::alias_of_mapping: return "an alias of a mapping (write the keys out here)";
    case NodeKind::alias: return "an alias";
  }
  return "something else";
}

// What the walk writes into: the values, the extends: line, the warnings,
// and the file's name for messages. Loader (config_loader.cpp) adds the rest.
class LoaderCore {
 public:
  LoaderCore(std::string source, const LoaderLimits& limits, std::span<const Key> keys,
             std::span<const KeyAlias> aliases)
      : source_(std::move(source)), limits_(limits), schema_(keys, aliases) {}

  [[noreturn]] void fail(const std::string& key_path, std::size_t line, const std::string& problem,
                         bool from_override = false) const {
    throw ConfigError(source_, key_path, line, problem, from_override);
  }
  [[noreturn]] void fail_at(const std::string& key_path, const RawValue& v, const std::string& problem) const {
    const std::string& path = v.written_path.empty() ? key_path : v.written_path;
    if (!v.file.empty()) throw ConfigError(v.file, path, v.line, problem + " (" + extends_chain_ + ")");
    fail(path, v.line, problem, v.from_override);
  }
  void warn(const std::string& key_path, std::size_t line, const std::string& problem, bool from_override) {
    warnings_.push_back(format_line(source_, key_path, line, problem, from_override));
  }

  [[nodiscard]] const Schema& schema() const { return schema_; }

  // A leaf from the file; `path` is current (aliases resolved).
  void set_value(const std::string& path, RawValue v) { values_[path] = std::move(v); }
  [[nodiscard]] const RawValue* find(const std::string& path) const {
    const auto it = values_.find(path);
    return it == values_.end() ? nullptr : &it->second;
  }

  // ---- extends: (read_chain in config_loader.cpp) ----------------------------------
  struct Extends {
    std::string path;  // as written, relative to the file that names it
    std::size_t line = 0;
  };
  void set_extends(Extends e) { extends_ = std::move(e); }
  [[nodiscard]] const std::optional<Extends>& extends() const { return extends_; }
  [[nodiscard]] const std::string& source() const { return source_; }
  [[nodiscard]] const LoaderLimits& limits() const { return limits_; }

 protected:
  std::string source_;
  LoaderLimits limits_;
  Schema schema_;
  std::map<std::string, RawValue> values_;
  std::vector<std::string> warnings_;
  std::optional<Extends> extends_;
  std::string extends_chain_;  // "a.yaml extends b.yaml", once there is a chain
};

// ---- the walk ---------------------------------------------------------------------------
// yaml-cpp 0.7 (Debian 12) can loop forever on a stream it does not accept.
// SingleDocParser::HandleNode emits a null node, without consuming it, for a
// token that cannot start a node (a stray `,`: "," alone, "  a: 1\n, ").
// Parser::HandleNextDocument then reports a document every time it is asked
// and never reaches the end of the stream, so YAML::LoadAll, which asks until
// it hears "no more", appends null documents until memory runs out (fixed
// upstream after 0.7 by yaml-cpp PR #1319). YAML::Load asks once, so it ends,
// but it silently drops whatever follows the first document, junk included.
//
// So no YAML::Node is built: the events of YAML::Parser go straight into a
// strict walk of the schema. Every key is checked when it is seen, only
// known sections are entered, every collection at a value's place is an
// error at its first event, and the first problem stops the parse. What is
// kept is bounded by the schema, whatever the input's size, depth or aliases.
// A document that starts where the previous one started is that stuck token,
// and an error; any other second document is an error at its first node.
// Inside a document yaml-cpp's loops all consume a token or throw, and its
// DepthGuard bounds recursion; the scanner loops of older releases ("[:",
// "{:", yaml-cpp issue #499) throw in 0.7 (tests/cli has them all). What
// remains is linear in the input (capped by LoaderLimits::max_file_bytes):
// the scanner holds a flow collection's tokens until it knows whether the
// collection is a key, so a 1 MiB `[1,1,...` costs ~0.5 s of CPU and
// ~150 MB before its first event, which is then the error.
class Walker final : public YAML::EventHandler {
 public:
  enum class Mode : std::uint8_t { document, single_value };

  Walker(LoaderCore& loader, Mode mode, const std::string& text, const std::string& override_path = {})
      : loader_(loader), mode_(mode), text_(text), override_path_(override_path) {}

  // Runs the whole stream. Throws ConfigError.
  void run();

  // single_value mode: the value; document mode: whether the root was null.
  RawValue value;
  bool root_null = false;
  std::size_t documents = 0;

  void OnDocumentStart(const YAML::Mark& mark) override;
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { node(NodeKind::null, mark, "", ""); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override;
  void OnScalar(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                const std::string& text) override {
    if (anchor != YAML::NullAnchor) anchors_[anchor] = Anchored{NodeKind::scalar, text, tag};
    node(NodeKind::scalar, mark, tag, text);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    node(NodeKind::sequence, mark, tag, "");  // never accepted: throws
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    if (anchor != YAML::NullAnchor) anchors_[anchor] = Anchored{NodeKind::mapping, "", tag};
    node(NodeKind::mapping, mark, tag, "");
  }
  void OnMapEnd() override {
    if (!stack_.empty()) stack_.pop_back();
  }

 private:
  struct Frame {
    std::string prefix;                       // "" for the top level
    std::string written_prefix;               // ... as written (under a deprecated alias, maybe)
    std::map<std::string, std::pair<std::size_t, std::string>> seen;  // current key name -> line, name as written
    bool want_key = true;
    std::string key_path;     // the key whose value comes next
    std::string key_written;  // ... as written (a deprecated alias, maybe)
    std::size_t key_line = 0;
  };
  struct Anchored {
    NodeKind kind;
    std::string text;
    std::string tag;
  };

  void node(NodeKind kind, const YAML::Mark& mark, const std::string& tag, const std::string& text);
  void key(Frame& frame, const YAML::Mark& mark, const std::string& name);
  [[noreturn]] void fail(const std::string& key_path, std::size_t line, const std::string& problem) const;
  [[noreturn]] void fail_not_yaml(std::size_t line, const std::string& problem) const;
  [[noreturn]] void fail_second_document() const;

  LoaderCore& loader_;
  Mode mode_;
  const std::string& text_;
  std::string override_path_;
  std::vector<Frame> stack_;
  std::map<YAML::anchor_t, Anchored> anchors_;
  bool root_done_ = false;
  YAML::Mark document_start_;  // of the current document
  YAML::Mark second_start_;    // of the second document, when there is one
};

}  // namespace kneectl::config_detail
