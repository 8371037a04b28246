/// @file fmi2_functions.cpp
/// The FMI 2.0 ABI shim: every FMI 2.0 function (common, model exchange, co-simulation),
/// exported with default visibility (FMI2_Export) while everything else in the binary is
/// hidden. Each one is a call-state mask plus a body on the version-independent Instance
/// (fmu/common/instance.hpp). Functions of the interface
/// type the FMU does not provide, and optional capabilities it does not have, return
/// fmi2Error with a logged reason.
#include "../common/instance.hpp"

extern "C" {
#include "fmi2Functions.h"
}

#include <cstring>
#include <string>

using namespace auvtrack::fmi;

namespace {

// Call masks (FMI 2.0: ME state table 3.2.3, CS state table 4.2.4).
constexpr unsigned kAny = kInstantiated | kInitializationMode | kEventMode | kContinuousTimeMode |
                          kStepComplete | kStepFailed | kStepCanceled | kTerminated | kError;
constexpr unsigned kGet = kInitializationMode | kEventMode | kContinuousTimeMode | kStepComplete |
                          kStepFailed | kStepCanceled | kTerminated | kError;
constexpr unsigned kSetReal =
    kInstantiated | kInitializationMode | kEventMode | kContinuousTimeMode | kStepComplete;
constexpr unsigned kSetDiscrete = kInstantiated | kInitializationMode | kEventMode | kStepComplete;
constexpr unsigned kTerminate = kEventMode | kContinuousTimeMode | kStepComplete | kStepFailed;
constexpr unsigned kMEStates =
    kInitializationMode | kEventMode | kContinuousTimeMode | kTerminated | kError;
constexpr unsigned kStatus = kStepComplete | kStepFailed | kStepCanceled | kTerminated;

/// Run `body` on the instance behind `c` (NULL or foreign components give fmi2Error).
template <class Body>
fmi2Status call(fmi2Component c, const char* function, unsigned allowed, Body&& body,
                const Interface* only = nullptr) {
  Instance* i = Instance::from(c);
  if (!i) return fmi2Error;  // no instance: nowhere to log
  i->debug("logCalls", [&] { return std::string(function) + "()"; });
  return static_cast<fmi2Status>(
      i->run(function, allowed, [&] { return static_cast<Status>(body()); }, only));
}

constexpr unsigned kReal = type_bit(Type::Real);
constexpr unsigned kInteger = type_bit(Type::Integer) | type_bit(Type::Enumeration);
constexpr unsigned kBoolean = type_bit(Type::Boolean);

constexpr Interface kME = Interface::ModelExchange;
constexpr Interface kCS = Interface::CoSimulation;

fmi2Status unsupported(fmi2Component c, const char* function, const char* reason) {
  return call(c, function, kAny, [&]() -> fmi2Status {
    throw CallError(std::string(function) + " is not supported: " + reason);
  });
}

template <class Body>
fmi2Status call_me(fmi2Component c, const char* function, unsigned allowed, Body&& body) {
  return call(c, function, allowed, std::forward<Body>(body), &kME);
}

template <class Body>
fmi2Status call_cs(fmi2Component c, const char* function, unsigned allowed, Body&& body) {
  return call(c, function, allowed, std::forward<Body>(body), &kCS);
}

/// A co-simulation status that is never available: fmi2Discard with a logged warning.
fmi2Status no_status(fmi2Component c, const char* function, fmi2StatusKind s, const char* why) {
  return call_cs(c, function, kStatus, [&]() -> fmi2Status {
    Instance::from(c)->log(kWarning, "logStatusWarning",
                           std::string(function) + "(" + std::to_string(static_cast<int>(s)) +
                               "): no such status (" + why + ")");
    return fmi2Discard;
  });
}

}  // namespace

