/// @file model.cpp
/// The variable table: lookup, consistency checks, the deterministic GUID, units.
#include "model.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>
#include <stdexcept>

namespace auvtrack::fmi {

const char* to_string(Type t) {
  switch (t) {
    case Type::Real:
      return "Real";
    case Type::Integer:
      return "Integer";
    case Type::Boolean:
      return "Boolean";
    case Type::String:
      return "String";
    case Type::Enumeration:
      return "Enumeration";
  }
  return "?";
}

const char* to_string(Causality c) {
  switch (c) {
    case Causality::Parameter:
      return "parameter";
    case Causality::Input:
      return "input";
    case Causality::Output:
      return "output";
    case Causality::Local:
      return "local";
  }
  return "?";
}

const char* to_string(Variability v) {
  switch (v) {
    case Variability::Fixed:
      return "fixed";
    case Variability::Tunable:
      return "tunable";
    case Variability::Discrete:
      return "discrete";
    case Variability::Continuous:
      return "continuous";
  }
  return "?";
}

const char* to_string(Initial i) {
  switch (i) {
    case Initial::None:
      return "";
    case Initial::Exact:
      return "exact";
    case Initial::Approx:
      return "approx";
    case Initial::Calculated:
      return "calculated";
  }
  return "?";
}

std::string format_real(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);  // shortest round trip
  return std::string(buf, r.ptr);
}

const EnumerationType* ModelInfo::find_enumeration(const std::string& name) const {
  for (const auto& e : enumerations)
    if (e.name == name) return &e;
  return nullptr;
}

unsigned ModelInfo::add(Variable v) {
  if (index_.count(v.name)) throw std::logic_error("duplicate FMU variable " + v.name);
  const auto vr = static_cast<unsigned>(variables_.size());
  index_[v.name] = vr;
  variables_.push_back(std::move(v));
  return vr;
}

const Variable& ModelInfo::at(unsigned vr) const {
  if (vr >= variables_.size()) throw std::logic_error("value reference out of range");
  return variables_[vr];
}

void ModelInfo::set_initial_dependencies(const std::string& name, std::vector<std::string> names) {
  variables_.at(vr(name)).initial_dependencies = std::move(names);
}

unsigned ModelInfo::vr(const std::string& name) const {
  const auto it = index_.find(name);
  if (it == index_.end()) throw std::logic_error("no FMU variable named " + name);
  return it->second;
}

std::vector<unsigned> ModelInfo::derivatives() const {
  std::vector<unsigned> out;
  for (unsigned i = 0; i < variables_.size(); ++i)
    if (!variables_[i].derivative_of.empty()) out.push_back(i);
  return out;
}

std::vector<unsigned> ModelInfo::strings() const {
  std::vector<unsigned> out;
  for (unsigned i = 0; i < variables_.size(); ++i)
    if (variables_[i].type == Type::String) out.push_back(i);
  return out;
}

std::vector<unsigned> ModelInfo::states() const {
  std::vector<unsigned> out;
  for (unsigned d : derivatives()) out.push_back(vr(variables_[d].derivative_of));
  return out;
}

