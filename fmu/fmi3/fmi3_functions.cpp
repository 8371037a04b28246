/// @file fmi3_functions.cpp
/// The FMI 3.0 ABI shim: every function of fmi3Functions.h, exported with default
/// visibility (FMI3_Export) while everything else in the binary is hidden, each a
/// call-state mask plus a body on the version-independent Instance
/// (fmu/common/instance.hpp), as fmu/fmi2/fmi2_functions.cpp is for FMI 2.0.
///
/// What the FMUs provide: co-simulation (every FMU) and model exchange (AUVPlant), Float64,
/// Int32, Enumeration (fmi3GetInt64 / fmi3SetInt64), Boolean and String variables, FMU
/// states (get, set, serialize). Everything else of the API is exported too, as FMI 3.0
/// requires (importers such as fmpy refuse a binary lacking any): scheduled execution,
/// configuration mode, clocks, the other integer and float widths, Binary variables,
/// directional and adjoint derivatives, per-element dependencies, output derivatives
/// and discrete-state evaluation return fmi3Error with a logged reason. Event mode in
/// co-simulation is not supported (hasEventMode="false"): an importer asking for it with
/// eventModeUsed gets no instance.
#include "../common/instance.hpp"

extern "C" {
#include "fmi3Functions.h"
}

#include <string>

using namespace auvtrack::fmi;

namespace {

// Call masks (FMI 3.0 section 4.2: the ME and CS state machines; kStepComplete is
// StepMode).
constexpr unsigned kAny = kInstantiated | kInitializationMode | kEventMode | kContinuousTimeMode |
                          kStepComplete | kTerminated | kError;
constexpr unsigned kGet =
    kInitializationMode | kEventMode | kContinuousTimeMode | kStepComplete | kTerminated | kError;
constexpr unsigned kSetFloat =
    kInstantiated | kInitializationMode | kEventMode | kContinuousTimeMode | kStepComplete;
constexpr unsigned kSetDiscrete = kInstantiated | kInitializationMode | kEventMode | kStepComplete;
constexpr unsigned kTerminate = kEventMode | kContinuousTimeMode | kStepComplete;
constexpr unsigned kMEStates =
    kInitializationMode | kEventMode | kContinuousTimeMode | kTerminated | kError;

constexpr Interface kME = Interface::ModelExchange;
constexpr Interface kCS = Interface::CoSimulation;

constexpr unsigned kFloat64 = type_bit(Type::Real);
constexpr unsigned kInt32 = type_bit(Type::Integer);
constexpr unsigned kEnumeration = type_bit(Type::Enumeration);
constexpr unsigned kBooleanType = type_bit(Type::Boolean);

/// Run `body` on the instance behind `c` (NULL or foreign instances give fmi3Error).
template <class Body>
fmi3Status call(fmi3Instance c, const char* function, unsigned allowed, Body&& body,
                const Interface* only = nullptr) {
  Instance* i = Instance::from(c);
  if (!i) return fmi3Error;  // no instance: nowhere to log
  i->debug("logCalls", [&] { return std::string(function) + "()"; });
  return static_cast<fmi3Status>(
      i->run(function, allowed, [&] { return static_cast<Status>(body()); }, only));
}

template <class Body>
fmi3Status call_me(fmi3Instance c, const char* function, unsigned allowed, Body&& body) {
  return call(c, function, allowed, std::forward<Body>(body), &kME);
}

template <class Body>
fmi3Status call_cs(fmi3Instance c, const char* function, unsigned allowed, Body&& body) {
  return call(c, function, allowed, std::forward<Body>(body), &kCS);
}

fmi3Status unsupported(fmi3Instance c, const char* function, const char* reason) {
  return call(c, function, kAny, [&]() -> fmi3Status {
    throw CallError(std::string(function) + " is not supported: " + reason);
  });
}

/// FMI 3.0 getters and setters carry nValues (array elements): all variables are scalars.
void require_scalars(const char* function, std::size_t nvr, std::size_t n) {
  if (n != nvr)
    throw CallError(std::string(function) + ": nValues = " + std::to_string(n) +
                    " differs from nValueReferences = " + std::to_string(nvr) +
                    " (every variable is a scalar)");
}

template <class T>
fmi3Status get(fmi3Instance c, const char* function, unsigned types, const fmi3ValueReference vr[],
               size_t nvr, T values[], size_t n) {
  return call(c, function, kGet, [&] {
    require_scalars(function, nvr, n);
    return Instance::from(c)->get_values(types, function, vr, nvr, values);
  });
}

template <class T>
fmi3Status set(fmi3Instance c, const char* function, unsigned allowed, unsigned types,
               const fmi3ValueReference vr[], size_t nvr, const T values[], size_t n) {
  return call(c, function, allowed, [&] {
    require_scalars(function, nvr, n);
    return Instance::from(c)->set_values(types, function, vr, nvr, values);
  });
}

/// The FMU has no variables of an FMI 3.0 type other than Float64, Int32, Enumeration,
/// Boolean and String.
fmi3Status no_such_type(fmi3Instance c, const char* function, const char* type) {
  return unsupported(c, function, (std::string("the FMU has no ") + type + " variables").c_str());
}

/// fmi3Instantiate*: checks, the logger, the instance (nullptr on failure, logged).
fmi3Instance instantiate(const char* function, fmi3String instanceName,
                         fmi3String instantiationToken, fmi3Boolean loggingOn,
                         fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage,
                         Interface kind, const char* refusal) {
  const std::string name = instanceName ? instanceName : "";
  auto fail = [&](const std::string& message) -> fmi3Instance {
    if (logMessage)
      logMessage(environment, fmi3Error, "logStatusError",
                 (std::string(function) + ": " + message).c_str());
    return nullptr;
  };
  try {
    const Definition& def = fmu_definition();
    const ModelInfo& info = def.info;
    if (refusal) return fail(refusal);
    if (name.empty()) return fail("instanceName must be a non-empty string");
    const std::string token = info.guid();
    if (!instantiationToken || token != instantiationToken)
      return fail(std::string("instantiationToken ") +
                  (instantiationToken ? instantiationToken : "(null)") +
                  " does not match this FMU's " + token +
                  " (modelDescription.xml and binary differ)");
    if ((kind == Interface::CoSimulation && !info.co_simulation) ||
        (kind == Interface::ModelExchange && !info.model_exchange))
      return fail(info.model_name + " does not provide " +
                  (kind == Interface::CoSimulation ? "co-simulation" : "model exchange"));
    Logger logger = [environment, logMessage](Status status, const char* category,
                                              const std::string& message) {
      if (logMessage)
        logMessage(environment, static_cast<fmi3Status>(status), category, message.c_str());
    };
    auto* instance = new Instance(def, kind, name, std::move(logger), loggingOn, Api::Fmi3);
    instance->debug("logCalls", [&] { return std::string(function) + "(" + name + ")"; });
    return instance;
  } catch (const std::exception& e) {
    return fail(std::string("internal error: ") + e.what());
  } catch (...) {
    return fail("unknown internal error");
  }
}

}  // namespace

