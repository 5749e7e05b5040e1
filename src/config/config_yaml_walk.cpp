// The walk over yaml-cpp's events (Walker, config_yaml.hpp): every key is
// checked against the schema as it is seen.
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/exceptions.h>
#include <yaml-cpp/parser.h>

#include <algorithm>
#include <sstream>
#include <string>

#include "config/config_yaml.hpp"

namespace kneectl::config_detail {

// ---- Walker ------------------------------------------------------------------------------
void Walker::fail(const std::string& key_path, std::size_t line, const std::string& problem) const {
  if (mode_ == Mode::single_value) loader_.fail(override_path_, 0, problem, true);
  loader_.fail(key_path, line, problem);
}

void Walker::fail_not_yaml(std::size_t line, const std::string& problem) const {
  if (mode_ == Mode::single_value) loader_.fail(override_path_, 0, "value is not a YAML scalar: " + problem, true);
  loader_.fail("", line, "not valid YAML: " + problem);
}

void Walker::fail_second_document() const {
  if (mode_ == Mode::single_value)
    loader_.fail(override_path_, 0, "value holds more than one YAML document; expected one value", true);
  loader_.fail("", line_of(second_start_), "holds more than one YAML document (the second starts here); expected one");
}

// What yaml-cpp could not get past: the text at `pos` up to the next blank.
std::string token_at(const std::string& text, int pos) {
  if (pos < 0 || static_cast<std::size_t>(pos) >= text.size()) return "the end of the text";
  const auto start = static_cast<std::size_t>(pos);
  std::size_t end = start;
  while (end < text.size() && end - start < 20 && text[end] != ' ' && text[end] != '\t' && text[end] != '\n' &&
         text[end] != '\r')
    ++end;
  return in_quotes(std::string_view(text).substr(start, std::max<std::size_t>(end - start, 1)));
}

void Walker::run() {
  try {
    std::istringstream in(text_);
    YAML::Parser parser(in);
    while (parser.HandleNextDocument(*this)) {
    }
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp's own guard (its message reads "bad file"); the schema needs 3 levels.
    fail_not_yaml(line_of(e.mark), "nesting deeper than " + std::to_string(e.depth()) + " levels (the schema has 3)");
  } catch (const YAML::Exception& e) {
    fail_not_yaml(line_of(e.mark), shown(e.msg));
  }
  if (documents > 1) fail_second_document();  // a second document that is only a null
  if (documents == 0 && mode_ == Mode::single_value) value.null = true;  // `--set key=`
}

void Walker::OnDocumentStart(const YAML::Mark& mark) {
  ++documents;
  if (documents > 1 && mark.pos == document_start_.pos)
    fail_not_yaml(line_of(mark), "unexpected " + token_at(text_, mark.pos) + " at column " + std::to_string(mark.column + 1));
  if (documents == 2) {
    second_start_ = mark;
    // An explicit `---`: a second document for sure. Otherwise it may be a
    // stuck token (a null document, then another at the same place).
    const auto at = static_cast<std::size_t>(std::max(mark.pos, 0));
    if (text_.compare(at, 3, "---") == 0) fail_second_document();
  }
  if (documents > 2) fail_second_document();
  document_start_ = mark;
  stack_.clear();
  anchors_.clear();  // anchors are per document
  root_done_ = false;
}

void Walker::OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) {
  const auto it = anchors_.find(anchor);
  if (it == anchors_.end()) {
    node(NodeKind::alias, mark, "", "");
    return;
  }
  const Anchored a = it->second;  // a copy: node() may add anchors
  node(a.kind == NodeKind::mapping ? NodeKind::alias_of_mapping : a.kind, mark, a.tag, a.text);
}

