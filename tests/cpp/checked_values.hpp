#pragma once
/// The checked values the tests compare against, read from tests/data/checked_values.toml
/// (its absolute path is compiled in as AUVTRACK_CHECKED_VALUES). The reader knows only
/// the subset of TOML that file uses: `[table]` headers, `key = number`,
/// `key = [number, ...]` on one line, and `#` comments. Anything else, a duplicate table
/// or key, or a value asked for that the file does not hold throws std::runtime_error
/// naming the file, the line or the table and key: a test never runs on a silent default.

#include <map>
#include <string>
#include <vector>

namespace auvtrack_test {

class CheckedValues {
 public:
  /// Parses `text`; `source` names it in error messages.
  static CheckedValues parse(const std::string& text, const std::string& source);
  /// The data file, read and parsed on first use.
  static const CheckedValues& file();

  /// `key = number` of `[table]`.
  double number(const std::string& table, const std::string& key) const;
  /// `key = [number, ...]` of `[table]`.
  std::vector<double> numbers(const std::string& table, const std::string& key) const;

 private:
  struct Value {
    bool is_array = false;
    std::vector<double> numbers;
  };
  const Value& find(const std::string& table, const std::string& key) const;

  std::string source_;
  std::map<std::string, std::map<std::string, Value>> tables_;
};

/// CheckedValues::file().number(table, key).
double checked(const std::string& table, const std::string& key);
/// CheckedValues::file().numbers(table, key).
std::vector<double> checked_vector(const std::string& table, const std::string& key);

}  // namespace auvtrack_test