extern "C" {

// ------------------------------------------------------------------ common functions

const char* fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
  return call(instance, "fmi3SetDebugLogging", kAny, [&] {
    return Instance::from(instance)->set_debug_logging(loggingOn, nCategories, categories);
  });
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
  (void)resourcePath, (void)visible;
  return instantiate("fmi3InstantiateModelExchange", instanceName, instantiationToken, loggingOn,
                     instanceEnvironment, logMessage, kME, nullptr);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
  (void)resourcePath, (void)visible, (void)earlyReturnAllowed, (void)requiredIntermediateVariables,
      (void)intermediateUpdate;
  const char* refusal = nullptr;
  if (eventModeUsed)
    refusal = "eventModeUsed: the FMU has no event mode in co-simulation (hasEventMode=\"false\")";
  else if (nRequiredIntermediateVariables > 0)
    refusal = "the FMU provides no intermediate update (providesIntermediateUpdate=\"false\")";
  return instantiate("fmi3InstantiateCoSimulation", instanceName, instantiationToken, loggingOn,
                     instanceEnvironment, logMessage, kCS, refusal);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
  (void)resourcePath, (void)visible, (void)clockUpdate, (void)lockPreemption,
      (void)unlockPreemption;
  return instantiate("fmi3InstantiateScheduledExecution", instanceName, instantiationToken,
                     loggingOn, instanceEnvironment, logMessage, kCS,
                     "scheduled execution is not supported (co-simulation and, for AUVPlant, "
                     "model exchange are)");
}