void ModelInfo::check() const {
  auto fail = [](const Variable& v, const std::string& why) {
    throw std::logic_error("FMU variable " + v.name + ": " + why);
  };
  for (const auto& v : variables_) {
    if (v.type == Type::Integer && v.variability == Variability::Continuous)
      fail(v, "an Integer cannot be continuous");
    if (v.type == Type::Integer && !v.unit.empty()) fail(v, "an Integer has no unit");
    if (v.type == Type::Boolean && v.variability == Variability::Continuous)
      fail(v, "a Boolean cannot be continuous");
    if (v.type == Type::Boolean && !v.unit.empty()) fail(v, "a Boolean has no unit");
    if (v.type == Type::Enumeration) {
      const EnumerationType* e = find_enumeration(v.declared_type);
      if (!e) fail(v, "unknown enumeration type " + v.declared_type);
      if (v.variability == Variability::Continuous) fail(v, "an Enumeration cannot be continuous");
      if (v.start && (*v.start < 0 || *v.start >= static_cast<double>(e->items.size())))
        fail(v, "the start value is not an item of " + e->name);
    } else if (!v.declared_type.empty()) {
      fail(v, "only an Enumeration has a declared type");
    }
    if ((v.min || v.max) && v.type != Type::Real && v.type != Type::Integer)
      fail(v, "only Real and Integer variables have min/max");
    if (v.start && ((v.min && *v.start < *v.min) || (v.max && *v.start > *v.max)))
      fail(v, "the start value is outside [min, max]");
    if (v.min && v.max && *v.min > *v.max) fail(v, "min > max");
    for (const auto& d : v.initial_dependencies) {
      if (!has(d)) fail(v, "unknown initial dependency " + d);
      const Causality c = variables_[vr(d)].causality;
      if (c != Causality::Parameter && c != Causality::Input)
        fail(v, "an initial dependency is a parameter or an input: " + d);
    }
    if (v.type == Type::Boolean && v.start && *v.start != 0.0 && *v.start != 1.0)
      fail(v, "a Boolean starts at 0 (false) or 1 (true)");
    if (v.type == Type::String) {
      if (v.causality != Causality::Parameter) fail(v, "a String must be a parameter");
      if (!v.unit.empty()) fail(v, "a String has no unit");
      if (v.start || !v.string_start) fail(v, "a String starts at its string_start");
      if (v.string_start->find('\0') != std::string::npos) fail(v, "a String holds no NUL");
    } else if (v.string_start) {
      fail(v, "only a String has a string_start");
    }
    switch (v.causality) {
      case Causality::Parameter:
        if (v.variability != Variability::Fixed && v.variability != Variability::Tunable)
          fail(v, "a parameter is fixed or tunable");
        if (v.initial != Initial::Exact) fail(v, "a parameter has initial=exact");
        break;
      case Causality::Input:
        if (v.variability != Variability::Continuous && v.variability != Variability::Discrete)
          fail(v, "an input is continuous or discrete");
        if (v.initial != Initial::None) fail(v, "an input has no initial attribute");
        if (!v.start) fail(v, "an input needs a start value");
        break;
      case Causality::Output:
      case Causality::Local:
        if (v.initial == Initial::None) fail(v, "outputs and locals state their initial");
        if (v.causality == Causality::Output && v.variability != Variability::Continuous &&
            v.variability != Variability::Discrete)
          fail(v, "an output is continuous or discrete");
        break;
    }
    const bool has_start = v.start || v.string_start;
    if ((v.initial == Initial::Exact || v.initial == Initial::Approx) && !has_start)
      fail(v, "initial exact/approx needs a start value");
    if (v.initial == Initial::Calculated && has_start) fail(v, "calculated has no start value");
    if (!v.unit.empty() && !find_unit(v.unit)) fail(v, "unknown unit " + v.unit);
    for (const auto& d : v.dependencies)
      if (!has(d)) fail(v, "unknown dependency " + d);
    if (!v.derivative_of.empty()) {
      if (!has(v.derivative_of)) fail(v, "derivative of unknown " + v.derivative_of);
      const auto& s = variables_[vr(v.derivative_of)];
      if (s.type != Type::Real || s.variability != Variability::Continuous)
        fail(v, "the state must be a continuous Real");
    }
  }
}

std::string ModelInfo::canonical_text() const {
  std::ostringstream o;
  o << "fmi2|" << model_name << '|' << version << '|' << co_simulation << model_exchange << '|'
    << format_real(default_experiment.start_time) << '|'
    << format_real(default_experiment.stop_time) << '|' << format_real(default_experiment.step_size)
    << '|' << format_real(default_experiment.tolerance) << '\n';
  for (unsigned i = 0; i < variables_.size(); ++i) {
    const auto& v = variables_[i];
    o << i << '|' << v.name << '|' << to_string(v.type) << '|' << to_string(v.causality) << '|'
      << to_string(v.variability) << '|' << to_string(v.initial) << '|'
      << (v.start          ? format_real(*v.start)
          : v.string_start ? '"' + *v.string_start + '"'
                           : std::string("-"))
      << '|' << v.unit << '|' << v.description << '|' << v.dependencies_known << '|';
    for (const auto& d : v.dependencies) o << d << ',';
    o << '|' << v.derivative_of << '|' << (v.nominal ? format_real(*v.nominal) : "-") << '|'
      << (v.min ? format_real(*v.min) : "-") << '|' << (v.max ? format_real(*v.max) : "-") << '|'
      << v.declared_type << '|';
    for (const auto& d : v.initial_dependencies) o << d << ',';
    o << '\n';
  }
  for (const auto& e : enumerations) {
    o << "enum|" << e.name << '|' << e.description;
    for (const auto& item : e.items) o << '|' << item.name << '=' << item.description;
    o << '\n';
  }
  return o.str();
}

namespace {
std::uint64_t fnv1a(const std::string& text, std::uint64_t basis) {
  std::uint64_t h = basis;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}
}  // namespace

