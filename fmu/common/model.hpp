#pragma once
/// @file model.hpp
/// The version-independent FMU layer: the variable table type and the interface one FMU
/// implements. The same table gives the FMI 2.0 and the FMI 3.0 modelDescription.xml.
///
/// Every FMU in fmu/<Name>/ defines exactly one function, `fmu_definition()`, returning a
/// Definition: its variable table (ModelInfo) and a factory for its Model. Everything
/// else (the fmi2* and fmi3* entry points, the call-sequence state machine, logging, FMU state
/// serialization, modelDescription.xml and documentation/index.html) is generated from
/// that table by this layer, so value references, names and the XML cannot drift.
///
/// Value references are the positions in the table (0, 1, ...), one space for all types.
/// Integer, Enumeration and Boolean variables are stored as doubles in Values (exact for
/// |n| < 2^53; a Boolean is 0 or 1). An Enumeration is an Integer in FMI 2.0
/// (fmi2GetInteger) and an Enumeration in FMI 3.0 (fmi3GetInt64). String variables (parameters
/// only) are kept in a separate string store of Values; their slot among the doubles stays 0.
///
/// This header does not include the FMI headers: the XML generator (a host program) and
/// the model files use it without fmpy's c-code.

#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace auvtrack::fmi {

enum class Type { Real, Integer, Boolean, String, Enumeration };
enum class Causality { Parameter, Input, Output, Local };
enum class Variability { Fixed, Tunable, Discrete, Continuous };
/// Initial attribute; None = not written (inputs: FMI 2.0 forbids it there).
enum class Initial { None, Exact, Approx, Calculated };
enum class Interface { ModelExchange, CoSimulation };

const char* to_string(Type t);
const char* to_string(Causality c);
const char* to_string(Variability v);
const char* to_string(Initial i);
/// Shortest decimal text that reads back as exactly `x` ("0.1", "1e-08", "215").
std::string format_real(double x);

/// A unit with its SI base-unit exponents (FMI 2.0 UnitDefinitions/BaseUnit).
struct Unit {
  std::string name;  ///< e.g. "N.m", "kg.m2/s"
  int kg = 0, m = 0, s = 0, rad = 0;
  std::string description;
  /// false: no BaseUnit (FMI 2.0 exponents are integers; m/s^1.5 has none).
  bool has_base_unit = true;
};

/// A named choice (TypeDefinitions: FMI 2.0 SimpleType/Enumeration, FMI 3.0
/// EnumerationType); items valued 0, 1, ... in order.
struct EnumerationType {
  std::string name;  ///< e.g. "PathType"
  std::string description;
  struct Item {
    std::string name;
    std::string description;
  };
  std::vector<Item> items;
};

/// One row of the variable table.
struct Variable {
  std::string name;
  Type type = Type::Real;
  Causality causality = Causality::Local;
  Variability variability = Variability::Continuous;
  Initial initial = Initial::None;
  std::optional<double> start;  ///< required for parameters and inputs (not String ones)
  /// A String variable's start value (required: String variables are parameters).
  std::optional<std::string> string_start;
  std::string unit;  ///< "" = dimensionless / none; else a Unit name
  std::string description;
  /// The physical range (Real, Integer): written as min/max, the same bounds the core checks.
  std::optional<double> min, max;
  /// An Enumeration's type name (ModelInfo::enumerations).
  std::string declared_type;
  /// Direct dependencies, by name (ModelStructure: outputs on inputs/states, derivatives
  /// on states/inputs). Empty with `dependencies_known` = depends on none.
  std::vector<std::string> dependencies;
  bool dependencies_known = true;
  /// InitialUnknowns (initialization mode): the parameters and inputs an output, state or
  /// derivative depends on at the start time, by name.
  std::vector<std::string> initial_dependencies;
  /// For a state derivative der(x): the name of x.
  std::string derivative_of;
  /// Nominal value (continuous states: fmi2GetNominalsOfContinuousStates); none = 1.
  std::optional<double> nominal;
};

struct DefaultExperiment {
  double start_time = 0.0;
  double stop_time = 600.0;
  double step_size = 0.1;
  double tolerance = 1e-8;
};

/// A log category (LogCategories in the XML; fmi2SetDebugLogging selects them).
struct LogCategory {
  std::string name;
  std::string description;
  bool debug = true;  ///< false: always logged (warnings, errors), true: only when enabled
};

/// The whole table of one FMU.
class ModelInfo {
 public:
  std::string model_name;   ///< also the modelIdentifier (the .so name)
  std::string description;  ///< one line (modelDescription description attribute)
  std::string version;      ///< model version (the auvtrack version)
  bool co_simulation = true;
  bool model_exchange = false;
  DefaultExperiment default_experiment{};
  std::vector<EnumerationType> enumerations;

