#pragma once
/// @file instance.hpp
/// One FMU instance, independent of the FMI version: the call-sequence state machine,
/// logging through the importer's logger, status escalation, exception mapping, values
/// and FMU states. The FMI 2.0 and FMI 3.0 shims (fmu/fmi2/fmi2_functions.cpp,
/// fmu/fmi3/fmi3_functions.cpp) translate their ABI onto it; this header includes no FMI
/// header (the statuses below have the numbers of fmi2Status and fmi3Status).
///
/// Every exported function is `Instance::run(name, allowed states, body)`: the state is
/// checked against the function's mask (FMI 2.0 sections 3.2.3 and 4.2.4, FMI 3.0
/// section 4.2), the body runs, and
///   - Refused (a value checked before anything changed: a non-finite input or
///     continuous state, a malformed or invalid FMU state)
///                                                 -> logged, Error, the instance
///                                                    stays in its state, unchanged;
///   - auvtrack::Error (bad parameters, infeasible reference, CVODE failure, a
///     non-finite output) and CallError (illegal call, bad argument)
///                                                 -> logged, Error, state Error;
///   - any other exception (std::bad_alloc, internal logic errors)
///                                                 -> logged, Fatal, state Fatal;
///   - warnings logged during the call raise the returned status to at least Warning.
/// In state Error only getters, SetFMUstate, Reset, FreeInstance (and logging settings)
/// are accepted; in Fatal only FreeInstance.

#include "model.hpp"

#include <auvtrack/errors.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace auvtrack::fmi {

/// The statuses, numbered as fmi2Status and fmi3Status.
enum Status : int { kOK = 0, kWarning = 1, kDiscard = 2, kStatusError = 3, kStatusFatal = 4 };

/// The FMI version an instance serves: its function names and state names.
enum class Api { Fmi2, Fmi3 };

/// Delivers a message to the importer (the shim's translation of its logger).
using Logger = std::function<void(Status, const char* category, const std::string& message)>;

/// The states of the FMI state machines (ME and CS), as bits for the call masks
/// (kStepComplete is FMI 3.0's StepMode).
enum Mode : unsigned {
  kInstantiated = 1u << 0,
  kInitializationMode = 1u << 1,
  kEventMode = 1u << 2,
  kContinuousTimeMode = 1u << 3,
  kStepComplete = 1u << 4,
  kStepFailed = 1u << 5,
  kStepCanceled = 1u << 6,
  kTerminated = 1u << 7,
  kError = 1u << 8,
  kFatal = 1u << 9,
};
const char* mode_name(unsigned mode, Api api = Api::Fmi2);

/// An illegal call or argument: Error.
class CallError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A value refused before the call changed anything: Error, but the instance keeps
/// its state and its values (it steps on as if the call had not been made).
class Refused : public CallError {
 public:
  using CallError::CallError;
};

/// The FMU state handed out by GetFMUstate: numbers only.
struct SavedState {
  static constexpr std::uint64_t kMagic = 0x61757673746174ULL;  // "auvstat"
  std::uint64_t magic = kMagic;
  std::vector<double> numbers;
};

class Instance {
 public:
  /// `api` names the functions in messages ("fmi2SetReal" / "fmi3SetFloat64").
  Instance(const Definition& definition, Interface kind, std::string name, Logger logger,
           bool logging_on, Api api);
  ~Instance();

  /// The instance behind a component / instance pointer, or nullptr if it is not one of ours.
  static Instance* from(void* c);

  /// Run one function body in the allowed states with the error mapping above;
  /// `only` (if given) is the interface type the function belongs to.
  template <class Body>
  Status run(const char* function, unsigned allowed, Body&& body, const Interface* only = nullptr);

  /// Log to the importer. Warning/Error/Fatal always; debug categories only if enabled.
  void log(Status status, const char* category, const std::string& message);
  bool enabled(const char* category) const { return enabled_.count(category) != 0; }
  /// A debug message in `category` (only formatted when the category is enabled).
  template <class MakeMessage>
  void debug(const char* category, MakeMessage&& make) {
    if (enabled(category)) log(kOK, category, make());
  }
  /// The name of function `suffix` in this instance's API ("fmi2" + "Reset").
  std::string fn(const char* suffix) const;
  Api api() const noexcept { return api_; }

