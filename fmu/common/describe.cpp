/// @file describe.cpp
/// The build-time generator: a small host program linked with one FMU's variable table
/// (its fmu_definition()) that writes
///   <dir>/modelDescription.xml        FMI 2.0 (default) or FMI 3.0 (--fmi-version 3)
///                                     model description
///   <dir>/documentation/index.html    what the FMU is (the model folder's description.html)
///                                     and its variables table
/// and with --markdown FILE, the variables table as Markdown (spliced into docs/fmu.md).
/// (The cross-check reference results are written by fmu/make_crosscheck.py from the
/// built FMU.)
///
/// Usage: describe OUTDIR --description description.html [--fmi-version 2|3]
///                        [--markdown FILE] [--runtime-dependency LIB]...
/// The GUID (FMI 3.0: the instantiationToken) is the table's hash (ModelInfo::guid), the
/// same function the binary uses in fmi2Instantiate / fmi3Instantiate*, so the XML and
/// the binary cannot disagree.
///
/// Both versions come from the same table: ModelStructure Outputs and Derivatives carry
/// the table's dependencies; InitialUnknowns carry the dependencies at the start time
/// (Variable::initial_dependencies, plus the inputs among the dependencies, plus what the
/// states among them depend on initially); min/max are the core's bounds; choices are
/// Enumerations (TypeDefinitions).
#include "model.hpp"

#include <auvtrack/version.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

using namespace auvtrack::fmi;
namespace fs = std::filesystem;