extern "C" {

// ------------------------------------------------------------------ common functions

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
  return call(c, "fmi2SetDebugLogging", kAny, [&] {
    return Instance::from(c)->set_debug_logging(loggingOn != fmi2False, nCategories, categories);
  });
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions* functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
  (void)fmuResourceLocation;
  (void)visible;
  const char* name = instanceName ? instanceName : "";
  auto fail = [&](const std::string& message) -> fmi2Component {
    if (functions && functions->logger)
      functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                        ("fmi2Instantiate: " + message).c_str());
    return nullptr;
  };
  try {
    const Definition& def = fmu_definition();
    const ModelInfo& info = def.info;
    if (!instanceName || !*instanceName) return fail("instanceName must be a non-empty string");
    if (!functions) return fail("functions (fmi2CallbackFunctions) is NULL");
    const std::string guid = info.guid();
    if (!fmuGUID || guid != fmuGUID)
      return fail(std::string("fmuGUID ") + (fmuGUID ? fmuGUID : "(null)") +
                  " does not match this FMU's GUID " + guid +
                  " (modelDescription.xml and binary differ)");
    Interface kind;
    if (fmuType == fmi2CoSimulation && info.co_simulation) {
      kind = Interface::CoSimulation;
    } else if (fmuType == fmi2ModelExchange && info.model_exchange) {
      kind = Interface::ModelExchange;
    } else {
      return fail(info.model_name + " does not provide " +
                  (fmuType == fmi2CoSimulation ? "co-simulation" : "model exchange"));
    }
    // The FMI 2.0 logger is printf-like: '%' is escaped so the text is printed as is.
    const fmi2CallbackFunctions callbacks = *functions;
    const std::string instance_name = name;
    Logger logger = [callbacks, instance_name](Status status, const char* category,
                                               const std::string& message) {
      if (!callbacks.logger) return;
      std::string text;
      text.reserve(message.size());
      for (char ch : message) {
        text += ch;
        if (ch == '%') text += '%';
      }
      callbacks.logger(callbacks.componentEnvironment, instance_name.c_str(),
                       static_cast<fmi2Status>(status), category, text.c_str());
    };
    auto* instance =
        new Instance(def, kind, name, std::move(logger), loggingOn != fmi2False, Api::Fmi2);
    instance->debug("logCalls", [&] {
      return std::string("fmi2Instantiate(") + name + ", " +
             (kind == Interface::CoSimulation ? "fmi2CoSimulation" : "fmi2ModelExchange") + ")";
    });
    return instance;
  } catch (const std::exception& e) {
    return fail(std::string("internal error: ") + e.what());
  } catch (...) {
    return fail("unknown internal error");
  }
}

void fmi2FreeInstance(fmi2Component c) {
  Instance* i = Instance::from(c);
  if (!i) return;
  i->debug("logCalls", [] { return std::string("fmi2FreeInstance()"); });
  delete i;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
  return call(c, "fmi2SetupExperiment", kInstantiated, [&] {
    return Instance::from(c)->setup_experiment("fmi2SetupExperiment", toleranceDefined != fmi2False,
                                               tolerance, startTime, stopTimeDefined != fmi2False,
                                               stopTime);
  });
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  return call(c, "fmi2EnterInitializationMode", kInstantiated,
              [&] { return Instance::from(c)->enter_initialization_mode(); });
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  return call(c, "fmi2ExitInitializationMode", kInitializationMode,
              [&] { return Instance::from(c)->exit_initialization_mode(); });
}

fmi2Status fmi2Terminate(fmi2Component c) {
  return call(c, "fmi2Terminate", kTerminate, [&] { return Instance::from(c)->terminate(); });
}

