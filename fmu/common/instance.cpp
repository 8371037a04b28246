/// @file instance.cpp
/// The version-independent instance: state machine transitions, values, logging, FMU
/// states.
#include "instance.hpp"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstring>
#include <sstream>
#include <type_traits>

namespace auvtrack::fmi {

const char* mode_name(unsigned mode, Api api) {
  switch (mode) {
    case kInstantiated:
      return "Instantiated";
    case kInitializationMode:
      return "InitializationMode";
    case kEventMode:
      return "EventMode";
    case kContinuousTimeMode:
      return "ContinuousTimeMode";
    case kStepComplete:
      return api == Api::Fmi3 ? "StepMode" : "StepComplete";
    case kStepFailed:
      return "StepFailed";
    case kStepCanceled:
      return "StepCanceled";
    case kTerminated:
      return "Terminated";
    case kError:
      return "Error";
    case kFatal:
      return "Fatal";
  }
  return "?";
}

namespace {

std::string number(double x) { return format_real(x); }

bool is_calculated(const Variable& v) {
  return v.causality == Causality::Output || v.causality == Causality::Local;
}

/// The serialized form: magic, the model GUID (fixed width), count, doubles.
constexpr char kSerialMagic[8] = {'A', 'U', 'V', 'F', 'M', 'U', '2', '\0'};
constexpr std::size_t kGuidBytes = 40;
constexpr std::size_t kSerialHead = sizeof kSerialMagic + kGuidBytes + sizeof(std::uint64_t);
/// No auvtrack FMU state holds more numbers than this (they hold about 100, plus a sixth
/// of the length of their String parameters).
constexpr std::uint64_t kMaxStateNumbers = 1u << 20;
constexpr double kFormatVersion = 1.0;

/// The GUID as stored in a serialized state: fixed width, NUL padded.
std::array<char, kGuidBytes> guid_field(const std::string& guid) {
  std::array<char, kGuidBytes> field{};
  std::memcpy(field.data(), guid.data(), std::min(guid.size(), kGuidBytes - 1));
  return field;
}

/// The one reader of serialized FMU state bytes: every length is checked against the
/// buffer before it is used (no size arithmetic that can wrap), nothing is allocated
/// before the count is known to match the buffer.
std::vector<double> read_state_bytes(const char* bytes, std::size_t size, const std::string& guid,
                                     const std::string& function) {
  if (!bytes) throw Refused(function + ": serializedState is NULL");
  if (size < kSerialHead)
    throw Refused(function + ": " + std::to_string(size) +
                  " bytes are too short for a "
                  "serialized auvtrack FMU state (at least " +
                  std::to_string(kSerialHead) + ")");
  if (std::memcmp(bytes, kSerialMagic, sizeof kSerialMagic) != 0)
    throw Refused(function + ": not a serialized auvtrack FMU state (wrong magic)");
  if (std::memcmp(bytes + sizeof kSerialMagic, guid_field(guid).data(), kGuidBytes) != 0)
    throw Refused(function + ": the state belongs to another FMU (GUID differs)");
  std::uint64_t count = 0;
  std::memcpy(&count, bytes + sizeof kSerialMagic + kGuidBytes, sizeof count);
  const std::size_t payload = size - kSerialHead;
  if (count > kMaxStateNumbers || payload % sizeof(double) != 0 ||
      count != payload / sizeof(double))
    throw Refused(function + ": the state declares " + std::to_string(count) + " numbers, its " +
                  std::to_string(size) + " bytes hold " + std::to_string(payload / sizeof(double)) +
                  (payload % sizeof(double) ? " and a partial one" : "") + " (at most " +
                  std::to_string(kMaxStateNumbers) + " allowed)");
  std::vector<double> numbers(static_cast<std::size_t>(count));
  if (count) std::memcpy(numbers.data(), bytes + kSerialHead, payload);
  return numbers;
}

/// What is wrong with an experiment set-up ("" if nothing): SetupExperiment's
/// checks, also applied to the set-up stored in an FMU state.
std::string experiment_problem(const Experiment& e) {
  if (e.tolerance_defined && !(std::isfinite(e.tolerance) && e.tolerance > 0))
    return "tolerance must be finite and > 0 (got " + number(e.tolerance) + ")";
  if (!std::isfinite(e.start_time)) return "startTime must be finite";
  if (e.stop_time_defined && !(std::isfinite(e.stop_time) && e.stop_time >= e.start_time))
    return "stopTime must be finite and >= startTime (got " + number(e.stop_time) + ")";
  return "";
}

/// The parameters and inputs that differ from their start values ("kp = 1e+308, ...").
std::string set_away_from_defaults(const Values& values) {
  std::string out;
  for (unsigned i = 0; i < values.size(); ++i) {
    const Variable& v = values.info().at(i);
    if (v.string_start && values.string_at(i) != *v.string_start)
      out += (out.empty() ? "" : ", ") + v.name + " = \"" + values.string_at(i) + '"';
    if (is_calculated(v) || !v.start || values[i] == *v.start) continue;
    out += (out.empty() ? "" : ", ") + v.name + " = " + number(values[i]);
  }
  return out.empty() ? "all at their defaults" : "set away from their defaults: " + out;
}

/// `message` followed by the values set away from their defaults, unless it lists them.
std::string with_values_set(const std::string& message, const Values& values) {
  const std::string context = set_away_from_defaults(values);
  if (message.find(context) != std::string::npos) return message;
  return message + " (" + context + ")";
}

/// Throws auvtrack::Error unless `value` (calculated variable `name`) is finite.
void require_finite_result(const std::string& name, double value, double t, const Values& values) {
  if (!std::isfinite(value))
    throw auvtrack::Error(name + " evaluated to " + number(value) + " at t = " + number(t) +
                          " s: the parameters or inputs are too extreme for finite "
                          "arithmetic (" +
                          set_away_from_defaults(values) + ")");
}

}  // namespace

Instance::Instance(const Definition& definition, Interface kind, std::string name, Logger logger,
                   bool logging_on, Api api)
    : def_(definition),
      kind_(kind),
      name_(std::move(name)),
      logger_(std::move(logger)),
      api_(api),
      guid_(definition.info.guid()),
      values_(definition.info) {
  if (logging_on)
    for (const auto& c : ModelInfo::log_categories())
      if (c.debug) enabled_.insert(c.name);
}

Instance::~Instance() { magic_ = 0; }

Instance* Instance::from(void* c) {
  auto* i = static_cast<Instance*>(c);
  return (i && i->magic_ == kMagic) ? i : nullptr;
}

void Instance::log(Status status, const char* category, const std::string& message) {
  if (status > worst_) worst_ = status;
  if (status == kOK && !enabled(category)) return;
  if (logger_) logger_(status, category, message);
}

std::string Instance::fn(const char* suffix) const {
  return std::string(api_ == Api::Fmi3 ? "fmi3" : "fmi2") + suffix;
}

void Instance::require(Interface kind, const char* function) const {
  if (kind != kind_)
    throw CallError(std::string(function) + " is a " +
                    (kind == Interface::CoSimulation ? "co-simulation" : "model exchange") +
                    " function; this instance was instantiated for " +
                    (kind_ == Interface::CoSimulation ? "co-simulation" : "model exchange"));
}

const Variable& Instance::variable(unsigned vr, unsigned types, const char* function) const {
  if (vr >= info().size())
    throw CallError(std::string(function) + ": unknown value reference " + std::to_string(vr));
  const Variable& v = info().at(vr);
  const auto& all = info().variables();
  const auto wanted = [&](const Variable& x) { return (type_bit(x.type) & types) != 0; };
  std::string names;  // the wanted types, for the messages
  for (Type t : {Type::Real, Type::Integer, Type::Boolean, Type::String, Type::Enumeration})
    if (type_bit(t) & types) names += (names.empty() ? "" : " or ") + std::string(to_string(t));
  if (!wanted(v) && std::none_of(all.begin(), all.end(), wanted))
    throw CallError(std::string(function) + ": the FMU has no " + names +
                    " variables (value reference " + std::to_string(vr) + ")");
  if (!wanted(v))
    throw CallError(std::string(function) + ": value reference " + std::to_string(vr) + " (" +
                    v.name + ") is " +
                    (v.type == Type::Integer || v.type == Type::Enumeration ? "an " : "a ") +
                    to_string(v.type) + " variable");
  return v;
}

std::unique_ptr<Model> Instance::build_model(const Values& values,
                                             const Experiment& experiment) const {
  for (unsigned i = 0; i < info().size(); ++i) {
    const Variable& v = info().at(i);
    if (v.causality == Causality::Parameter && !std::isfinite(values[i]))
      throw InvalidArgument(v.name, "must be finite (got " + number(values[i]) + ")");
  }
  return def_.create(values, experiment, kind_);
}

std::unique_ptr<Model> Instance::create_model() {
  auto model = build_model(values_, experiment_);
  debug("logSolver", [&] {
    std::ostringstream o;
    o << "model built at t = " << number(model->time()) << " (tolerance "
      << (experiment_.tolerance_defined
              ? "from " + fn(api_ == Api::Fmi3 ? "EnterInitializationMode" : "SetupExperiment") +
                    " "
              : std::string("from the rtol parameter "))
      << number(experiment_.tolerance_defined ? experiment_.tolerance
                                              : (info().has("rtol") ? values_.real("rtol") : 0))
      << ")";
    return o.str();
  });
  return model;
}

Model& Instance::model_for_read() {
  if (mode_ == kInitializationMode && (!model_ || parameters_changed_)) {
    model_ = create_model();  // provisional: initial unknowns in initialization mode
    parameters_changed_ = false;
    outputs_stale_ = true;
  }
  if (!model_)
    throw CallError("the model is not initialized (" + fn("ExitInitializationMode") +
                    " did not succeed)");
  return *model_;
}

void Instance::require_finite_outputs(const Model& m) const {
  for (unsigned i = 0; i < info().size(); ++i)
    if (is_calculated(info().at(i)))
      require_finite_result(info().at(i).name, values_[i], m.time(), values_);
}

void Instance::refresh_outputs() {
  Model& m = model_for_read();
  if (outputs_stale_) {
    m.update(values_);
    require_finite_outputs(m);  // stays stale (and is checked again) if this throws
    outputs_stale_ = false;
  }
}

// ---------------------------------------------------------------- common functions

Status Instance::set_debug_logging(bool on, std::size_t n, const char* const categories[]) {
  std::vector<std::string> selected;
  if (n == 0) {
    for (const auto& c : ModelInfo::log_categories())
      if (c.debug) selected.push_back(c.name);
  } else {
    if (!categories) throw CallError(fn("SetDebugLogging") + ": categories is NULL");
    for (std::size_t i = 0; i < n; ++i) {
      const std::string name = categories[i] ? categories[i] : "";
      const auto& all = ModelInfo::log_categories();
      const auto it = std::find_if(all.begin(), all.end(),
                                   [&](const LogCategory& c) { return c.name == name; });
      if (it == all.end()) {
        log(kWarning, "logStatusWarning",
            fn("SetDebugLogging") + ": unknown log category \"" + name + "\" ignored");
      } else if (it->debug) {
        selected.push_back(name);
      }
    }
  }
  for (const auto& s : selected) {
    if (on) {
      enabled_.insert(s);
    } else {
      enabled_.erase(s);
    }
  }
  return kOK;
}

Status Instance::setup_experiment(const char* function, bool tolerance_defined, double tolerance,
                                  double start_time, bool stop_time_defined, double stop_time) {
  const Experiment experiment{start_time, tolerance_defined, tolerance, stop_time_defined,
                              stop_time};
  const std::string problem = experiment_problem(experiment);
  if (!problem.empty()) throw CallError(std::string(function) + ": " + problem);
  experiment_ = experiment;
  parameters_changed_ = true;
  return kOK;
}

Status Instance::enter_initialization_mode() {
  mode_ = kInitializationMode;
  debug("logSolver", [&] {
    const std::string from = fn(api_ == Api::Fmi3 ? "EnterInitializationMode" : "SetupExperiment");
    if (experiment_.tolerance_defined)
      return "solver tolerance rtol = " + number(experiment_.tolerance) + " (defined by " + from +
             "; the rtol parameter is not used)";
    return "solver tolerance rtol = the rtol parameter, " +
           (info().has("rtol") ? number(values_.real("rtol")) : std::string("-")) + " now (" +
           from + " defined no tolerance)";
  });
  return kOK;
}

Status Instance::exit_initialization_mode() {
  // Parameters are validated here, by building the model (the core throws
  // auvtrack::InvalidArgument naming the parameter and the constraint).
  model_.reset();
  try {
    model_ = create_model();
    parameters_changed_ = false;
    outputs_stale_ = true;
    mode_ = kind_ == Interface::CoSimulation ? kStepComplete : kEventMode;
    // Finite parameters can still overflow (kp = 1e308): the initial outputs tell.
    refresh_outputs();
  } catch (const InvalidArgument& e) {
    // The FMU layer's own checks name the FMU variable ("x_e0: must be finite"); a check
    // of the core names the core's argument (a path's "rate", a controller's overflow):
    // then say which FMU values were set, so the message leads to the FMU variable.
    if (info().has(e.parameter())) throw;
    throw auvtrack::Error(with_values_set(e.what(), values_));
  } catch (const auvtrack::Error& e) {
    // The reference is infeasible, the solver failed from the start or an output
    // overflowed: say which values made it so.
    throw auvtrack::Error(with_values_set(e.what(), values_));
  }
  return kOK;
}

Status Instance::terminate() {
  mode_ = kTerminated;
  return kOK;
}

Status Instance::reset() {
  model_.reset();
  values_ = Values(info());
  experiment_ = {};
  parameters_changed_ = true;
  outputs_stale_ = true;
  mode_ = kInstantiated;
  return kOK;
}

template <class T>
Status Instance::get_values(unsigned types, const char* function, const unsigned vr[],
                            std::size_t n, T value[]) {
  if (n == 0) return kOK;
  if (!vr || !value) throw CallError(std::string(function) + ": NULL argument");
  bool calculated = false;
  for (std::size_t i = 0; i < n; ++i) calculated |= is_calculated(variable(vr[i], types, function));
  if (calculated) refresh_outputs();
  for (std::size_t i = 0; i < n; ++i) value[i] = static_cast<T>(values_[vr[i]]);
  return kOK;
}

/// Checks that `v` may be set in the current mode; throws CallError otherwise.
void Instance::check_settable(const Variable& v, double value, const char* function) const {
  const unsigned mode = mode_;
  const std::string where = std::string(function) + ": " + v.name;
  switch (v.causality) {
    case Causality::Parameter:
      if (v.variability == Variability::Fixed && mode != kInstantiated &&
          mode != kInitializationMode)
        throw CallError(where + " is a fixed parameter: set it before " +
                        fn("ExitInitializationMode") + " (or call " + fn("Reset") + ")");
      break;
    case Causality::Input:
      if (!std::isfinite(value))
        throw Refused(where + " must be finite (got " + number(value) + ")");
      break;
    case Causality::Output:
    case Causality::Local:
      throw CallError(where + " is an " + to_string(v.causality) + " (calculated), not settable");
  }
}

template <class T>
Status Instance::set_values(unsigned types, const char* function, const unsigned vr[],
                            std::size_t n, const T value[]) {
  if (n == 0) return kOK;
  if (!vr || !value) throw CallError(std::string(function) + ": NULL argument");
  for (std::size_t i = 0; i < n; ++i) {  // all or nothing
    const Variable& v = variable(vr[i], types, function);
    // An fmi3Int64 (Enumeration) is stored as the Int32 the model reads: a wider value is
    // refused here rather than narrowed to another number.
    if constexpr (std::is_same_v<T, std::int64_t>)
      if (value[i] < INT_MIN || value[i] > INT_MAX)
        throw Refused(std::string(function) + ": " + v.name + " must be in [" +
                      std::to_string(INT_MIN) + ", " + std::to_string(INT_MAX) + "] (got " +
                      std::to_string(value[i]) + ")");
    check_settable(v, static_cast<double>(value[i]), function);
  }
  for (std::size_t i = 0; i < n; ++i) {
    // The provisional model of initialization mode follows the inputs too (AUVPlant's
    // initial relative state depends on its current inputs).
    if (info().at(vr[i]).causality == Causality::Parameter || mode_ == kInitializationMode)
      parameters_changed_ = true;
    // A Boolean is stored as 0 or 1 (any non-zero fmi2Boolean is true).
    values_[vr[i]] = info().at(vr[i]).type == Type::Boolean ? (value[i] != 0 ? 1.0 : 0.0)
                                                            : static_cast<double>(value[i]);
  }
  outputs_stale_ = true;
  return kOK;
}

// The value types of the shims: fmi2Real/fmi3Float64, fmi2Integer/fmi2Boolean/fmi3Int32,
// fmi3Int64 (Enumerations), fmi3Boolean.
template Status Instance::get_values(unsigned, const char*, const unsigned[], std::size_t,
                                     double[]);
template Status Instance::get_values(unsigned, const char*, const unsigned[], std::size_t, int[]);
template Status Instance::get_values(unsigned, const char*, const unsigned[], std::size_t,
                                     std::int64_t[]);
template Status Instance::get_values(unsigned, const char*, const unsigned[], std::size_t, bool[]);
template Status Instance::set_values(unsigned, const char*, const unsigned[], std::size_t,
                                     const double[]);
template Status Instance::set_values(unsigned, const char*, const unsigned[], std::size_t,
                                     const int[]);
template Status Instance::set_values(unsigned, const char*, const unsigned[], std::size_t,
                                     const std::int64_t[]);
template Status Instance::set_values(unsigned, const char*, const unsigned[], std::size_t,
                                     const bool[]);

Status Instance::get_string(const char* function, const unsigned vr[], std::size_t n,
                            const char* value[]) {
  if (n == 0) return kOK;
  if (!vr || !value) throw CallError(std::string(function) + ": NULL argument");
  for (std::size_t i = 0; i < n; ++i) variable(vr[i], type_bit(Type::String), function);
  for (std::size_t i = 0; i < n; ++i) value[i] = values_.string_at(vr[i]).c_str();
  return kOK;
}

Status Instance::set_string(const char* function, const unsigned vr[], std::size_t n,
                            const char* const value[]) {
  if (n == 0) return kOK;
  if (!vr || !value) throw CallError(std::string(function) + ": NULL argument");
  for (std::size_t i = 0; i < n; ++i) {  // all or nothing
    const Variable& v = variable(vr[i], type_bit(Type::String), function);
    check_settable(v, 0.0, function);
    if (!value[i]) throw CallError(std::string(function) + ": the value of " + v.name + " is NULL");
  }
  for (std::size_t i = 0; i < n; ++i) values_.set_string(vr[i], value[i]);
  parameters_changed_ = true;  // String variables are parameters
  outputs_stale_ = true;
  return kOK;
}

// ---------------------------------------------------------------- FMU state

namespace {
/// String values in FMU-state numbers: the length, then the bytes packed six to a number
/// (an integer below 2^48, exact in a double), first byte lowest.
constexpr std::size_t kBytesPerNumber = 6;

void append_string(std::vector<double>& n, const std::string& text) {
  n.push_back(static_cast<double>(text.size()));
  for (std::size_t i = 0; i < text.size(); i += kBytesPerNumber) {
    std::uint64_t packed = 0;
    for (std::size_t k = 0; k < kBytesPerNumber && i + k < text.size(); ++k)
      packed |= std::uint64_t(static_cast<unsigned char>(text[i + k])) << (8 * k);
    n.push_back(static_cast<double>(packed));
  }
}

/// The string at n[pos] (advancing pos); Refused (`invalid` + what is wrong) for
/// numbers that are not a length and its packed bytes.
std::string take_string(const std::vector<double>& n, std::size_t& pos,
                        const std::string& invalid) {
  const auto refuse = [&](const std::string& why) { return Refused(invalid + why); };
  if (pos >= n.size()) throw refuse("it is truncated");
  const double length = n[pos++];
  const double room = static_cast<double>(n.size() - pos) * kBytesPerNumber;
  if (!(length >= 0 && length == std::trunc(length) && length <= room))
    throw refuse("a string length of " + number(length) + " does not fit");
  const auto size = static_cast<std::size_t>(length);
  const auto limit = static_cast<double>(std::uint64_t(1) << (8 * kBytesPerNumber));
  std::string text;
  for (std::size_t i = 0; i < size; i += kBytesPerNumber) {
    const double x = n[pos++];
    if (!(x >= 0 && x < limit && x == std::trunc(x)))
      throw refuse("the string holds " + number(x) + ", not six packed bytes");
    const auto packed = static_cast<std::uint64_t>(x);
    const std::size_t bytes = std::min(kBytesPerNumber, size - i);
    if (bytes < kBytesPerNumber && (packed >> (8 * bytes)) != 0)
      throw refuse("the string's last number holds bytes beyond its length");
    for (std::size_t k = 0; k < bytes; ++k) {
      const auto byte = static_cast<char>((packed >> (8 * k)) & 0xff);
      if (byte == '\0') throw refuse("the string holds a NUL byte");
      text += byte;
    }
  }
  return text;
}
}  // namespace

std::vector<double> Instance::save_numbers() const {
  std::vector<double> n = {kFormatVersion,         static_cast<double>(mode_),
                           experiment_.start_time, experiment_.tolerance_defined ? 1.0 : 0.0,
                           experiment_.tolerance,  experiment_.stop_time_defined ? 1.0 : 0.0,
                           experiment_.stop_time,  static_cast<double>(values_.size())};
  n.insert(n.end(), values_.data().begin(), values_.data().end());
  // The String parameters (an FMU without any has no such part).
  for (unsigned vr : info().strings()) append_string(n, values_.string_at(vr));
  // In initialization mode the model is provisional: it is rebuilt from the values.
  const bool with_model = model_ && mode_ != kInitializationMode;
  n.push_back(with_model ? 1.0 : 0.0);
  if (with_model) {
    const auto m = model_->save();
    n.push_back(static_cast<double>(m.size()));
    n.insert(n.end(), m.begin(), m.end());
  }
  return n;
}

namespace {
/// The modes an instance of interface `kind` can be in when it saves its state.
bool mode_of(Interface kind, double m, unsigned& mode) {
  static constexpr unsigned cs[] = {kInstantiated, kInitializationMode, kStepComplete, kStepFailed,
                                    kStepCanceled, kTerminated,         kError};
  static constexpr unsigned me[] = {kInstantiated,       kInitializationMode, kEventMode,
                                    kContinuousTimeMode, kTerminated,         kError};
  const auto pick = [&](const auto& modes) {
    for (unsigned x : modes)
      if (m == static_cast<double>(x)) return mode = x, true;  // exact: no cast of m
    return false;
  };
  return kind == Interface::CoSimulation ? pick(cs) : pick(me);
}
}  // namespace

Instance::Decoded Instance::decode_state(const std::vector<double>& n, const char* function) const {
  const std::string invalid = std::string(function) + ": the FMU state is invalid: ";
  const auto refuse = [&](const std::string& why) { return Refused(invalid + why); };
  // Layout: version, mode, experiment (5), count, values (count), the String parameters
  // (each its length and packed bytes; none without String variables), with_model,
  // [model count, model numbers].
  constexpr std::size_t head = 8;
  const std::size_t count = values_.size();
  if (n.size() < head + count + 1) throw refuse("it is truncated");
  if (n[0] != kFormatVersion) throw refuse("unknown format version " + number(n[0]));
  Decoded d(info());
  if (!mode_of(kind_, n[1], d.mode))
    throw refuse("mode " + number(n[1]) + " is not a state of a " +
                 (kind_ == Interface::CoSimulation ? "co-simulation" : "model exchange") +
                 " instance");
  const auto flag = [&](double x, const char* what) {
    if (x != 0.0 && x != 1.0) throw refuse(std::string(what) + " must be 0 or 1");
    return x == 1.0;
  };
  for (std::size_t i = 2; i < 7; ++i)  // also the values of undefined ones
    if (!std::isfinite(n[i])) throw refuse("the experiment's numbers must be finite");
  d.experiment = {n[2], flag(n[3], "toleranceDefined"), n[4], flag(n[5], "stopTimeDefined"), n[6]};
  if (const auto problem = experiment_problem(d.experiment); !problem.empty())
    throw refuse(problem);
  if (n[7] != static_cast<double>(count))
    throw refuse("it holds " + number(n[7]) + " variables, the FMU has " + std::to_string(count));
  for (unsigned i = 0; i < count; ++i) {
    const Variable& v = info().at(i);
    const double x = n[head + i];
    if (is_calculated(v)) continue;  // recomputed before it is read: d.values keeps 0
    if (v.causality == Causality::Input && !std::isfinite(x))
      throw refuse("input " + v.name + " must be finite (got " + number(x) + ")");
    if ((v.type == Type::Integer || v.type == Type::Enumeration) &&
        !(std::isfinite(x) && x == std::trunc(x) && x >= INT_MIN && x <= INT_MAX))
      throw refuse(v.name + " must be an Integer (got " + number(x) + ")");
    if (v.type == Type::Boolean && x != 0.0 && x != 1.0)
      throw refuse(v.name + " must be a Boolean, 0 or 1 (got " + number(x) + ")");
    if (v.type == Type::String) {  // its slot is 0; the text follows the values
      if (x != 0.0)
        throw refuse(v.name + " is a String: its number must be 0 (got " + number(x) + ")");
      continue;
    }
    d.values[i] = x;  // Real parameters: checked when the model is built from them
  }
  std::size_t pos = head + count;  // the String parameters, then the model flag
  for (unsigned vr : info().strings())
    d.values.set_string(vr, take_string(n, pos, invalid + info().at(vr).name + ": "));
  if (pos >= n.size()) throw refuse("it is truncated");
  const bool with_model = flag(n[pos], "the model flag");
  const bool needs_model = d.mode != kInstantiated && d.mode != kInitializationMode;
  if (with_model != needs_model && d.mode != kError)
    throw refuse(std::string(with_model ? "a model" : "no model") + " in state " +
                 mode_name(d.mode));
  if (!with_model) {
    if (n.size() != pos + 1) throw refuse("numbers follow its end");
    return d;
  }
  if (n.size() < pos + 2) throw refuse("it is truncated");
  const std::size_t m = n.size() - (pos + 2);
  if (n[pos + 1] != static_cast<double>(m))
    throw refuse("the model part declares " + number(n[pos + 1]) + " numbers, " +
                 std::to_string(m) + " follow");
  const std::vector<double> model_numbers(n.end() - static_cast<long>(m), n.end());
  for (double x : model_numbers)
    if (!std::isfinite(x)) throw refuse("the model's numbers must be finite");
  try {
    d.model = build_model(d.values, d.experiment);  // checks the parameters
    d.model->restore(model_numbers);                // checks the model's numbers
  } catch (const auvtrack::Error& e) {
    throw refuse(e.what());
  }
  const double t = d.model->time();
  const double slack = 1e-9 * std::max(1.0, std::abs(t));
  if (kind_ == Interface::CoSimulation &&
      (t < d.experiment.start_time - slack ||
       (d.experiment.stop_time_defined && t > d.experiment.stop_time + slack)))
    throw refuse("time " + number(t) + " s is outside the experiment [startTime, stopTime]");
  return d;
}

Status Instance::get_state(const char* function, void** state) {
  const std::string f = function;
  if (!state) throw CallError(f + ": FMUstate is NULL");
  auto* s = static_cast<SavedState*>(*state);
  if (s && s->magic != SavedState::kMagic)
    throw CallError(f + ": *FMUstate is not an FMU state of this FMU");
  auto numbers = save_numbers();
  if (s) {
    s->numbers = std::move(numbers);  // reuse the caller's state object
  } else {
    auto fresh = std::make_unique<SavedState>();
    fresh->numbers = std::move(numbers);
    *state = fresh.release();
  }
  return kOK;
}

namespace {
const SavedState& saved(const void* state, const char* function) {
  const auto* s = static_cast<const SavedState*>(state);
  if (!s || s->magic != SavedState::kMagic)
    throw CallError(std::string(function) + ": not an FMU state of this FMU");
  return *s;
}
}  // namespace

Status Instance::set_state(const char* function, void* state) {
  // Decoded and checked completely first; only then committed.
  Decoded d = decode_state(saved(state, function).numbers, function);
  values_ = std::move(d.values);
  experiment_ = d.experiment;
  model_ = std::move(d.model);
  parameters_changed_ = true;
  outputs_stale_ = true;
  mode_ = d.mode;
  debug("logSolver", [&] {
    return "FMU state restored at t = " + (model_ ? number(model_->time()) : std::string("-"));
  });
  return kOK;
}

Status Instance::free_state(const char* function, void** state) {
  if (!state || !*state) return kOK;
  auto* s = const_cast<SavedState*>(&saved(*state, function));
  s->magic = 0;
  delete s;
  *state = nullptr;
  return kOK;
}

Status Instance::serialized_size(const char* function, void* state, std::size_t* size) {
  if (!size) throw CallError(std::string(function) + ": size is NULL");
  const auto& s = saved(state, function);
  *size = kSerialHead + s.numbers.size() * sizeof(double);
  return kOK;
}

Status Instance::serialize(const char* function, void* state, void* buffer, std::size_t size) {
  std::size_t need = 0;
  serialized_size(function, state, &need);
  auto* bytes = static_cast<char*>(buffer);
  if (!bytes || size < need)
    throw CallError(std::string(function) + ": buffer of " + std::to_string(size) +
                    " bytes, need " + std::to_string(need));
  const auto& s = saved(state, function);
  char* p = bytes;
  std::memcpy(p, kSerialMagic, sizeof kSerialMagic);
  p += sizeof kSerialMagic;
  std::memcpy(p, guid_field(guid_).data(), kGuidBytes);
  p += kGuidBytes;
  const std::uint64_t count = s.numbers.size();
  std::memcpy(p, &count, sizeof count);
  p += sizeof count;
  std::memcpy(p, s.numbers.data(), s.numbers.size() * sizeof(double));
  return kOK;
}

Status Instance::deserialize(const char* function, const void* bytes, std::size_t size,
                             void** state) {
  if (!state) throw Refused(std::string(function) + ": FMUstate is NULL");
  auto s = std::make_unique<SavedState>();
  s->numbers = read_state_bytes(static_cast<const char*>(bytes), size, guid_, function);
  decode_state(s->numbers, function);  // refused now, not when set
  if (*state) free_state(function, state);
  *state = s.release();
  return kOK;
}

// ---------------------------------------------------------------- model exchange

Status Instance::enter_event_mode() {
  mode_ = kEventMode;
  return kOK;
}

Status Instance::enter_continuous_time_mode() {
  mode_ = kContinuousTimeMode;
  return kOK;
}

Status Instance::set_time(double t) {
  if (!std::isfinite(t))
    throw Refused(fn("SetTime") + ": time must be finite (got " + number(t) + ")");
  model_for_read().set_time(t);
  outputs_stale_ = true;
  return kOK;
}

namespace {
void check_count(std::size_t n, std::size_t expected, const char* function, const char* what) {
  if (n != expected)
    throw CallError(std::string(function) + ": " + what + " " + std::to_string(n) +
                    ", the FMU has " + std::to_string(expected));
}
}  // namespace

Status Instance::set_continuous_states(const double x[], std::size_t n) {
  check_count(n, info().number_of_continuous_states(), fn("SetContinuousStates").c_str(), "nx =");
  if (n && !x) throw CallError(fn("SetContinuousStates") + ": x is NULL");
  const auto states = info().states();
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(x[i]))
      throw Refused(fn("SetContinuousStates") + ": state " + info().at(states[i]).name +
                    " must be finite (got " + number(x[i]) + ")");
  model_for_read().set_continuous_states(x, n);
  outputs_stale_ = true;
  return kOK;
}

