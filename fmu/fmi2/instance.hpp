#pragma once
/// @file instance.hpp
/// One FMU instance: the FMI 2.0 call-sequence state machine, logging through the
/// importer's logger, status escalation, exception mapping, values and FMU states.
///
/// Every exported fmi2* function (fmi2_functions.cpp) is `Instance::run(name, allowed
/// states, body)`: the state is checked against the function's mask (FMI 2.0 sections
/// 3.2.3 and 4.2.4), the body runs, and
///   - Refused (a value checked before anything changed: a non-finite input or
///     continuous state, a malformed or invalid FMU state)
///                                                 -> logged, fmi2Error, the instance
///                                                    stays in its state, unchanged;
///   - auvtrack::Error (bad parameters, infeasible reference, CVODE failure, a
///     non-finite output) and CallError (illegal call, bad argument)
///                                                 -> logged, fmi2Error, state Error;
///   - any other exception (std::bad_alloc, internal logic errors)
///                                                 -> logged, fmi2Fatal, state Fatal;
///   - warnings logged during the call raise the returned status to at least fmi2Warning.
/// In state Error only getters, fmi2SetFMUstate, fmi2Reset, fmi2FreeInstance (and
/// logging settings) are accepted; in Fatal only fmi2FreeInstance.

#include "model.hpp"

#include <auvtrack/errors.hpp>

extern "C" {
#include "fmi2Functions.h"
}

#include <cstdint>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace auvtrack::fmi2 {

/// The states of the FMI 2.0 state machines (ME and CS), as bits for the call masks.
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
const char* mode_name(unsigned mode);

/// An illegal call or argument: fmi2Error.
class CallError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A value refused before the call changed anything: fmi2Error, but the instance keeps
/// its state and its values (it steps on as if the call had not been made).
class Refused : public CallError {
 public:
  using CallError::CallError;
};

/// The FMU state handed out by fmi2GetFMUstate: numbers only.
struct SavedState {
  static constexpr std::uint64_t kMagic = 0x61757673746174ULL;  // "auvstat"
  std::uint64_t magic = kMagic;
  std::vector<double> numbers;
};

class Instance {
 public:
  Instance(const Definition& definition, Interface kind, std::string name,
           const fmi2CallbackFunctions* callbacks, bool logging_on);
  ~Instance();

  /// The instance behind an fmi2Component, or nullptr if it is not one of ours.
  static Instance* from(fmi2Component c);

  /// Run one fmi2 function body in the allowed states with the error mapping above;
  /// `only` (if given) is the interface type the function belongs to.
  template <class Body>
  fmi2Status run(const char* function, unsigned allowed, Body&& body,
                 const Interface* only = nullptr);

  /// Log to the importer. Warning/Error/Fatal always; debug categories only if enabled.
  void log(fmi2Status status, const char* category, const std::string& message);
  bool enabled(const char* category) const { return enabled_.count(category) != 0; }
  /// A debug message in `category` (only formatted when the category is enabled).
  template <class MakeMessage>
  void debug(const char* category, MakeMessage&& make) {
    if (enabled(category)) log(fmi2OK, category, make());
  }