namespace {

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string md_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

/// The parameters and inputs `vr` depends on at the start time: its own
/// initial_dependencies, the inputs among its dependencies and, for the continuous states
/// among them, what those depend on at the start time (a state is an initial unknown).
std::set<unsigned> initial_dependencies(const ModelInfo& info, unsigned vr) {
  std::set<unsigned> out;
  const Variable& v = info.at(vr);
  for (const auto& d : v.initial_dependencies) out.insert(info.vr(d));
  const auto states = info.states();
  for (const auto& d : v.dependencies) {
    const unsigned k = info.vr(d);
    if (info.at(k).causality == Causality::Input || info.at(k).causality == Causality::Parameter) {
      out.insert(k);
    } else if (k != vr && std::find(states.begin(), states.end(), k) != states.end()) {
      const auto more = initial_dependencies(info, k);
      out.insert(more.begin(), more.end());
    }
  }
  return out;
}

/// The initial unknowns: outputs with initial approx/calculated, the states and the
/// derivatives (calculated).
std::set<unsigned> initial_unknowns(const ModelInfo& info) {
  std::set<unsigned> initial;
  for (unsigned vr = 0; vr < info.size(); ++vr) {
    const Variable& v = info.at(vr);
    if (v.causality == Causality::Output &&
        (v.initial == Initial::Approx || v.initial == Initial::Calculated))
      initial.insert(vr);
  }
  for (unsigned d : info.derivatives()) {
    for (unsigned vr : {d, info.vr(info.at(d).derivative_of)}) {
      const Variable& v = info.at(vr);
      if (v.initial == Initial::Approx || v.initial == Initial::Calculated) initial.insert(vr);
    }
  }
  return initial;
}

/// The references of `vrs` (FMI 2.0: 1-based ModelVariables indices; FMI 3.0: value
/// references), ascending, space-separated.
std::string references(const std::set<unsigned>& vrs, int version) {
  std::string out;
  for (unsigned i : vrs) out += (out.empty() ? "" : " ") + std::to_string(version == 2 ? i + 1 : i);
  return out;
}

std::set<unsigned> dependencies(const ModelInfo& info, unsigned vr) {
  std::set<unsigned> out;
  for (const auto& n : info.at(vr).dependencies) out.insert(info.vr(n));
  return out;
}

std::string start_text(const Variable& v) {
  if (v.string_start) return *v.string_start;
  if (!v.start) return "";
  switch (v.type) {
    case Type::Integer:
    case Type::Enumeration:
      return std::to_string(static_cast<long long>(*v.start));
    case Type::Boolean:
      return *v.start != 0.0 ? "true" : "false";
    case Type::Real:
    case Type::String:
      break;
  }
  return format_real(*v.start);
}

/// The build time, UTC, as xs:dateTime (SOURCE_DATE_EPOCH when set: reproducible builds).
std::string generation_date_and_time() {
  std::time_t t = std::time(nullptr);
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH")) t = std::strtoll(epoch, nullptr, 10);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

constexpr const char* kCopyright = "Copyright (c) 2026, the auvtrack developers";
constexpr const char* kLicense = "BSD-3-Clause";

std::string header(const ModelInfo& info, int version) {
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- Generated at build time from the variable table in fmu/" << info.model_name
    << "/ by fmu/common/describe.cpp. Do not edit. -->\n"
    << "<fmiModelDescription fmiVersion=\"" << version << ".0\" modelName=\"" << info.model_name
    << "\" " << (version == 2 ? "guid" : "instantiationToken") << "=\"" << info.guid()
    << "\" description=\"" << xml_escape(info.description) << "\" author=\"auvtrack\" version=\""
    << info.version << "\" copyright=\"" << kCopyright << "\" license=\"" << kLicense
    << "\" generationTool=\"auvtrack " << auvtrack::version
    << " (fmu/common/describe)\" generationDateAndTime=\"" << generation_date_and_time()
    << "\" variableNamingConvention=\"flat\""
    << (version == 2 ? " numberOfEventIndicators=\"0\"" : "") << ">\n";
  return o.str();
}

/// The units the variables use (FMI 3.0: and the time's, "s").
std::string unit_definitions(const ModelInfo& info, int version) {
  std::ostringstream o;
  std::set<std::string> used;
  if (version == 3) used.insert("s");
  for (const auto& v : info.variables())
    if (!v.unit.empty()) used.insert(v.unit);
  o << "  <UnitDefinitions>\n";
  for (const auto& u : ModelInfo::units()) {
    if (!used.count(u.name)) continue;
    if (!u.has_base_unit) {
      o << "    <Unit name=\"" << xml_escape(u.name) << "\"/>\n";
      continue;
    }
    o << "    <Unit name=\"" << xml_escape(u.name) << "\">\n      <BaseUnit";
    if (u.kg) o << " kg=\"" << u.kg << "\"";
    if (u.m) o << " m=\"" << u.m << "\"";
    if (u.s) o << " s=\"" << u.s << "\"";
    if (u.rad) o << " rad=\"" << u.rad << "\"";
    o << "/>\n    </Unit>\n";
  }
  o << "  </UnitDefinitions>\n";
  return o.str();
}

/// The Enumerations the table uses (FMI 2.0 SimpleType, FMI 3.0 EnumerationType).
std::string type_definitions(const ModelInfo& info, int version) {
  std::set<std::string> used;
  for (const auto& v : info.variables())
    if (v.type == Type::Enumeration) used.insert(v.declared_type);
  if (used.empty()) return "";
  std::ostringstream o;
  o << "  <TypeDefinitions>\n";
  for (const auto& e : info.enumerations) {
    if (!used.count(e.name)) continue;
    const std::string head =
        "name=\"" + e.name + "\" description=\"" + xml_escape(e.description) + "\"";
    o << (version == 2 ? "    <SimpleType " + head + ">\n      <Enumeration>\n"
                       : "    <EnumerationType " + head + ">\n");
    for (std::size_t i = 0; i < e.items.size(); ++i)
      o << (version == 2 ? "        " : "      ") << "<Item name=\"" << e.items[i].name
        << "\" value=\"" << i << "\" description=\"" << xml_escape(e.items[i].description)
        << "\"/>\n";
    o << (version == 2 ? "      </Enumeration>\n    </SimpleType>\n" : "    </EnumerationType>\n");
  }
  o << "  </TypeDefinitions>\n";
  return o.str();
}

std::string log_categories_and_experiment(const ModelInfo& info) {
  std::ostringstream o;
  const auto& ex = info.default_experiment;
  o << "  <LogCategories>\n";
  for (const auto& c : ModelInfo::log_categories())
    o << "    <Category name=\"" << c.name << "\" description=\"" << xml_escape(c.description)
      << "\"/>\n";
  o << "  </LogCategories>\n";
  o << "  <DefaultExperiment startTime=\"" << format_real(ex.start_time) << "\" stopTime=\""
    << format_real(ex.stop_time) << "\" tolerance=\"" << format_real(ex.tolerance)
    << "\" stepSize=\"" << format_real(ex.step_size) << "\"/>\n";
  return o.str();
}

/// unit, min, max, nominal, start (and, FMI 3.0, the declared type) of a variable.
std::string value_attributes(const Variable& v, int version) {
  std::ostringstream o;
  if (!v.declared_type.empty()) o << " declaredType=\"" << v.declared_type << "\"";
  if (!v.unit.empty()) o << " unit=\"" << xml_escape(v.unit) << "\"";
  const auto bound = [&](double x) {
    return v.type == Type::Integer ? std::to_string(static_cast<long long>(x)) : format_real(x);
  };
  if (v.min) o << " min=\"" << bound(*v.min) << "\"";
  if (v.max) o << " max=\"" << bound(*v.max) << "\"";
  if (v.nominal) o << " nominal=\"" << format_real(*v.nominal) << "\"";
  if (v.start && (version == 2 || v.type != Type::String))
    o << " start=\"" << xml_escape(start_text(v)) << "\"";
  if (v.string_start && version == 2) o << " start=\"" << xml_escape(*v.string_start) << "\"";
  return o.str();
}

std::string model_description_2(const ModelInfo& info) {
  std::ostringstream o;
  o << header(info, 2);
  const char* common =
      " canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\""
      " canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\""
      " providesDirectionalDerivative=\"false\"";
  if (info.model_exchange)
    o << "  <ModelExchange modelIdentifier=\"" << info.model_name
      << "\" needsExecutionTool=\"false\" completedIntegratorStepNotNeeded=\"true\"" << common
      << "/>\n";
  if (info.co_simulation)
    o << "  <CoSimulation modelIdentifier=\"" << info.model_name
      << "\" needsExecutionTool=\"false\" canHandleVariableCommunicationStepSize=\"true\""
         " canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\""
         " canRunAsynchronuously=\"false\""
      << common << "/>\n";
  o << unit_definitions(info, 2) << type_definitions(info, 2)
    << log_categories_and_experiment(info);

  o << "  <ModelVariables>\n";
  for (unsigned vr = 0; vr < info.size(); ++vr) {
    const Variable& v = info.at(vr);
    o << "    <!-- index " << vr + 1 << " -->\n"
      << "    <ScalarVariable name=\"" << xml_escape(v.name) << "\" valueReference=\"" << vr
      << "\" description=\"" << xml_escape(v.description) << "\" causality=\""
      << to_string(v.causality) << "\" variability=\"" << to_string(v.variability) << "\"";
    if (v.initial != Initial::None) o << " initial=\"" << to_string(v.initial) << "\"";
    o << ">\n      <" << to_string(v.type) << value_attributes(v, 2);
    if (!v.derivative_of.empty()) o << " derivative=\"" << info.vr(v.derivative_of) + 1 << "\"";
    o << "/>\n    </ScalarVariable>\n";
  }
  o << "  </ModelVariables>\n";

  const auto unknown = [&](unsigned vr, const std::set<unsigned>& deps, bool known) {
    std::string s = "    <Unknown index=\"" + std::to_string(vr + 1) + "\"";
    if (known) s += " dependencies=\"" + references(deps, 2) + "\"";
    return s + "/>\n";
  };
  o << "  <ModelStructure>\n";
  o << "   <Outputs>\n";
  for (unsigned vr = 0; vr < info.size(); ++vr)
    if (info.at(vr).causality == Causality::Output)
      o << unknown(vr, dependencies(info, vr), info.at(vr).dependencies_known);
  o << "   </Outputs>\n";
  const auto derivatives = info.derivatives();
  if (!derivatives.empty()) {
    o << "   <Derivatives>\n";
    for (unsigned vr : derivatives)
      o << unknown(vr, dependencies(info, vr), info.at(vr).dependencies_known);
    o << "   </Derivatives>\n";
  }
  const auto initial = initial_unknowns(info);
  if (!initial.empty()) {
    o << "   <InitialUnknowns>\n";
    for (unsigned vr : initial) o << unknown(vr, initial_dependencies(info, vr), true);
    o << "   </InitialUnknowns>\n";
  }
  o << "  </ModelStructure>\n</fmiModelDescription>\n";
  return o.str();
}

const char* fmi3_type(const Variable& v) {
  switch (v.type) {
    case Type::Real:
      return "Float64";
    case Type::Integer:
      return "Int32";
    case Type::Boolean:
      return "Boolean";
    case Type::String:
      return "String";
    case Type::Enumeration:
      return "Enumeration";
  }
  return "?";
}

std::string model_description_3(const ModelInfo& info) {
  std::ostringstream o;
  o << header(info, 3);
  const char* common =
      " canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\""
      " canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"false\""
      " providesAdjointDerivatives=\"false\" providesPerElementDependencies=\"false\"";
  if (info.model_exchange)
    o << "  <ModelExchange modelIdentifier=\"" << info.model_name
      << "\" needsExecutionTool=\"false\" needsCompletedIntegratorStep=\"false\""
         " providesEvaluateDiscreteStates=\"false\""
      << common << "/>\n";
  if (info.co_simulation)
    o << "  <CoSimulation modelIdentifier=\"" << info.model_name
      << "\" needsExecutionTool=\"false\" canHandleVariableCommunicationStepSize=\"true\""
         " maxOutputDerivativeOrder=\"0\" providesIntermediateUpdate=\"false\""
         " canReturnEarlyAfterIntermediateUpdate=\"false\" hasEventMode=\"false\""
         " providesEvaluateDiscreteStates=\"false\""
      << common << "/>\n";
  o << unit_definitions(info, 3) << type_definitions(info, 3)
    << log_categories_and_experiment(info);

  o << "  <ModelVariables>\n";
  for (unsigned vr = 0; vr < info.size(); ++vr) {
    const Variable& v = info.at(vr);
    o << "    <" << fmi3_type(v) << " name=\"" << xml_escape(v.name) << "\" valueReference=\"" << vr
      << "\" description=\"" << xml_escape(v.description) << "\" causality=\""
      << to_string(v.causality) << "\" variability=\"" << to_string(v.variability) << "\"";
    if (v.initial != Initial::None) o << " initial=\"" << to_string(v.initial) << "\"";
    o << value_attributes(v, 3);
    if (!v.derivative_of.empty()) o << " derivative=\"" << info.vr(v.derivative_of) << "\"";
    if (v.string_start)
      o << ">\n      <Start value=\"" << xml_escape(*v.string_start) << "\"/>\n    </String>\n";
    else
      o << "/>\n";
  }
  // FMI 3.0 declares the independent variable; its value reference follows the table.
  o << "    <Float64 name=\"time\" valueReference=\"" << info.size()
    << "\" description=\"Simulation time\" causality=\"independent\" variability=\"continuous\""
       " unit=\"s\"/>\n";
  o << "  </ModelVariables>\n";

  const auto unknown = [&](const char* element, unsigned vr, const std::set<unsigned>& deps,
                           bool known) {
    std::string s =
        std::string("    <") + element + " valueReference=\"" + std::to_string(vr) + "\"";
    if (known) s += " dependencies=\"" + references(deps, 3) + "\"";
    return s + "/>\n";
  };
  o << "  <ModelStructure>\n";
  for (unsigned vr = 0; vr < info.size(); ++vr)
    if (info.at(vr).causality == Causality::Output)
      o << unknown("Output", vr, dependencies(info, vr), info.at(vr).dependencies_known);
  for (unsigned vr : info.derivatives())
    o << unknown("ContinuousStateDerivative", vr, dependencies(info, vr),
                 info.at(vr).dependencies_known);
  for (unsigned vr : initial_unknowns(info))
    o << unknown("InitialUnknown", vr, initial_dependencies(info, vr), true);
  o << "  </ModelStructure>\n</fmiModelDescription>\n";
  return o.str();
}

std::string unit_or_dash(const Variable& v) { return v.unit.empty() ? "-" : v.unit; }
std::string start_or_dash(const Variable& v) {
  return v.start || v.string_start ? start_text(v) : "-";
}

std::string variables_html(const ModelInfo& info) {
  std::ostringstream o;
  o << "<table>\n<tr><th>Name</th><th>Value reference</th><th>Causality</th>"
       "<th>Variability</th><th>Type</th><th>Start</th><th>Unit</th><th>Description</th></tr>\n";
  for (unsigned vr = 0; vr < info.size(); ++vr) {
    const Variable& v = info.at(vr);
    o << "<tr><td><code>" << xml_escape(v.name) << "</code></td><td>" << vr << "</td><td>"
      << to_string(v.causality) << "</td><td>" << to_string(v.variability) << "</td><td>"
      << to_string(v.type) << "</td><td>" << xml_escape(start_or_dash(v)) << "</td><td>"
      << xml_escape(unit_or_dash(v)) << "</td><td>" << xml_escape(v.description) << "</td></tr>\n";
  }
  o << "</table>\n";
  return o.str();
}

std::string variables_markdown(const ModelInfo& info) {
  std::ostringstream o;
  o << "| Name | VR | Causality | Variability | Type | Start | Unit | Description |\n"
    << "|---|---|---|---|---|---|---|---|\n";
  for (unsigned vr = 0; vr < info.size(); ++vr) {
    const Variable& v = info.at(vr);
    o << "| `" << v.name << "` | " << vr << " | " << to_string(v.causality) << " | "
      << to_string(v.variability) << " | " << to_string(v.type) << " | "
      << md_escape(start_or_dash(v)) << " | " << md_escape(unit_or_dash(v)) << " | "
      << md_escape(v.description) << " |\n";
  }
  return o.str();
}

std::string replace_all(std::string s, const std::string& key, const std::string& value) {
  for (std::size_t p = s.find(key); p != std::string::npos; p = s.find(key, p + value.size()))
    s.replace(p, key.size(), value);
  return s;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream o;
  o << in.rdbuf();
  return o.str();
}

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

std::string documentation(const ModelInfo& info, const std::string& description,
                          const std::vector<std::string>& runtime_dependencies, int version) {
  const std::string api = version == 2 ? "fmi2" : "fmi3";
  const auto& ex = info.default_experiment;
  std::string interfaces;
  if (info.co_simulation) interfaces += "co-simulation";
  if (info.model_exchange)
    interfaces += std::string(interfaces.empty() ? "" : " and ") + "model exchange";
  std::string deps;
  if (runtime_dependencies.empty()) {
    deps =
        "<p>None beyond the C library: <code>libc</code> and <code>libm</code> (SUNDIALS, "
        "libstdc++ and libgcc are linked statically). Only the <code>" +
        api +
        "*</code> "
        "functions are exported.</p>\n";
  } else {
    deps =
        "<p>This binary was built against an MPI-enabled SUNDIALS (linked statically), "
        "whose core references MPI: besides <code>libc</code> and <code>libm</code> it "
        "needs at run time:</p>\n<ul>\n";
    for (const auto& d : runtime_dependencies)
      deps += "<li><code>" + xml_escape(d) + "</code></li>\n";
    deps +=
        "</ul>\n<p>Install the MPI runtime (Debian: <code>libopenmpi3t64</code> or the "
        "package providing these libraries) on machines that load the FMU.</p>\n";
  }
  std::string body = description;
  body = replace_all(body, "@MODEL_NAME@", info.model_name);
  body = replace_all(body, "@VERSION@", info.version);
  body = replace_all(body, "@GUID@", info.guid());
  if (version == 3) {  // description.html names the FMI 2.0 functions: their 3.0 names
    const std::pair<const char*, const char*> names[] = {
        {"fmi2SetupExperiment", "fmi3EnterInitializationMode"},
        {"fmi2GetFMUstate", "fmi3GetFMUState"},
        {"fmi2SetFMUstate", "fmi3SetFMUState"},
        {"fmi2GetReal", "fmi3GetFloat64"},
        {"fmi2SetReal", "fmi3SetFloat64"},
        {"fmi2DoStep", "fmi3DoStep"}};
    for (const auto& [from, to] : names) body = replace_all(body, from, to);
  }
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
    << info.model_name << " (auvtrack " << info.version << ")</title>\n"
    << "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}"
       "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:2px 6px;"
       "text-align:left;vertical-align:top}code{font-size:95%}</style>\n</head>\n<body>\n"
    << "<!-- Generated at build time by fmu/common/describe.cpp from fmu/" << info.model_name
    << "/description.html and the variable table. -->\n"
    << "<h1>" << info.model_name << "</h1>\n<p><em>" << xml_escape(info.description)
    << "</em></p>\n<p>FMI " << version << ".0 " << interfaces << " FMU, auvtrack " << info.version
    << ", GUID <code>" << info.guid() << "</code>. Default experiment "
    << format_real(ex.start_time) << "&ndash;" << format_real(ex.stop_time) << " s, step "
    << format_real(ex.step_size) << " s, tolerance " << format_real(ex.tolerance) << ".</p>\n"
    << body << "\n<h2>Variables</h2>\n"
    << "<p>Value references are the table positions. Parameters are checked when "
       "initialization ends (<code>"
    << api << "ExitInitializationMode</code>): a bad value gives <code>" << api
    << "Error</code> with a message naming the parameter and the constraint.</p>\n"
    << variables_html(info) << "<h2>Runtime dependencies</h2>\n"
    << deps << "<h2>Logging</h2>\n<p>Log categories (<code>" << api
    << "SetDebugLogging</code>):</p>\n<ul>\n";
  for (const auto& c : ModelInfo::log_categories())
    o << "<li><code>" << c.name << "</code>: " << xml_escape(c.description) << "</li>\n";
  o << "</ul>\n</body>\n</html>\n";
  return o.str();
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc < 2) {
      std::cerr << "usage: " << argv[0]
                << " OUTDIR --description FILE [--fmi-version 2|3] [--markdown FILE]"
                   " [--runtime-dependency LIB]...\n";
      return 2;
    }
    const fs::path out = argv[1];
    fs::path description_file, markdown;
    std::vector<std::string> runtime_dependencies;
    int version = 2;
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      if (i + 1 >= argc) throw std::runtime_error("missing value after " + a);
      if (a == "--fmi-version") {
        const std::string v = argv[++i];
        if (v != "2" && v != "3") throw std::runtime_error("--fmi-version is 2 or 3, not " + v);
        version = v == "2" ? 2 : 3;
      } else if (a == "--description") {
        description_file = argv[++i];
      } else if (a == "--markdown") {
        markdown = argv[++i];
      } else if (a == "--runtime-dependency") {
        const std::string d = argv[++i];
        if (!d.empty()) runtime_dependencies.push_back(d);
      } else {
        throw std::runtime_error("unknown argument " + a);
      }
    }
    if (description_file.empty()) throw std::runtime_error("--description is required");
    const ModelInfo& info = fmu_definition().info;
    info.check();
    write_file(out / "modelDescription.xml",
               version == 2 ? model_description_2(info) : model_description_3(info));
    write_file(out / "documentation" / "index.html",
               documentation(info, read_file(description_file), runtime_dependencies, version));
    if (!markdown.empty()) write_file(markdown, variables_markdown(info));
    return 0;
  } catch (const std::exception& e) {
    std::cerr << argv[0] << ": " << e.what() << "\n";
    return 1;
  }
}
