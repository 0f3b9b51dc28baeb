// Reading a claims file (docs/claims.md, "The claims file"): the [study]
// table, the scenarios and the claims, every expression parsed with the
// line and column of each of its characters in the file.
#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <mrta/claims.hpp>

#include "claim_expression.hpp"
#include "errors.hpp"
#include "input_file.hpp"
#include "toml.hpp"
#include "toml_reader.hpp"

namespace mrta {
namespace {

namespace fs = std::filesystem;
using claims::Position;

// The file position of every byte of a string value as toml++ decoded it,
// walking its source text from the opening quote: literal strings map one
// to one, a basic string's escape sequence maps all its bytes to the
// backslash, and a multi-line string's line-ending backslash maps to
// nothing. Falls back to the value's start where the text does not match.
std::vector<Position> string_positions(std::string_view text, const toml::node& node,
                                       const std::string& decoded) {
  const auto begin = node.source().begin;
  const Position start{static_cast<int>(begin.line), static_cast<int>(begin.column)};
  std::vector<Position> fallback(decoded.size() + 1, start);
  std::size_t offset = 0;
  for (std::size_t line = 1; line < begin.line; ++line) {
    offset = text.find('\n', offset);
    if (offset == std::string_view::npos) {
      return fallback;
    }
    ++offset;
  }
  offset += begin.column - 1;
  if (offset >= text.size()) {
    return fallback;
  }
  int line = start.line;
  int column = start.column;
  const auto advance = [&](std::size_t n) {
    for (std::size_t i = 0; i < n && offset < text.size(); ++i, ++offset) {
      if (text[offset] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
  };
  const char quote = text[offset];
  if (quote != '"' && quote != '\'') {
    return fallback;
  }
  const bool multi_line = text.substr(offset, 3) == std::string(3, quote);
  advance(multi_line ? 3 : 1);
  if (multi_line && offset < text.size() && (text[offset] == '\n' || text[offset] == '\r')) {
    advance(text[offset] == '\r' ? 2 : 1);  // the newline right after the delimiter is trimmed
  }
  std::vector<Position> out;
  out.reserve(decoded.size() + 1);
  while (out.size() < decoded.size()) {
    if (offset >= text.size()) {
      return fallback;
    }
    const char c = text[offset];
    if (quote == '"' && c == '\\') {
      const char kind = offset + 1 < text.size() ? text[offset + 1] : '\0';
      if (multi_line && (kind == ' ' || kind == '\t' || kind == '\n' || kind == '\r')) {
        advance(1);
        while (offset < text.size() && std::isspace(static_cast<unsigned char>(text[offset]))) {
          advance(1);
        }
        continue;
      }
      const Position here{line, column};
      std::size_t raw = 2;
      std::size_t bytes = 1;
      if (kind == 'u' || kind == 'U') {
        raw = kind == 'u' ? 6 : 10;
        const unsigned long code =
            std::strtoul(std::string(text.substr(offset + 2, raw - 2)).c_str(), nullptr, 16);
        bytes = code < 0x80 ? 1 : code < 0x800 ? 2 : code < 0x10000 ? 3 : 4;
      }
      for (std::size_t i = 0; i < bytes; ++i) {
        out.push_back(here);
      }
      advance(raw);
      continue;
    }
    if (multi_line && c == '\r' && offset + 1 < text.size() && text[offset + 1] == '\n' &&
        decoded[out.size()] == '\n') {
      out.push_back({line, column});  // toml++ reads CRLF as one '\n'
      advance(2);
      continue;
    }
    out.push_back({line, column});
    advance(1);
  }
  out.push_back({line, column});
  return out;
}

bool valid_id(std::string_view id, bool claim) {
  if (id.empty()) {
    return false;
  }
  const bool first_ok = std::isalpha(static_cast<unsigned char>(id[0])) != 0 || id[0] == '_' ||
                        (claim && std::isdigit(static_cast<unsigned char>(id[0])) != 0);
  if (!first_ok) {
    return false;
  }
  for (const char c : id) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' ||
                    (claim && (c == '-' || c == '.'));
    if (!ok) {
      return false;
    }
  }
  return true;
}

ClaimMargin read_margin(const TomlReader& reader, const toml::node& node, std::string_view key) {
  ClaimMargin margin;
  if (const auto text = node.value_exact<std::string>()) {
    std::string_view s = *text;
    while (!s.empty() && s.back() == ' ') {
      s.remove_suffix(1);
    }
    if (!s.ends_with('%')) {
      reader.fail(&node, key,
                  fmt::format("'{}': expected a number or a percentage such as \"1%\"", *text));
    }
    s.remove_suffix(1);
    std::size_t used = 0;
    double value = -1;
    try {
      value = std::stod(std::string(s), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != s.size() || !std::isfinite(value) || value < 0) {
      reader.fail(&node, key,
                  fmt::format("'{}': expected a percentage >= 0 such as \"1%\"", *text));
    }
    margin.relative = true;
    margin.value = value / 100.0;
    return margin;
  }
  margin.value = reader.number(&node, key);
  if (margin.value < 0) {
    reader.fail(&node, key, fmt::format("{}: a margin is >= 0", margin.value));
  }
  return margin;
}

}  // namespace

ClaimsFile parse_claims_file(std::string_view text, const std::string& source_name,
                             const fs::path& base) {
  const toml::table root = parse_toml_document(text, source_name);
  const TomlReader reader(source_name);
  reader.check_keys(root, "", {"study", "scenarios", "claim"});
  ClaimsFile file;
  file.path = source_name;
  file.name = fs::path(source_name).stem().string();

  if (const toml::table* study = reader.table_or_null(root, "study")) {
    reader.check_keys(*study, "study", {"name", "replications", "confidence"});
    if (const toml::node* name = study->get("name")) {
      file.name = reader.string(name, "study.name");
      if (!valid_id(file.name, true)) {
        reader.fail(name, "study.name",
                    fmt::format("'{}': letters, digits, '-', '_' and '.'", file.name));
      }
    }
    if (study->get("replications") != nullptr) {
      file.replications = reader.integer(*study, "study", "replications", 0, {1, 1'000'000});
    }
    if (const toml::node* confidence = study->get("confidence")) {
      file.confidence = reader.number(confidence, "study.confidence");
      if (!(file.confidence > 0.5 && file.confidence < 1)) {
        reader.fail(confidence, "study.confidence",
                    fmt::format("{}: expected a number in (0.5, 1), e.g. 0.95", file.confidence));
      }
    }
  }

  const toml::table* scenarios = reader.table_or_null(root, "scenarios");
  if (scenarios == nullptr || scenarios->empty()) {
    reader.fail(nullptr, "scenarios",
                "the file has no scenario: add a [scenarios.<id>] table with file = \"...\"");
  }
  for (const auto& [key, node] : *scenarios) {
    const std::string id(key.str());
    const std::string prefix = "scenarios." + id;
    if (!valid_id(id, false)) {
      reader.fail(&node, prefix,
                  "a scenario id is letters, digits and '_', starting with a letter or '_'");
    }
    const toml::table* table = node.as_table();
    if (table == nullptr) {
      reader.fail(&node, prefix,
                  fmt::format("expected a table, got {}", TomlReader::type_name(node)));
    }
    reader.check_keys(*table, prefix, {"file", "set", "results"});
    ClaimsScenario scenario;
    scenario.id = id;
    scenario.where = location_of(reader.where(&node), prefix);
    const toml::node* file_node = table->get("file");
    const toml::node* results_node = table->get("results");
    if ((file_node == nullptr) == (results_node == nullptr)) {
      reader.fail(&node, prefix,
                  "give either file = \"SCENARIO.toml\" (run by mrtasim claims) or results = "
                  "\"DIR\" (an earlier run's result directory), not both or neither");
    }
    if (file_node != nullptr) {
      scenario.file = base / reader.string(file_node, prefix + ".file");
    } else {
      scenario.results = base / reader.string(results_node, prefix + ".results");
    }
    if (const toml::node* set = table->get("set")) {
      if (file_node == nullptr) {
        reader.fail(set, prefix + ".set", "set = [...] applies to a scenario file, not to results");
      }
      const toml::array* array = set->as_array();
      if (array == nullptr) {
        reader.fail(set, prefix + ".set",
                    "expected an array of \"key.path=value\" strings, e.g. "
                    "[\"transfer.range=\\\"all\\\"\"]");
      }
      for (const toml::node& element : *array) {
        const std::string value = reader.string(&element, prefix + ".set");
        if (value.find('=') == std::string::npos) {
          reader.fail(&element, prefix + ".set",
                      fmt::format("'{}': expected \"key.path=value\"", value));
        }
        scenario.overrides.push_back(value);
      }
    }
    file.scenarios.push_back(std::move(scenario));
  }

  const toml::node* claim_node = root.get("claim");
  const toml::array* claims = claim_node != nullptr ? claim_node->as_array() : nullptr;
  if (claim_node != nullptr && (claims == nullptr || !claims->is_array_of_tables())) {
    reader.fail(claim_node, "claim", "expected [[claim]] tables");
  }
  if (claims == nullptr || claims->empty()) {
    reader.fail(nullptr, "claim", "the file has no claim: add a [[claim]] table");
  }
  std::set<std::string, std::less<>> ids;
  for (const toml::node& element : *claims) {
    const toml::table& table = *element.as_table();
    reader.check_keys(table, "claim", {"id", "text", "scenario", "expr", "margin"});
    Claim claim;
    const toml::node* id = table.get("id");
    if (id == nullptr) {
      reader.fail(&element, "claim.id", "every claim needs an id");
    }
    claim.id = reader.string(id, "claim.id");
    if (!valid_id(claim.id, true)) {
      reader.fail(id, "claim.id", fmt::format("'{}': letters, digits, '-', '_' and '.'", claim.id));
    }
    if (!ids.insert(claim.id).second) {
      reader.fail(id, "claim.id", fmt::format("'{}' is the id of an earlier claim", claim.id));
    }
    if (const toml::node* text_node = table.get("text")) {
      claim.text = reader.string(text_node, "claim.text");
    }
    if (const toml::node* scenario = table.get("scenario")) {
      claim.scenario = reader.string(scenario, "claim.scenario");
      bool known = false;
      for (const ClaimsScenario& s : file.scenarios) {
        known = known || s.id == claim.scenario;
      }
      if (!known) {
        std::vector<std::string> names;
        for (const ClaimsScenario& s : file.scenarios) {
          names.push_back(s.id);
        }
        reader.fail(scenario, "claim.scenario",
                    fmt::format("unknown scenario '{}' (the file's scenarios: {})", claim.scenario,
                                fmt::join(names, ", ")));
      }
    } else if (file.scenarios.size() == 1) {
      claim.scenario = file.scenarios.front().id;
    } else {
      reader.fail(&element, "claim.scenario",
                  fmt::format("claim '{}': the file has several scenarios: say which with "
                              "scenario = \"<id>\"",
                              claim.id));
    }
    if (const toml::node* margin = table.get("margin")) {
      claim.margin = read_margin(reader, *margin, "claim.margin");
    }
    const toml::node* expr = table.get("expr");
    if (expr == nullptr) {
      reader.fail(&element, "claim.expr",
                  fmt::format("claim '{}' has no expr, e.g. expr = \"argmax(completed_window) "
                              "== auction\"",
                              claim.id));
    }
    claim.expression = reader.string(expr, "claim.expr");
    const std::vector<Position> positions = string_positions(text, *expr, claim.expression);
    claim.where =
        SourceLocation{source_name, positions.front().line, positions.front().column, "claim.expr"};
    claim.parsed = claims::parse(claim.expression, source_name, "claim.expr", positions);
    file.claims.push_back(std::move(claim));
  }
  return file;
}

ClaimsFile read_claims_file(const fs::path& path) {
  const std::string text = read_input_file(path, "claims", kMaxScenarioBytes);
  return parse_claims_file(text, path.string(), path.parent_path());
}

}  // namespace mrta