void fmi3FreeInstance(fmi3Instance instance) {
  Instance* i = Instance::from(instance);
  if (!i) return;
  i->debug("logCalls", [] { return std::string("fmi3FreeInstance()"); });
  delete i;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
  return call(instance, "fmi3EnterInitializationMode", kInstantiated, [&] {
    Instance* i = Instance::from(instance);
    i->setup_experiment("fmi3EnterInitializationMode", toleranceDefined, tolerance, startTime,
                        stopTimeDefined, stopTime);
    return i->enter_initialization_mode();
  });
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
  return call(instance, "fmi3ExitInitializationMode", kInitializationMode,
              [&] { return Instance::from(instance)->exit_initialization_mode(); });
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
  return call_me(instance, "fmi3EnterEventMode", kEventMode | kContinuousTimeMode,
                 [&] { return Instance::from(instance)->enter_event_mode(); });
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
  return call(instance, "fmi3Terminate", kTerminate,
              [&] { return Instance::from(instance)->terminate(); });
}

fmi3Status fmi3Reset(fmi3Instance instance) {
  return call(instance, "fmi3Reset", kAny, [&] { return Instance::from(instance)->reset(); });
}

// ------------------------------------------------------------------ getters

fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float32 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3GetFloat32", "Float32");
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t n) {
  return get(instance, "fmi3GetFloat64", kFloat64, vr, nvr, values, n);
}

fmi3Status fmi3GetInt8(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                       fmi3Int8 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3GetInt8", "Int8");
}

fmi3Status fmi3GetUInt8(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3UInt8 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3GetUInt8", "UInt8");
}

fmi3Status fmi3GetInt16(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int16 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3GetInt16", "Int16");
}

fmi3Status fmi3GetUInt16(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         fmi3UInt16 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3GetUInt16", "UInt16");
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t n) {
  return get(instance, "fmi3GetInt32", kInt32, vr, nvr, values, n);
}

fmi3Status fmi3GetUInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         fmi3UInt32 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3GetUInt32", "UInt32");
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int64 values[], size_t n) {
  return get(instance, "fmi3GetInt64", kEnumeration, vr, nvr, values, n);
}

fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         fmi3UInt64 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3GetUInt64", "UInt64");
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t n) {
  return get(instance, "fmi3GetBoolean", kBooleanType, vr, nvr, values, n);
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         fmi3String values[], size_t n) {
  return call(instance, "fmi3GetString", kGet, [&] {
    require_scalars("fmi3GetString", nvr, n);
    return Instance::from(instance)->get_string("fmi3GetString", vr, nvr, values);
  });
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t n) {
  (void)vr, (void)nvr, (void)valueSizes, (void)values, (void)n;
  return no_such_type(instance, "fmi3GetBinary", "Binary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[]) {
  (void)vr, (void)nvr, (void)values;
  return no_such_type(instance, "fmi3GetClock", "Clock");
}

// ------------------------------------------------------------------ setters

fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float32 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3SetFloat32", "Float32");
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t n) {
  return set(instance, "fmi3SetFloat64", kSetFloat, kFloat64, vr, nvr, values, n);
}

fmi3Status fmi3SetInt8(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                       const fmi3Int8 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3SetInt8", "Int8");
}

fmi3Status fmi3SetUInt8(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3UInt8 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3SetUInt8", "UInt8");
}

fmi3Status fmi3SetInt16(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int16 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3SetInt16", "Int16");
}

fmi3Status fmi3SetUInt16(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3UInt16 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3SetUInt16", "UInt16");
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t n) {
  return set(instance, "fmi3SetInt32", kSetDiscrete, kInt32, vr, nvr, values, n);
}

fmi3Status fmi3SetUInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3UInt32 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3SetUInt32", "UInt32");
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int64 values[], size_t n) {
  return set(instance, "fmi3SetInt64", kSetDiscrete, kEnumeration, vr, nvr, values, n);
}

fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3UInt64 values[], size_t n) {
  (void)vr, (void)nvr, (void)values, (void)n;
  return no_such_type(instance, "fmi3SetUInt64", "UInt64");
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t n) {
  return set(instance, "fmi3SetBoolean", kSetDiscrete, kBooleanType, vr, nvr, values, n);
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t n) {
  return call(instance, "fmi3SetString", kSetDiscrete, [&] {
    require_scalars("fmi3SetString", nvr, n);
    return Instance::from(instance)->set_string("fmi3SetString", vr, nvr, values);
  });
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t n) {
  (void)vr, (void)nvr, (void)valueSizes, (void)values, (void)n;
  return no_such_type(instance, "fmi3SetBinary", "Binary");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[]) {
  (void)vr, (void)nvr, (void)values;
  return no_such_type(instance, "fmi3SetClock", "Clock");
}