Status Instance::get_derivatives(const char* function, double dx[], std::size_t n) {
  check_count(n, info().number_of_continuous_states(), function, "nx =");
  if (n && !dx) throw CallError(std::string(function) + ": derivatives is NULL");
  Model& m = model_for_read();
  m.get_derivatives(values_, dx, n);
  const auto derivatives = info().derivatives();
  for (std::size_t i = 0; i < n; ++i)
    require_finite_result(info().at(derivatives[i]).name, dx[i], m.time(), values_);
  return kOK;
}

Status Instance::get_event_indicators(double z[], std::size_t n) {
  (void)z;
  check_count(n, 0, fn("GetEventIndicators").c_str(), "ni =");
  return kOK;
}

Status Instance::get_continuous_states(double x[], std::size_t n) {
  check_count(n, info().number_of_continuous_states(), fn("GetContinuousStates").c_str(), "nx =");
  if (n && !x) throw CallError(fn("GetContinuousStates") + ": x is NULL");
  model_for_read().get_continuous_states(x, n);
  return kOK;
}

Status Instance::get_nominals(double x[], std::size_t n) {
  const std::string f = fn("GetNominalsOfContinuousStates");
  check_count(n, info().number_of_continuous_states(), f.c_str(), "nx =");
  if (n && !x) throw CallError(f + ": x_nominal is NULL");
  const auto states = info().states();
  for (std::size_t i = 0; i < n; ++i) x[i] = info().at(states[i]).nominal.value_or(1.0);
  return kOK;
}