fmi2Status fmi2Reset(fmi2Component c) {
  return call(c, "fmi2Reset", kAny, [&] { return Instance::from(c)->reset(); });
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
  return call(c, "fmi2GetReal", kGet,
              [&] { return Instance::from(c)->get_values(kReal, "fmi2GetReal", vr, nvr, value); });
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
  return call(c, "fmi2GetInteger", kGet, [&] {
    return Instance::from(c)->get_values(kInteger, "fmi2GetInteger", vr, nvr, value);
  });
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
  return call(c, "fmi2GetBoolean", kGet, [&] {
    return Instance::from(c)->get_values(kBoolean, "fmi2GetBoolean", vr, nvr, value);
  });
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
  return call(c, "fmi2GetString", kGet,
              [&] { return Instance::from(c)->get_string("fmi2GetString", vr, nvr, value); });
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
  return call(c, "fmi2SetReal", kSetReal,
              [&] { return Instance::from(c)->set_values(kReal, "fmi2SetReal", vr, nvr, value); });
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
  return call(c, "fmi2SetInteger", kSetDiscrete, [&] {
    return Instance::from(c)->set_values(kInteger, "fmi2SetInteger", vr, nvr, value);
  });
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
  return call(c, "fmi2SetBoolean", kSetDiscrete, [&] {
    return Instance::from(c)->set_values(kBoolean, "fmi2SetBoolean", vr, nvr, value);
  });
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
  return call(c, "fmi2SetString", kSetDiscrete,
              [&] { return Instance::from(c)->set_string("fmi2SetString", vr, nvr, value); });
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
  return call(c, "fmi2GetFMUstate", kAny,
              [&] { return Instance::from(c)->get_state("fmi2GetFMUstate", FMUstate); });
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
  return call(c, "fmi2SetFMUstate", kAny,
              [&] { return Instance::from(c)->set_state("fmi2SetFMUstate", FMUstate); });
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
  return call(c, "fmi2FreeFMUstate", kAny,
              [&] { return Instance::from(c)->free_state("fmi2FreeFMUstate", FMUstate); });
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t* size) {
  return call(c, "fmi2SerializedFMUstateSize", kAny, [&] {
    return Instance::from(c)->serialized_size("fmi2SerializedFMUstateSize", FMUstate, size);
  });
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size) {
  return call(c, "fmi2SerializeFMUstate", kAny, [&] {
    return Instance::from(c)->serialize("fmi2SerializeFMUstate", FMUstate, serializedState, size);
  });
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate* FMUstate) {
  return call(c, "fmi2DeSerializeFMUstate", kAny, [&] {
    return Instance::from(c)->deserialize("fmi2DeSerializeFMUstate", serializedState, size,
                                          FMUstate);
  });
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
  (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown,
      (void)dvUnknown;
  return unsupported(c, "fmi2GetDirectionalDerivative",
                     "the FMU declares providesDirectionalDerivative=\"false\"");
}

// ------------------------------------------------------------------ model exchange

fmi2Status fmi2EnterEventMode(fmi2Component c) {
  return call_me(c, "fmi2EnterEventMode", kEventMode | kContinuousTimeMode,
                 [&] { return Instance::from(c)->enter_event_mode(); });
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo* fmi2eventInfo) {
  return call_me(c, "fmi2NewDiscreteStates", kEventMode, [&] {
    // No discrete states, no time or state events.
    if (!fmi2eventInfo) throw CallError("fmi2NewDiscreteStates: eventInfo is NULL");
    *fmi2eventInfo = fmi2EventInfo{fmi2False, fmi2False, fmi2False, fmi2False, fmi2False, 0.0};
    return fmi2OK;
  });
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
  return call_me(c, "fmi2EnterContinuousTimeMode", kEventMode,
                 [&] { return Instance::from(c)->enter_continuous_time_mode(); });
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean* enterEventMode,
                                       fmi2Boolean* terminateSimulation) {
  (void)noSetFMUStatePriorToCurrentPoint;
  return call_me(c, "fmi2CompletedIntegratorStep", kContinuousTimeMode, [&] {
    if (!enterEventMode || !terminateSimulation)
      throw CallError("fmi2CompletedIntegratorStep: NULL argument");
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
  });
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
  return call_me(c, "fmi2SetTime", kEventMode | kContinuousTimeMode,
                 [&] { return Instance::from(c)->set_time(time); });
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
  return call_me(c, "fmi2SetContinuousStates", kContinuousTimeMode,
                 [&] { return Instance::from(c)->set_continuous_states(x, nx); });
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
  return call_me(c, "fmi2GetDerivatives", kMEStates, [&] {
    return Instance::from(c)->get_derivatives("fmi2GetDerivatives", derivatives, nx);
  });
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
  return call_me(c, "fmi2GetEventIndicators", kMEStates,
                 [&] { return Instance::from(c)->get_event_indicators(eventIndicators, ni); });
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
  return call_me(c, "fmi2GetContinuousStates", kMEStates,
                 [&] { return Instance::from(c)->get_continuous_states(x, nx); });
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
  return call_me(c, "fmi2GetNominalsOfContinuousStates", kMEStates | kInstantiated,
                 [&] { return Instance::from(c)->get_nominals(x_nominal, nx); });
}

// ------------------------------------------------------------------ co-simulation

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
  (void)vr, (void)nvr, (void)order, (void)value;
  return unsupported(c, "fmi2SetRealInputDerivatives",
                     "inputs are held constant over a step (canInterpolateInputs=\"false\")");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
  (void)vr, (void)nvr, (void)order, (void)value;
  return unsupported(c, "fmi2GetRealOutputDerivatives",
                     "the FMU declares maxOutputDerivativeOrder=\"0\"");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
  (void)noSetFMUStatePriorToCurrentPoint;
  return call_cs(c, "fmi2DoStep", kStepComplete, [&] {
    return Instance::from(c)->do_step(currentCommunicationPoint, communicationStepSize);
  });
}

fmi2Status fmi2CancelStep(fmi2Component c) {
  return unsupported(c, "fmi2CancelStep",
                     "fmi2DoStep is synchronous (canRunAsynchronuously=\"false\")");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
  (void)value;
  return no_status(c, "fmi2GetStatus", s, "fmi2DoStep never returns fmi2Pending");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
  return call_cs(c, "fmi2GetRealStatus", kStatus, [&] {
    Instance* i = Instance::from(c);
    if (!value) throw CallError("fmi2GetRealStatus: value is NULL");
    if (s != fmi2LastSuccessfulTime) {
      i->log(kWarning, "logStatusWarning",
             "fmi2GetRealStatus: only fmi2LastSuccessfulTime is available");
      return fmi2Discard;
    }
    *value = i->time();
    return fmi2OK;
  });
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value) {
  (void)value;
  return no_status(c, "fmi2GetIntegerStatus", s, "FMI 2.0 defines no Integer status");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
  return call_cs(c, "fmi2GetBooleanStatus", kStatus, [&] {
    if (!value) throw CallError("fmi2GetBooleanStatus: value is NULL");
    if (s != fmi2Terminated) {
      Instance::from(c)->log(kWarning, "logStatusWarning",
                             "fmi2GetBooleanStatus: only fmi2Terminated is available");
      return fmi2Discard;
    }
    *value = fmi2False;  // the FMU never requests termination
    return fmi2OK;
  });
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
  (void)value;
  return no_status(c, "fmi2GetStringStatus", s, "fmi2DoStep never returns fmi2Pending");
}

}  // extern "C"