// ------------------------------------------------------------------ dependencies

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t* nDependencies) {
  (void)valueReference, (void)nDependencies;
  return unsupported(instance, "fmi3GetNumberOfVariableDependencies",
                     "the dependencies are in modelDescription.xml "
                     "(providesPerElementDependencies=\"false\")");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies) {
  (void)dependent, (void)elementIndicesOfDependent, (void)independents,
      (void)elementIndicesOfIndependents, (void)dependencyKinds, (void)nDependencies;
  return unsupported(instance, "fmi3GetVariableDependencies",
                     "the dependencies are in modelDescription.xml "
                     "(providesPerElementDependencies=\"false\")");
}

// ------------------------------------------------------------------ FMU state

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState* FMUState) {
  return call(instance, "fmi3GetFMUState", kAny,
              [&] { return Instance::from(instance)->get_state("fmi3GetFMUState", FMUState); });
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
  return call(instance, "fmi3SetFMUState", kAny,
              [&] { return Instance::from(instance)->set_state("fmi3SetFMUState", FMUState); });
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState* FMUState) {
  return call(instance, "fmi3FreeFMUState", kAny,
              [&] { return Instance::from(instance)->free_state("fmi3FreeFMUState", FMUState); });
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t* size) {
  return call(instance, "fmi3SerializedFMUStateSize", kAny, [&] {
    return Instance::from(instance)->serialized_size("fmi3SerializedFMUStateSize", FMUState, size);
  });
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
  return call(instance, "fmi3SerializeFMUState", kAny, [&] {
    return Instance::from(instance)->serialize("fmi3SerializeFMUState", FMUState, serializedState,
                                               size);
  });
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState* FMUState) {
  return call(instance, "fmi3DeserializeFMUState", kAny, [&] {
    return Instance::from(instance)->deserialize("fmi3DeserializeFMUState", serializedState, size,
                                                 FMUState);
  });
}