// ---------------------------------------------------------------- co-simulation

Status Instance::do_step(double current, double h) {
  if (!std::isfinite(current) || !std::isfinite(h) || !(h > 0))
    throw CallError(fn("DoStep") +
                    ": currentCommunicationPoint must be finite and "
                    "communicationStepSize finite and > 0 (got " +
                    number(current) + ", " + number(h) + ")");
  Model& m = model_for_read();
  const double t = m.time();
  if (std::abs(current - t) > 1e-9 * std::max(1.0, std::abs(t)))
    throw CallError(fn("DoStep") + ": currentCommunicationPoint " + number(current) +
                    " differs from the FMU time " + number(t));
  double target = current + h;  // the master's grid, no accumulated drift
  if (experiment_.stop_time_defined) {
    if (target > experiment_.stop_time + 1e-9 * std::max(1.0, std::abs(experiment_.stop_time)))
      throw CallError(fn("DoStep") + ": t + h = " + number(target) + " is beyond stopTime " +
                      number(experiment_.stop_time));
    // A master's accumulated grid may land a rounding error past stopTime: that is stopTime.
    target = std::min(target, experiment_.stop_time);
  }
  debug("logCalls",
        [&] { return fn("DoStep") + ": " + number(current) + " -> " + number(target); });
  outputs_stale_ = true;
  m.do_step(values_, target);
  return kOK;
}

double Instance::time() { return model_for_read().time(); }

}  // namespace auvtrack::fmi