  // --- the fmi2 functions (bodies; argument checks included) ---
  fmi2Status set_debug_logging(bool on, std::size_t n, const fmi2String categories[]);
  fmi2Status setup_experiment(bool tolerance_defined, double tolerance, double start_time,
                              bool stop_time_defined, double stop_time);
  fmi2Status enter_initialization_mode();
  fmi2Status exit_initialization_mode();
  fmi2Status terminate();
  fmi2Status reset();
  fmi2Status get_real(const fmi2ValueReference vr[], std::size_t n, fmi2Real value[]);
  fmi2Status get_integer(const fmi2ValueReference vr[], std::size_t n, fmi2Integer value[]);
  fmi2Status set_real(const fmi2ValueReference vr[], std::size_t n, const fmi2Real value[]);
  fmi2Status set_integer(const fmi2ValueReference vr[], std::size_t n, const fmi2Integer value[]);
  fmi2Status get_boolean(const fmi2ValueReference vr[], std::size_t n, fmi2Boolean value[]);
  fmi2Status set_boolean(const fmi2ValueReference vr[], std::size_t n, const fmi2Boolean value[]);
  /// The pointers stay valid until the string is set again or the instance is freed.
  fmi2Status get_string(const fmi2ValueReference vr[], std::size_t n, fmi2String value[]);
  fmi2Status set_string(const fmi2ValueReference vr[], std::size_t n, const fmi2String value[]);
  fmi2Status get_state(fmi2FMUstate* state);
  fmi2Status set_state(fmi2FMUstate state);
  fmi2Status free_state(fmi2FMUstate* state);
  fmi2Status serialized_size(fmi2FMUstate state, std::size_t* size);
  fmi2Status serialize(fmi2FMUstate state, fmi2Byte bytes[], std::size_t size);
  fmi2Status deserialize(const fmi2Byte bytes[], std::size_t size, fmi2FMUstate* state);
  // Model exchange
  fmi2Status enter_event_mode();
  fmi2Status new_discrete_states(fmi2EventInfo* info);
  fmi2Status enter_continuous_time_mode();
  fmi2Status completed_integrator_step(fmi2Boolean* enter_event_mode, fmi2Boolean* terminate);
  fmi2Status set_time(double t);
  fmi2Status set_continuous_states(const fmi2Real x[], std::size_t n);
  fmi2Status get_derivatives(fmi2Real dx[], std::size_t n);
  fmi2Status get_event_indicators(fmi2Real z[], std::size_t n);
  fmi2Status get_continuous_states(fmi2Real x[], std::size_t n);
  fmi2Status get_nominals(fmi2Real x[], std::size_t n);
  // Co-simulation
  fmi2Status do_step(double current, double h);
  fmi2Status get_real_status(fmi2StatusKind kind, fmi2Real* value);
  fmi2Status get_boolean_status(fmi2StatusKind kind, fmi2Boolean* value);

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
  template <class T>
  fmi2Status get_values(Type type, const char* function, const fmi2ValueReference vr[],
                        std::size_t n, T value[]);
  template <class T>
  fmi2Status set_values(Type type, const char* function, const fmi2ValueReference vr[],
                        std::size_t n, const T value[]);
  const Variable& variable(fmi2ValueReference vr, Type type, const char* function) const;
  /// Throws auvtrack::Error naming the first calculated variable that is not finite.
  void require_finite_outputs(const Model& m) const;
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
  fmi2CallbackFunctions callbacks_{};
  std::set<std::string> enabled_;
  unsigned mode_ = kInstantiated;
  fmi2Status worst_ = fmi2OK;  ///< worst status logged during the current call
  std::string guid_;

  Values values_;
  Experiment experiment_{};
  std::unique_ptr<Model> model_;
  bool parameters_changed_ = true;  ///< since the provisional model was built
  bool outputs_stale_ = true;
};

template <class Body>
fmi2Status Instance::run(const char* function, unsigned allowed, Body&& body,
                         const Interface* only) {
  if (mode_ == kFatal) {
    log(fmi2Fatal, "logStatusFatal",
        std::string(function) + ": the instance is in state Fatal (only fmi2FreeInstance)");
    return fmi2Fatal;
  }
  worst_ = fmi2OK;
  fmi2Status status = fmi2OK;
  bool refused = false;
  try {
    if (only) require(*only, function);
    if (!(mode_ & allowed))
      throw CallError(std::string(function) + " is not allowed in state " + mode_name(mode_));
    status = body();
  } catch (const Refused& e) {
    log(fmi2Error, "logStatusError", e.what());
    status = fmi2Error;
    refused = true;
  } catch (const auvtrack::Error& e) {
    log(fmi2Error, "logStatusError", std::string(function) + ": " + e.what());
    status = fmi2Error;
  } catch (const CallError& e) {
    log(fmi2Error, "logStatusError", e.what());
    status = fmi2Error;
  } catch (const std::bad_alloc&) {
    log(fmi2Fatal, "logStatusFatal", std::string(function) + ": out of memory");
    status = fmi2Fatal;
  } catch (const std::exception& e) {
    log(fmi2Fatal, "logStatusFatal", std::string(function) + ": internal error: " + e.what());
    status = fmi2Fatal;
  } catch (...) {
    log(fmi2Fatal, "logStatusFatal", std::string(function) + ": unknown internal error");
    status = fmi2Fatal;
  }
  if (worst_ > status) status = worst_;
  if (status == fmi2Fatal) {
    mode_ = kFatal;
  } else if (status == fmi2Error && !refused) {
    mode_ = kError;
  }
  return status;
}

}  // namespace auvtrack::fmi2