  const EnumerationType* find_enumeration(const std::string& name) const;
  /// Append a variable; its value reference is its position. Returns it.
  unsigned add(Variable v);
  const std::vector<Variable>& variables() const noexcept { return variables_; }
  std::size_t size() const noexcept { return variables_.size(); }
  const Variable& at(unsigned vr) const;
  /// Set the InitialUnknowns dependencies of variable `name` (Variable::initial_dependencies).
  void set_initial_dependencies(const std::string& name, std::vector<std::string> names);
  /// Value reference of a variable by name; throws std::logic_error if unknown.
  unsigned vr(const std::string& name) const;
  bool has(const std::string& name) const { return index_.count(name) != 0; }
  /// The continuous states (variables named by some derivative_of), in derivative order,
  /// and the derivatives themselves.
  std::vector<unsigned> states() const;
  std::vector<unsigned> derivatives() const;
  std::size_t number_of_continuous_states() const { return derivatives().size(); }
  /// The String variables' value references, ascending.
  std::vector<unsigned> strings() const;

  /// Throws std::logic_error if the table is inconsistent (missing start values, unknown
  /// units or dependencies, illegal causality/variability/initial combinations).
  void check() const;
  /// Deterministic GUID: a 128-bit hash of the canonical table text, as {8-4-4-4-12}.
  std::string guid() const;
  /// The canonical table text the GUID hashes.
  std::string canonical_text() const;

  static const std::vector<Unit>& units();
  static const Unit* find_unit(const std::string& name);
  static const std::vector<LogCategory>& log_categories();

 private:
  std::vector<Variable> variables_;
  std::map<std::string, unsigned> index_;
};

/// Current values of all variables, indexed by value reference.
class Values {
 public:
  explicit Values(const ModelInfo& info);  ///< the start values (0 where none)
  double operator[](unsigned vr) const { return v_[vr]; }
  double& operator[](unsigned vr) { return v_[vr]; }
  double real(const std::string& name) const { return v_[info_->vr(name)]; }
  /// An Integer variable's value.
  int integer(const std::string& name) const;
  /// A Boolean variable's value.
  bool boolean(const std::string& name) const { return v_[info_->vr(name)] != 0.0; }
  /// A String variable's value (by name or value reference; "" for other types).
  const std::string& string(const std::string& name) const { return s_[info_->vr(name)]; }
  const std::string& string_at(unsigned vr) const { return s_[vr]; }
  void set_string(unsigned vr, std::string text) { s_[vr] = std::move(text); }
  std::size_t size() const noexcept { return v_.size(); }
  const std::vector<double>& data() const noexcept { return v_; }
  std::vector<double>& data() noexcept { return v_; }
  const ModelInfo& info() const noexcept { return *info_; }

 private:
  const ModelInfo* info_;
  std::vector<double> v_;
  std::vector<std::string> s_;  ///< the String variables' values (by vr; "" elsewhere)
};

/// What fmi2SetupExperiment / fmi3EnterInitializationMode said.
struct Experiment {
  double start_time = 0.0;
  bool tolerance_defined = false;
  double tolerance = 0.0;
  bool stop_time_defined = false;
  double stop_time = 0.0;
};

/// The model behind one FMU instance, built from the parameter values when
/// initialization ends. Implementations throw auvtrack::Error subclasses for bad values
/// (mapped to fmi2Error / fmi3Error) and nothing else for expected failures.
class Model {
 public:
  virtual ~Model() = default;
  virtual double time() const = 0;
  /// Write the outputs and calculated locals for the current time, states and inputs.
  virtual void update(Values& values) const = 0;
  /// Co-simulation: integrate from time() to exactly t with the inputs in `values` held.
  virtual void do_step(const Values& values, double t);
  /// Numbers from which restore() continues at the current time (no pointers).
  virtual std::vector<double> save() const = 0;
  /// Continue from save()'s numbers (reinitializes any solver).
  virtual void restore(const std::vector<double>& numbers) = 0;

  /// Model exchange (the defaults throw: only FMUs declaring ModelExchange override).
  virtual void set_time(double t);
  virtual void set_continuous_states(const double* x, std::size_t n);
  virtual void get_continuous_states(double* x, std::size_t n) const;
  virtual void get_derivatives(const Values& values, double* dx, std::size_t n) const;
};

/// Builds the model from the parameter and input values at the experiment's start time.
using Factory = std::function<std::unique_ptr<Model>(const Values& values,
                                                     const Experiment& experiment, Interface kind)>;

struct Definition {
  ModelInfo info;
  Factory create;
};

}  // namespace auvtrack::fmi

/// Defined once per FMU (fmu/<Name>/<Name>.cpp).
const auvtrack::fmi::Definition& fmu_definition();