std::string ModelInfo::guid() const {
  const std::string text = canonical_text();
  const std::uint64_t a = fnv1a(text, 0xcbf29ce484222325ULL);
  const std::uint64_t b = fnv1a(text + "#auvtrack", 0x84222325cbf29ce4ULL);
  char buf[48];
  using ull = unsigned long long;
  std::snprintf(buf, sizeof buf, "{%08llx-%04llx-%04llx-%04llx-%012llx}", ull(a >> 32),
                ull((a >> 16) & 0xffff), ull(a & 0xffff), ull(b >> 48), ull(b & 0xffffffffffffULL));
  return buf;
}

const std::vector<Unit>& ModelInfo::units() {
  static const std::vector<Unit> table = {
      {"s", 0, 0, 1, 0, "second"},
      {"m", 0, 1, 0, 0, "metre"},
      {"rad", 0, 0, 0, 1, "radian"},
      {"m/s", 0, 1, -1, 0, "metre per second"},
      {"rad/s", 0, 0, -1, 1, "radian per second"},
      {"m/s2", 0, 1, -2, 0, "metre per second squared"},
      {"rad/s2", 0, 0, -2, 1, "radian per second squared"},
      {"1/s", 0, 0, -1, 0, "per second (derivative gain)"},
      {"1/s2", 0, 0, -2, 0, "per second squared (proportional gain)"},
      {"1/s3", 0, 0, -3, 0, "per second cubed (integral gain)"},
      {"rad/(m.s)", 0, -1, -1, 1, "radian per metre second (adaptation gain)"},
      {"rad.s", 0, 0, 1, 1, "radian second (integral of an angle)"},
      {"kg", 1, 0, 0, 0, "kilogram"},
      {"kg.m2", 1, 2, 0, 0, "kilogram square metre (inertia; quadratic yaw drag)"},
      {"kg/s", 1, 0, -1, 0, "kilogram per second (linear drag)"},
      {"kg/m", 1, -1, 0, 0, "kilogram per metre (quadratic drag)"},
      {"kg.m2/s", 1, 2, -1, 0, "kilogram square metre per second (linear yaw drag)"},
      {"kg.m", 1, 1, 0, 0, "kilogram metre (an estimate scaled by m33 / m22)"},
      {"N", 1, 1, -2, 0, "newton"},
      {"N.m", 1, 2, -2, 0, "newton metre"},
      {"N.m2", 1, 3, -2, 0, "newton square metre (an estimate scaled by m33 / m22)"},
      {"m/s1.5", 0, 0, 0, 0, "metre per second per square root of a second (speed noise)", false},
      {"rad/s0.5", 0, 0, 0, 0, "radian per square root of a second (direction noise)", false},
  };
  return table;
}

const Unit* ModelInfo::find_unit(const std::string& name) {
  for (const auto& u : units())
    if (u.name == name) return &u;
  return nullptr;
}

const std::vector<LogCategory>& ModelInfo::log_categories() {
  static const std::vector<LogCategory> table = {
      {"logStatusWarning", "Warnings (always logged)", false},
      {"logStatusError", "Errors: bad parameters, illegal calls, solver failures (always logged)",
       false},
      {"logStatusFatal", "Fatal errors: out of memory, internal errors (always logged)", false},
      {"logCalls", "Every fmi2 function call with its arguments (debug)", true},
      {"logSolver", "Model construction, solver restarts and statistics (debug)", true},
  };
  return table;
}

Values::Values(const ModelInfo& info) : info_(&info), v_(info.size(), 0.0), s_(info.size()) {
  for (unsigned i = 0; i < info.size(); ++i) {
    if (info.at(i).start) v_[i] = *info.at(i).start;
    if (info.at(i).string_start) s_[i] = *info.at(i).string_start;
  }
}

int Values::integer(const std::string& name) const { return static_cast<int>(v_[info_->vr(name)]); }

namespace {
[[noreturn]] void unsupported(const char* what) {
  throw std::logic_error(std::string(what) + " is not provided by this model");
}
}  // namespace

void Model::do_step(const Values&, double) { unsupported("co-simulation"); }
void Model::set_time(double) { unsupported("model exchange"); }
void Model::set_continuous_states(const double*, std::size_t) { unsupported("model exchange"); }
void Model::get_continuous_states(double*, std::size_t) const { unsupported("model exchange"); }
void Model::get_derivatives(const Values&, double*, std::size_t) const {
  unsupported("model exchange");
}

}  // namespace auvtrack::fmi