  // --- the function bodies (argument checks included); `function` names the caller ---
  Status set_debug_logging(bool on, std::size_t n, const char* const categories[]);
  Status setup_experiment(const char* function, bool tolerance_defined, double tolerance,
                          double start_time, bool stop_time_defined, double stop_time);
  /// Logs the tolerance the solver will use (logSolver).
  Status enter_initialization_mode();
  Status exit_initialization_mode();
  Status terminate();
  Status reset();
  /// Values of the variables `vr` whose type is in `types` (bits 1 << Type), as T.
  template <class T>
  Status get_values(unsigned types, const char* function, const unsigned vr[], std::size_t n,
                    T value[]);
  template <class T>
  Status set_values(unsigned types, const char* function, const unsigned vr[], std::size_t n,
                    const T value[]);
  /// The pointers stay valid until the string is set again or the instance is freed.
  Status get_string(const char* function, const unsigned vr[], std::size_t n, const char* value[]);
  Status set_string(const char* function, const unsigned vr[], std::size_t n,
                    const char* const value[]);
  Status get_state(const char* function, void** state);
  Status set_state(const char* function, void* state);
  Status free_state(const char* function, void** state);
  Status serialized_size(const char* function, void* state, std::size_t* size);
  Status serialize(const char* function, void* state, void* bytes, std::size_t size);
  Status deserialize(const char* function, const void* bytes, std::size_t size, void** state);
  // Model exchange
  Status enter_event_mode();
  Status enter_continuous_time_mode();
  Status set_time(double t);
  Status set_continuous_states(const double x[], std::size_t n);
  Status get_derivatives(const char* function, double dx[], std::size_t n);
  Status get_event_indicators(double z[], std::size_t n);
  Status get_continuous_states(double x[], std::size_t n);
  Status get_nominals(double x[], std::size_t n);
  // Co-simulation
  Status do_step(double current, double h);
  /// The model time (co-simulation: the last successful communication point).
  double time();

  /// Reject a function of the other interface type.
  void require(Interface kind, const char* function) const;
  Interface kind() const noexcept { return kind_; }
  const ModelInfo& info() const noexcept { return def_.info; }

 private:
  /// The model for `values` and `experiment`: every Real parameter must be finite, the
  /// rest is checked by the FMU's factory (auvtrack::InvalidArgument naming it).
  std::unique_ptr<Model> build_model(const Values& values, const Experiment& experiment) const;
  std::unique_ptr<Model> create_model();
  /// The model for reading in the current state (built provisionally in
  /// initialization mode from the current parameters).
  Model& model_for_read();
  void refresh_outputs();
  const Variable& variable(unsigned vr, unsigned types, const char* function) const;
  /// Throws auvtrack::Error naming the first calculated variable that is not finite.
  void require_finite_outputs(const Model& m) const;
  void check_settable(const Variable& v, double value, const char* function) const;
  /// An FMU state's numbers, decoded and checked completely (the model built and
  /// restored from them) without touching the instance.
  struct Decoded {
    explicit Decoded(const ModelInfo& info) : values(info) {}
    unsigned mode = kInstantiated;
    Experiment experiment;
    Values values;
    std::unique_ptr<Model> model;
  };
  std::vector<double> save_numbers() const;
  /// Throws Refused (naming `function` and what is wrong) for any inconsistent number.
  Decoded decode_state(const std::vector<double>& n, const char* function) const;

  static constexpr std::uint64_t kMagic = 0x6175767472616b32ULL;  // "auvtrak2"
  std::uint64_t magic_ = kMagic;
  const Definition& def_;
  Interface kind_;
  std::string name_;
  Logger logger_;
  Api api_;
  std::set<std::string> enabled_;
  unsigned mode_ = kInstantiated;
  Status worst_ = kOK;  ///< worst status logged during the current call
  std::string guid_;

  Values values_;
  Experiment experiment_{};
  std::unique_ptr<Model> model_;
  bool parameters_changed_ = true;  ///< since the provisional model was built
  bool outputs_stale_ = true;
};

/// The bit of a Type in a type mask (Instance::get_values).
constexpr unsigned type_bit(Type t) { return 1u << static_cast<unsigned>(t); }

template <class Body>
Status Instance::run(const char* function, unsigned allowed, Body&& body, const Interface* only) {
  if (mode_ == kFatal) {
    log(kStatusFatal, "logStatusFatal",
        std::string(function) + ": the instance is in state Fatal (only " + fn("FreeInstance") +
            ")");
    return kStatusFatal;
  }
  worst_ = kOK;
  Status status = kOK;
  bool refused = false;
  try {
    if (only) require(*only, function);
    if (!(mode_ & allowed))
      throw CallError(std::string(function) + " is not allowed in state " + mode_name(mode_));
    status = body();
  } catch (const Refused& e) {
    log(kStatusError, "logStatusError", e.what());
    status = kStatusError;
    refused = true;
  } catch (const auvtrack::Error& e) {
    log(kStatusError, "logStatusError", std::string(function) + ": " + e.what());
    status = kStatusError;
  } catch (const CallError& e) {
    log(kStatusError, "logStatusError", e.what());
    status = kStatusError;
  } catch (const std::bad_alloc&) {
    log(kStatusFatal, "logStatusFatal", std::string(function) + ": out of memory");
    status = kStatusFatal;
  } catch (const std::exception& e) {
    log(kStatusFatal, "logStatusFatal", std::string(function) + ": internal error: " + e.what());
    status = kStatusFatal;
  } catch (...) {
    log(kStatusFatal, "logStatusFatal", std::string(function) + ": unknown internal error");
    status = kStatusFatal;
  }
  if (worst_ > status) status = worst_;
  if (status == kStatusFatal) {
    mode_ = kFatal;
  } else if (status == kStatusError && !refused) {
    mode_ = kError;
  }
  return status;
}

}  // namespace auvtrack::fmi