void Walker::node(NodeKind kind, const YAML::Mark& mark, const std::string& tag, const std::string& text) {
  if (documents > 1) {
    if (kind != NodeKind::null) fail_second_document();
    return;
  }
  const std::size_t line = line_of(mark);
  if (stack_.empty()) {  // the root
    if (root_done_) return;
    root_done_ = true;
    if (mode_ == Mode::single_value) {
      if (kind != NodeKind::scalar && kind != NodeKind::null) fail("", 0, "expected a single value, got " + describe(kind, text));
      value.null = kind == NodeKind::null;
      value.text = text;
      value.tag = tag;
      value.plain = tag == "?";
      return;
    }
    if (kind == NodeKind::null) {
      root_null = true;
      return;
    }
    if (kind != NodeKind::mapping) fail("", line, "expected a mapping at the top level, got " + describe(kind, text));
    stack_.push_back(Frame{});
    return;
  }
  Frame& f = stack_.back();
  if (f.want_key) {
    if (kind != NodeKind::scalar) fail(f.prefix, line, "expected a key name, got " + describe(kind, text) + " as a key");
    key(f, mark, text);
    return;
  }
  f.want_key = true;
  const std::string path = f.key_path;
  const Schema& schema = loader_.schema();
  if (stack_.size() == 1 && path == kExtendsKey) {
    if (kind != NodeKind::scalar || text.empty())
      fail(path, kind == NodeKind::null ? f.key_line : line,
           "expected the file this one extends, a path relative to it, e.g. paper.yaml; got " + describe(kind, text));
    loader_.set_extends({text, line});
    return;
  }
  if (schema.is_leaf(path)) {
    if (kind != NodeKind::scalar && kind != NodeKind::null)
      fail(path, line, "expected a single value, got " + describe(kind, text));
    RawValue v;
    v.null = kind == NodeKind::null;
    v.text = text;
    v.tag = tag;
    v.plain = tag == "?";
    v.line = v.null ? f.key_line : line;  // a null has no text of its own; yaml-cpp marks the next token
    if (f.key_written != path) v.written_path = f.key_written;
    loader_.set_value(path, std::move(v));
    return;
  }
  if (kind != NodeKind::mapping)
    fail(path, line, "expected a mapping of " + Schema::list(schema.children_of(path)) + ", got " + describe(kind, text));
  Frame child;
  child.prefix = path;
  child.written_prefix = f.key_written;
  stack_.push_back(std::move(child));  // invalidates f
}

void Walker::key(Frame& f, const YAML::Mark& mark, const std::string& name) {
  const std::size_t line = line_of(mark);
  const Schema& schema = loader_.schema();
  if (mode_ == Mode::document && stack_.size() == 1 && name == kExtendsKey) {  // not a schema key: read_chain's
    if (!f.seen.emplace(name, std::pair{line, name}).second) fail(name, line, "duplicate key");
    f.want_key = false;
    f.key_path = f.key_written = name;
    f.key_line = line;
    return;
  }
  const std::string written = f.written_prefix.empty() ? name : f.written_prefix + "." + name;
  const auto [path, alias] = schema.resolve(written);
  const std::string current_name = path.substr(path.rfind('.') == std::string::npos ? 0 : path.rfind('.') + 1);
  if (const auto [pos, inserted] = f.seen.emplace(current_name, std::pair{line, name}); !inserted) {
    const auto& [first_line, first_name] = pos->second;
    std::string problem = "duplicate key (first given at line " + std::to_string(first_line) + ")";
    if (first_name != name)
      problem = "duplicate key (first given at line " + std::to_string(first_line) + " as " + first_name + "; " +
                (first_name == current_name ? name : first_name) + " is a deprecated alias of " + current_name + ")";
    fail(written, line, problem);
  }
  if (!schema.is_leaf(path) && !schema.is_section(path)) fail(written, line, schema.unknown_key_problem(f.prefix, path));
  if (alias != nullptr && written == alias->old_path)
    loader_.warn(written, line, "deprecated alias of " + std::string(alias->new_path), false);
  f.want_key = false;
  f.key_path = path;
  f.key_written = written;
  f.key_line = line;
}

}  // namespace kneectl::config_detail

namespace kneectl {

// The unknown-key suggestions' distance (Schema::unknown_key_problem).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1);
  std::vector<std::size_t> cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t substitution = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, substitution});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace kneectl
