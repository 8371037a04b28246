#include "checked_values.hpp"

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#ifndef AUVTRACK_CHECKED_VALUES
#error "AUVTRACK_CHECKED_VALUES (path of tests/data/checked_values.toml) must be defined"
#endif

namespace auvtrack_test {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// TOML's decimal integers and floats, without '_' separators, inf or nan.
const std::regex& number_pattern() {
  static const std::regex re(R"([+-]?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?)");
  return re;
}
const std::regex& name_pattern() {
  static const std::regex re(R"([A-Za-z_][A-Za-z0-9_]*)");
  return re;
}

}  // namespace

CheckedValues CheckedValues::parse(const std::string& text, const std::string& source) {
  CheckedValues out;
  out.source_ = source;
  std::istringstream in(text);
  std::string raw, table;
  int line_no = 0;
  auto fail = [&](const std::string& why) {
    throw std::runtime_error(source + ":" + std::to_string(line_no) + ": " + why + ": '" +
                             trim(raw) + "'");
  };
  auto to_number = [&](const std::string& token) {
    const std::string t = trim(token);
    if (!std::regex_match(t, number_pattern())) fail("not a number: '" + t + "'");
    return std::strtod(t.c_str(), nullptr);
  };
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = trim(raw.substr(0, raw.find('#')));
    if (line.empty()) continue;
    if (line.front() == '[') {
      if (line.back() != ']') fail("table header without ']'");
      table = trim(line.substr(1, line.size() - 2));
      if (!std::regex_match(table, name_pattern())) fail("bad table name");
      if (out.tables_.count(table)) fail("table [" + table + "] given twice");
      out.tables_[table];
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) fail("expected 'key = value'");
    const std::string key = trim(line.substr(0, eq));
    const std::string value = trim(line.substr(eq + 1));
    if (!std::regex_match(key, name_pattern())) fail("bad key");
    if (table.empty()) fail("key outside a [table]");
    if (out.tables_[table].count(key)) fail("key '" + key + "' given twice in [" + table + "]");
    Value v;
    if (!value.empty() && value.front() == '[') {
      if (value.back() != ']') fail("array without ']' (arrays are on one line)");
      v.is_array = true;
      std::string body = trim(value.substr(1, value.size() - 2));
      if (!body.empty() && body.back() == ',') body.pop_back();  // TOML allows a trailing comma
      if (trim(body).empty()) fail("empty array");
      std::istringstream items(body);
      std::string item;
      while (std::getline(items, item, ',')) v.numbers.push_back(to_number(item));
    } else {
      v.numbers.push_back(to_number(value));
    }
    out.tables_[table][key] = v;
  }
  return out;
}

const CheckedValues& CheckedValues::file() {
  static const CheckedValues values = [] {
    const std::string path = AUVTRACK_CHECKED_VALUES;
    std::ifstream f(path);
    if (!f) throw std::runtime_error("cannot read the checked values file " + path);
    std::ostringstream text;
    text << f.rdbuf();
    return parse(text.str(), path);
  }();
  return values;
}

const CheckedValues::Value& CheckedValues::find(const std::string& table,
                                                const std::string& key) const {
  const auto t = tables_.find(table);
  if (t == tables_.end())
    throw std::runtime_error(source_ + ": no table [" + table + "] (asked for " + key + ")");
  const auto k = t->second.find(key);
  if (k == t->second.end())
    throw std::runtime_error(source_ + ": no key '" + key + "' in [" + table + "]");
  return k->second;
}

double CheckedValues::number(const std::string& table, const std::string& key) const {
  const Value& v = find(table, key);
  if (v.is_array)
    throw std::runtime_error(source_ + ": [" + table + "] " + key + " is an array, not a number");
  return v.numbers.front();
}

std::vector<double> CheckedValues::numbers(const std::string& table, const std::string& key) const {
  const Value& v = find(table, key);
  if (!v.is_array)
    throw std::runtime_error(source_ + ": [" + table + "] " + key + " is a number, not an array");
  return v.numbers;
}

double checked(const std::string& table, const std::string& key) {
  return CheckedValues::file().number(table, key);
}

std::vector<double> checked_vector(const std::string& table, const std::string& key) {
  return CheckedValues::file().numbers(table, key);
}

}  // namespace auvtrack_test
