// Reading a scenario's TOML with the loader's messages: every value read
// through it names "file:line:col: key: what" (or "--set" for an override),
// the one form of docs/scenarios.md. Shared by the loader (scenario.cpp) and
// the readers of sections of their own (workload_keys.cpp). Private to the
// scenario layer.
#ifndef MRTA_TOML_READER_HPP
#define MRTA_TOML_READER_HPP

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <string_view>

#include "errors.hpp"
#include "scenario_rules.hpp"
#include "toml.hpp"

namespace mrta {

// Parses a TOML document, a syntax error refused as ScenarioError
// "source:line:col: what" (duplicate keys and tables named). The scenario
// loader's parser, shared with the claims files.
toml::table parse_toml_document(std::string_view text, const std::string& source);

class TomlReader {
 public:
  explicit TomlReader(std::string source) : source_(std::move(source)) {}

  [[nodiscard]] std::string where(const toml::node* node) const {
    if (node == nullptr) {
      return source_;
    }
    // Values given with --set are parsed from a document named "--set" (or
    // built without a source at all): report them as such, not as the file.
    const auto& path = node->source().path;
    if (node->source().begin.line == 0 || (path && *path == "--set")) {
      return "--set";
    }
    return fmt::format("{}:{}:{}", source_, node->source().begin.line, node->source().begin.column);
  }
  [[noreturn]] void fail(const toml::node* node, std::string_view key,
                         std::string_view what) const {
    const std::string at = where(node);
    throw ScenarioError(fmt::format("{}: {}: {}", at, key, what), location_of(at, key));
  }

  void check_keys(const toml::table& table, std::string_view prefix,
                  const std::set<std::string, std::less<>>& allowed) const {
    for (const auto& [key, node] : table) {
      if (!allowed.contains(key.str())) {
        fail(&node, join(prefix, key.str()), "unknown key");
      }
    }
  }

  static std::string join(std::string_view prefix, std::string_view key) {
    return prefix.empty() ? std::string(key) : fmt::format("{}.{}", prefix, key);
  }

  std::int64_t integer(const toml::table& table, std::string_view prefix, std::string_view key,
                       std::int64_t fallback, IntRange range) const {
    const toml::node* node = table.get(key);
    if (node == nullptr) {
      return fallback;
    }
    const auto value = node->value_exact<std::int64_t>();
    if (!value) {
      fail(node, join(prefix, key), fmt::format("expected an integer, got {}", type_name(*node)));
    }
    if (!range.contains(*value)) {
      fail(node, join(prefix, key), range_text(*value, range));
    }
    return *value;
  }

  double number(const toml::node* node, std::string_view key) const {
    if (const auto i = node->value_exact<std::int64_t>()) {
      return static_cast<double>(*i);
    }
    if (const auto d = node->value_exact<double>()) {
      if (!std::isfinite(*d)) {
        fail(node, key, "expected a finite number");
      }
      return *d;
    }
    fail(node, key, fmt::format("expected a number, got {}", type_name(*node)));
  }

  bool boolean(const toml::table& table, std::string_view prefix, std::string_view key,
               bool fallback) const {
    const toml::node* node = table.get(key);
    if (node == nullptr) {
      return fallback;
    }
    const auto value = node->value_exact<bool>();
    if (!value) {
      fail(node, join(prefix, key),
           fmt::format("expected true or false, got {}", type_name(*node)));
    }
    return *value;
  }

  std::string string(const toml::node* node, std::string_view key) const {
    const auto value = node->value_exact<std::string>();
    if (!value) {
      fail(node, key, fmt::format("expected a string, got {}", type_name(*node)));
    }
    return *value;
  }

  const toml::table* table_or_null(const toml::table& parent, std::string_view key) const {
    const toml::node* node = parent.get(key);
    if (node == nullptr) {
      return nullptr;
    }
    if (!node->is_table()) {
      fail(node, key, fmt::format("expected a table, got {}", type_name(*node)));
    }
    return node->as_table();
  }

  static std::string type_name(const toml::node& node) {
    switch (node.type()) {
      case toml::node_type::table: return "a table";
      case toml::node_type::array: return "an array";
      case toml::node_type::string: return "a string";
      case toml::node_type::integer: return "an integer";
      case toml::node_type::floating_point: return "a float";
      case toml::node_type::boolean: return "a boolean";
      default: return "a date or time";
    }
  }

 private:
  std::string source_;
};

}  // namespace mrta

#endif  // MRTA_TOML_READER_HPP