// ------------------------------------------------------------------ derivatives

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
  (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed,
      (void)sensitivity, (void)nSensitivity;
  return unsupported(instance, "fmi3GetDirectionalDerivative",
                     "the FMU declares providesDirectionalDerivatives=\"false\"");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
  (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed,
      (void)sensitivity, (void)nSensitivity;
  return unsupported(instance, "fmi3GetAdjointDerivative",
                     "the FMU declares providesAdjointDerivatives=\"false\"");
}

// ------------------------------------------------------------------ configuration, clocks

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
  return unsupported(instance, "fmi3EnterConfigurationMode",
                     "the FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
  return unsupported(instance, "fmi3ExitConfigurationMode", "the FMU has no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
  (void)vr, (void)nvr, (void)intervals, (void)qualifiers;
  return no_such_type(instance, "fmi3GetIntervalDecimal", "Clock");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
  (void)vr, (void)nvr, (void)counters, (void)resolutions, (void)qualifiers;
  return no_such_type(instance, "fmi3GetIntervalFraction", "Clock");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[]) {
  (void)vr, (void)nvr, (void)shifts;
  return no_such_type(instance, "fmi3GetShiftDecimal", "Clock");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
  (void)vr, (void)nvr, (void)counters, (void)resolutions;
  return no_such_type(instance, "fmi3GetShiftFraction", "Clock");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[]) {
  (void)vr, (void)nvr, (void)intervals;
  return no_such_type(instance, "fmi3SetIntervalDecimal", "Clock");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
  (void)vr, (void)nvr, (void)counters, (void)resolutions;
  return no_such_type(instance, "fmi3SetIntervalFraction", "Clock");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[]) {
  (void)vr, (void)nvr, (void)shifts;
  return no_such_type(instance, "fmi3SetShiftDecimal", "Clock");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
  (void)vr, (void)nvr, (void)counters, (void)resolutions;
  return no_such_type(instance, "fmi3SetShiftFraction", "Clock");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
  return unsupported(instance, "fmi3EvaluateDiscreteStates",
                     "the FMU declares providesEvaluateDiscreteStates=\"false\"");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean* discreteStatesNeedUpdate,
                                    fmi3Boolean* terminateSimulation,
                                    fmi3Boolean* nominalsOfContinuousStatesChanged,
                                    fmi3Boolean* valuesOfContinuousStatesChanged,
                                    fmi3Boolean* nextEventTimeDefined, fmi3Float64* nextEventTime) {
  return call_me(instance, "fmi3UpdateDiscreteStates", kEventMode, [&] {
    // No discrete states, no time or state events.
    for (fmi3Boolean* flag :
         {discreteStatesNeedUpdate, terminateSimulation, nominalsOfContinuousStatesChanged,
          valuesOfContinuousStatesChanged, nextEventTimeDefined})
      if (flag) *flag = fmi3False;
    if (nextEventTime) *nextEventTime = 0.0;
    return fmi3OK;
  });
}

// ------------------------------------------------------------------ model exchange

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
  return call_me(instance, "fmi3EnterContinuousTimeMode", kEventMode,
                 [&] { return Instance::from(instance)->enter_continuous_time_mode(); });
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean* enterEventMode,
                                       fmi3Boolean* terminateSimulation) {
  (void)noSetFMUStatePriorToCurrentPoint;
  return call_me(instance, "fmi3CompletedIntegratorStep", kContinuousTimeMode, [&] {
    if (!enterEventMode || !terminateSimulation)
      throw CallError("fmi3CompletedIntegratorStep: NULL argument");
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
  });
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
  return call_me(instance, "fmi3SetTime", kEventMode | kContinuousTimeMode,
                 [&] { return Instance::from(instance)->set_time(time); });
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
  return call_me(instance, "fmi3SetContinuousStates", kContinuousTimeMode, [&] {
    return Instance::from(instance)->set_continuous_states(continuousStates, nContinuousStates);
  });
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
  return call_me(instance, "fmi3GetContinuousStateDerivatives", kMEStates, [&] {
    return Instance::from(instance)->get_derivatives("fmi3GetContinuousStateDerivatives",
                                                     derivatives, nContinuousStates);
  });
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
  return call_me(instance, "fmi3GetEventIndicators", kMEStates, [&] {
    return Instance::from(instance)->get_event_indicators(eventIndicators, nEventIndicators);
  });
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
  return call_me(instance, "fmi3GetContinuousStates", kMEStates, [&] {
    return Instance::from(instance)->get_continuous_states(continuousStates, nContinuousStates);
  });
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
  return call_me(instance, "fmi3GetNominalsOfContinuousStates", kMEStates | kInstantiated, [&] {
    return Instance::from(instance)->get_nominals(nominals, nContinuousStates);
  });
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t* nEventIndicators) {
  return call_me(instance, "fmi3GetNumberOfEventIndicators", kMEStates | kInstantiated, [&] {
    if (!nEventIndicators) throw CallError("fmi3GetNumberOfEventIndicators: NULL argument");
    *nEventIndicators = 0;
    return fmi3OK;
  });
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t* nContinuousStates) {
  return call_me(instance, "fmi3GetNumberOfContinuousStates", kMEStates | kInstantiated, [&] {
    if (!nContinuousStates) throw CallError("fmi3GetNumberOfContinuousStates: NULL argument");
    *nContinuousStates = Instance::from(instance)->info().number_of_continuous_states();
    return fmi3OK;
  });
}

// ------------------------------------------------------------------ co-simulation

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
  return unsupported(instance, "fmi3EnterStepMode",
                     "the FMU has no event mode in co-simulation (hasEventMode=\"false\"): "
                     "fmi3ExitInitializationMode enters step mode");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t n) {
  (void)vr, (void)nvr, (void)orders, (void)values, (void)n;
  return unsupported(instance, "fmi3GetOutputDerivatives",
                     "the FMU declares maxOutputDerivativeOrder=\"0\"");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean* eventHandlingNeeded, fmi3Boolean* terminateSimulation,
                      fmi3Boolean* earlyReturn, fmi3Float64* lastSuccessfulTime) {
  (void)noSetFMUStatePriorToCurrentPoint;
  return call_cs(instance, "fmi3DoStep", kStepComplete, [&] {
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
      throw CallError("fmi3DoStep: NULL argument");
    Instance* i = Instance::from(instance);
    const Status status = i->do_step(currentCommunicationPoint, communicationStepSize);
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;  // the FMU never requests termination
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = i->time();
    return status;
  });
}

// ------------------------------------------------------------------ scheduled execution

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
  (void)clockReference, (void)activationTime;
  return unsupported(instance, "fmi3ActivateModelPartition",
                     "scheduled execution is not supported");
}

}  // extern "C"
